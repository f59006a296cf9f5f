"""scripts/soak's work: tf-server on a real DEM pack under 10,000 entities at 30 Hz over 100
streams for 10 minutes, with churn (each stream reopened after 60 s on average, 1% of the entities
replaced by new ones every second), heights checked; its resident memory sampled every 10 s.

It passes when tf-load saw every answer once and in order with right heights, and the resident
memory after the first minute grew less than 5% (the last sample against the one at 60 s).
--quick runs a short version for the suite (same shape, seconds instead of minutes, and no memory
verdict: a minute is needed to reach the steady state).
"""

import argparse
import json
import os
import subprocess
import sys
import threading
import time

import procs
from procs import Failure, Server

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GROWTH_LIMIT = 0.05


def log(message):
    procs.log("soak", message)


def main():
    parser = argparse.ArgumentParser(prog="scripts/soak", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=float, default=10.0, help="length (default 10)")
    parser.add_argument("--entities", type=int, default=10_000)
    parser.add_argument("--streams", type=int, default=100)
    parser.add_argument("--rate", type=float, default=30.0, help="updates per entity per second")
    parser.add_argument("--stream-lifetime", type=float, default=60.0,
                        help="mean seconds before a stream is reopened (default 60)")
    parser.add_argument("--entity-churn", type=float, default=0.01,
                        help="fraction of the entities replaced per second (default 0.01)")
    parser.add_argument("--sample-seconds", type=float, default=10.0)
    parser.add_argument("--quick", action="store_true",
                        help="20 s, 2,000 entities over 20 streams, streams reopened every 3 s")
    parser.add_argument("--dem", help="the DEM to serve (default: Big Tujunga 30 m, else the "
                                      "bundled terrain)")
    parser.add_argument("--build-dir", default=os.path.join(HERE, "build"))
    parser.add_argument("--out", default=os.path.join(HERE, "build", "soak"),
                        help="folder for soak.json and the logs (default build/soak)")
    options = parser.parse_args()
    if options.quick:
        options.minutes, options.entities, options.streams = 20 / 60, 2000, 20
        options.stream_lifetime, options.entity_churn, options.sample_seconds = 3.0, 0.05, 2.0
    dem = options.dem or procs.default_dem()
    if not dem:
        parser.error("no DEM")
    binaries = procs.binaries(options.build_dir, ("tf-server", "tf-pack", "tf-load"))
    os.makedirs(options.out, exist_ok=True)
    pack = os.path.join(options.out, "terrain.pack")
    log(f"building the pack of {dem}")
    procs.build_pack(binaries["tf-pack"], dem, pack)

    seconds = options.minutes * 60
    server = Server(binaries["tf-server"], pack, os.path.join(options.out, "tf-server.log"))
    samples = []  # (seconds since the load started, RSS KiB)
    stop = threading.Event()
    started = time.monotonic()

    def sample():
        while not stop.is_set():
            samples.append((round(time.monotonic() - started, 1),
                            server.memory_kib().get("VmRSS", 0)))
            stop.wait(options.sample_seconds)

    sampler = threading.Thread(target=sample, daemon=True)
    try:
        command = [binaries["tf-load"], "--server", server.target, "--json", "--label", "soak",
                   "--entities", str(options.entities), "--streams", str(options.streams),
                   "--rate", str(options.rate), "--batch", "100", "--speed", "1.5",
                   "--duration", str(seconds), "--warmup", "1", "--check-pack", pack,
                   "--stream-lifetime", str(options.stream_lifetime),
                   "--entity-churn", str(options.entity_churn)]
        log(" ".join(command[1:]))
        sampler.start()
        done = subprocess.run(command, capture_output=True, text=True, timeout=seconds + 300)
        stop.set()
        sampler.join()
        samples.append((round(time.monotonic() - started, 1), server.memory_kib().get("VmRSS", 0)))
        if not done.stdout.strip():
            raise Failure(f"tf-load failed ({done.returncode}): {done.stderr.strip()}")
        report = json.loads(done.stdout)["service"]
    finally:
        stop.set()
        server.stop()

    verdicts = []
    if not report["correct"]:
        verdicts.append("answers lost, duplicated, out of order or wrong")
    growth = None
    if not options.quick:
        after_minute = [kib for t, kib in samples if t >= 60]
        if len(after_minute) >= 2:
            growth = (after_minute[-1] - after_minute[0]) / after_minute[0]
            if growth >= GROWTH_LIMIT:
                verdicts.append(f"resident memory grew {growth:.1%} after the first minute")
    result = {"minutes": options.minutes, "entities": options.entities,
              "streams": options.streams, "rate_hz": options.rate, "dem": os.path.basename(dem),
              "rss_kib": samples, "growth_after_first_minute": growth,
              "sent": report["sent"], "answered": report["answered"], "lost": report["lost"],
              "duplicates": report["duplicates"], "out_of_order": report["out_of_order"],
              "errors": report["errors"], "checked": report["checked"],
              "mismatches": report["mismatches"], "streams_reopened": report["streams_reopened"],
              "entities_replaced": report["entities_replaced"],
              "p50_us": report["latency_us"]["p50"], "p99_us": report["latency_us"]["p99"],
              "throughput_per_s": report["throughput_per_s"], "passed": not verdicts}
    with open(os.path.join(options.out, "soak.json"), "w") as f:
        json.dump(result, f, indent=1)
    log(f"sent {report['sent']:,}, answered {report['answered']:,}, lost {report['lost']}, "
        f"duplicates {report['duplicates']}, out of order {report['out_of_order']}, errors "
        f"{report['errors']}, heights {report['checked'] - report['mismatches']}/"
        f"{report['checked']}, streams reopened {report['streams_reopened']}, entities "
        f"replaced {report['entities_replaced']}, p99 {report['latency_us']['p99'] / 1000:.1f} ms")
    log("RSS MiB: " + ", ".join(f"{t:.0f}s {kib / 1024:.0f}" for t, kib in samples))
    if growth is not None:
        log(f"RSS growth after the first minute: {growth:+.2%} (limit {GROWTH_LIMIT:.0%})")
    for verdict in verdicts:
        log(f"FAILED: {verdict}")
    return 1 if verdicts else 0


if __name__ == "__main__":
    procs.run_main(main, "soak")
