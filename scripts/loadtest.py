"""scripts/loadtest's work: the standard load-test scenarios against tf-server and the null
service (tf-server --locator null, the ceiling), with the report they make.

Scenarios (each run by tf-load against the null service first, then against the service):
  vr-room     64 participants at 90 Hz, one per stream, one update per message
  crowd       10,000 entities at 30 Hz over 100 streams, a stream's tick per message
  sim-host    one stream, 100,000 entities at 10 Hz, messages of 1,000 updates
  sim-host-columns
              the same host at 40 Hz (4M updates/s) with its messages as packed columns
  vehicles    2,000 cars at 30 Hz over 20 streams, each a body on 4 wheels (every wheel's
              ground and the resting pose checked)
  crowd-edits the crowd with an edit of the terrain every second (a disk raised or lowered),
              every checked answer against the terrain version it names; the edits' answer
              time and how long until every stream answered from them
  vr-room-callback-api, crowd-callback-api
              the VR room and the crowd with every call on gRPC's callback API threads
              (--poll-threads 0): the baseline of the default, our own polled queues
  vr-room-async-floor
              the VR room against tf-async-floor: a null Follow service on gRPC's
              completion-queue API alone, the least a message costs gRPC here
  crowd-mtls  the crowd against the same service over TLS with client certificates and a
              token (plaintext first, then secure, in one run: the price of security)
  saturation  the crowd's shape (rows) and the simulation host's (packed columns) at rising
              rates, past the scenarios' own, until latency or loss fails for both servers:
              the knee (the highest rate that passed) of the service and of the ceiling
Everything runs on loopback and stops when the script does (or after --time-limit).
"""

import argparse
import datetime
import json
import os
import re
import signal
import subprocess
import sys
import time

import procs
from procs import Failure, Server

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

SCENARIOS = [
    # name, what, tf-load arguments[, the servers' variant (SERVER_VARIANTS) when not the default]
    ("vr-room", "VR room: 64 participants at 90 Hz, one per stream",
     ["--entities", "64", "--streams", "64", "--rate", "90", "--batch", "1", "--speed", "1.5"]),
    ("crowd", "Crowd: 10,000 entities at 30 Hz over 100 streams",
     ["--entities", "10000", "--streams", "100", "--rate", "30", "--batch", "100",
      "--speed", "1.5"]),
    ("sim-host", "Simulation host: 1 stream, 100,000 entities at 10 Hz in batches of 1,000",
     ["--entities", "100000", "--streams", "1", "--rate", "10", "--batch", "1000",
      "--speed", "15"]),
    ("sim-host-columns", "Simulation host as packed columns (EntityColumns), at 40 Hz",
     ["--entities", "100000", "--streams", "1", "--rate", "40", "--batch", "1000",
      "--speed", "15", "--wire", "columns"]),
    # A car's wheels: a 2.7 m wheelbase and a 1.6 m track about its centre.
    ("vehicles", "Vehicles: 2,000 cars on 4 wheels at 30 Hz over 20 streams",
     ["--entities", "2000", "--streams", "20", "--rate", "30", "--batch", "100",
      "--speed", "15", "--contacts", "1.35 0.8 1.35 -0.8 -1.35 0.8 -1.35 -0.8"]),
    ("crowd-edits", "Crowd with a terrain edit every second, answers checked by version",
     ["--entities", "10000", "--streams", "100", "--rate", "30", "--batch", "100",
      "--speed", "1.5", "--edit-every", "1"]),
]
# Single-update messages cost the server mostly thread wake-ups (docs/wire-formats.md): the VR
# room and the crowd again with every call on gRPC's callback API threads, the baseline of the
# default polled queues; and the VR room against tf-async-floor, a null Follow service on gRPC's
# completion-queue API alone (the least a message costs gRPC here), beside tf-server's null
# service. All in the same run. A variant's service and ceiling: tf-server arguments,
# "async-floor", or None for the default server in that role.
SERVER_VARIANTS = {"callback-api": (["--poll-threads=0"], ["--poll-threads=0"]),
                   "async-floor": ("async-floor", None)}
SCENARIOS += [
    ("vr-room-callback-api", "The VR room on gRPC's callback API (--poll-threads 0)",
     SCENARIOS[0][2], "callback-api"),
    ("crowd-callback-api", "The crowd on gRPC's callback API (--poll-threads 0)",
     SCENARIOS[1][2], "callback-api"),
    ("vr-room-async-floor", "The VR room against tf-async-floor (gRPC's floor, no terrain work)",
     SCENARIOS[0][2], "async-floor"),
]
# The saturation ramps: name, what, tf-load arguments, the first rate (Hz per entity), and the
# p99 a step must stay under (with 95% of the offered rate answered and every answer right). A
# simulation host sends 100,000 updates a tick in one burst, so its p99 bound is a tick's
# budget rather than a participant's frame.
RAMPS = [
    ("crowd", "crowd shape: 10,000 entities over 100 streams, rows",
     ["--entities", "10000", "--streams", "100", "--batch", "100", "--speed", "1.5"], 15.0,
     10_000.0),
    ("sim-host", "simulation-host shape: 100,000 entities on 1 stream, packed columns",
     ["--entities", "100000", "--streams", "1", "--batch", "1000", "--speed", "15",
      "--wire", "columns"], 5.0, 100_000.0),
]
SECURE_SHAPE = SCENARIOS[1][2]  # the crowd's
SECURE_TOKEN = "loadtest-token-0123456789abcdef"


def log(message):
    procs.log("loadtest", message)


def run_load(tf_load, args, label, timeout):
    command = [tf_load, "--json", "--label", label] + args
    log(" ".join(command[1:]))
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise Failure(f"tf-load {label} ran over {timeout:.0f} s")
    if not done.stdout.strip():
        raise Failure(f"tf-load {label} failed ({done.returncode}): {done.stderr.strip()}")
    result = json.loads(done.stdout)
    result["exit_code"] = done.returncode
    if done.returncode != 0:
        log(f"{label}: tf-load exited {done.returncode}: {done.stderr.strip()}")
    return result


def measured(servers, work):
    """Runs work(); returns its result with each server's CPU seconds, context switches and
    memory meanwhile."""
    before = {name: (s.cpu_seconds(), s.context_switches()) for name, s in servers.items()}
    started = time.monotonic()
    result = work()
    wall = time.monotonic() - started
    result["server"] = {
        name: {"cpu_s": round(s.cpu_seconds() - before[name][0], 3), "wall_s": round(wall, 3),
               "context_switches": s.context_switches() - before[name][1],
               **{k.lower() + "_kib": v for k, v in s.memory_kib().items()}}
        for name, s in servers.items()}
    return result


def variant_servers(servers, variant, binaries, pack, options):
    """The service and ceiling of a SERVER_VARIANTS entry, started once into `servers`."""
    pair = {}
    for role, locator, setting in zip(("service", "ceiling"), ("nas", "null"),
                                      SERVER_VARIANTS[variant]):
        if setting is None:
            pair[role] = servers[role]
            continue
        key = f"{role}-{variant}"
        if key not in servers:
            log_path = os.path.join(options.out, f"tf-{key}.log")
            if setting == "async-floor":
                servers[key] = Server(None, pack, log_path, argv=[
                    binaries["tf-async-floor"], "--info-from", servers["ceiling"].target])
            else:
                servers[key] = Server(binaries["tf-server"], pack, log_path, locator,
                                      extra=options.server_arg + setting)
        pair[role] = servers[key]
    return pair


def p99_ok(report, limit_us):
    return (report["correct"] and report["latency_us"]["p99"] <= limit_us
            and report["throughput_per_s"] >= 0.95 * report["offered_per_s"])


def ramp(tf_load, servers, shape, seconds, timeout, max_steps):
    """One shape on a ladder of rates a factor sqrt(2) apart, each step against the ceiling and
    the service in one tf-load run (so both see the machine alike). A step that misses the
    limit is run once more before it counts as failed; the ladder rises past the scenarios'
    rates until a step failed for both. Then one step between the highest rate passed and the
    next (a factor 2^(1/4)) narrows the knee. The knee of each server is the highest rate it
    passed; its peak, the most it answered at any step."""
    name, what, common, hz, limit_us = shape

    def step_at(rate):
        for attempt in range(2):
            result = run_load(tf_load, ["--server", servers["service"].target, "--null-server",
                                        servers["ceiling"].target, "--rate", f"{rate:.2f}",
                                        "--duration", str(seconds), "--warmup", "1"] + common,
                              f"saturation-{name}@{rate:.1f}Hz", timeout)
            step = {"rate_hz": rate, "attempt": attempt + 1}
            for key in ("service", "ceiling"):
                report = result[key]
                step[key] = {"offered_per_s": report["offered_per_s"],
                             "throughput_per_s": report["throughput_per_s"],
                             "p50_us": report["latency_us"]["p50"],
                             "p99_us": report["latency_us"]["p99"],
                             "lost": report["lost"],
                             "correct": report["correct"], "ok": p99_ok(report, limit_us)}
            if step["service"]["ok"] and step["ceiling"]["ok"]:
                break
        return step

    steps = []
    while len(steps) < max_steps:
        step = step_at(hz)
        steps.append(step)
        if not (step["service"]["ok"] or step["ceiling"]["ok"]):
            break
        hz *= 2 ** 0.5
    passed = [s["rate_hz"] for s in steps if s["service"]["ok"] or s["ceiling"]["ok"]]
    if passed and not (steps[-1]["service"]["ok"] or steps[-1]["ceiling"]["ok"]):
        steps.append(step_at(max(passed) * 2 ** 0.25))
        steps.sort(key=lambda s: s["rate_hz"])
    best, peak = {}, {}
    for key in ("service", "ceiling"):
        ok = [dict(s[key], rate_hz=s["rate_hz"]) for s in steps if s[key]["ok"]]
        best[key] = max(ok, key=lambda s: s["rate_hz"]) if ok else None
        peak[key] = max((s[key]["throughput_per_s"] for s in steps), default=0.0)
    return {"shape": name, "what": what, "steps": steps, "best": best, "peak": peak,
            "limit_us": limit_us}


def secure(tf_load, servers, certs, seconds, pack, timeout):
    """The crowd against the plaintext service and then the TLS + mTLS + token one, back to
    back, with the same arguments."""
    common = ["--duration", str(seconds), "--warmup", "1", "--check-pack", pack] + SECURE_SHAPE
    plain = run_load(tf_load, ["--server", servers["service"].target] + common,
                     "crowd-plaintext", timeout)["service"]
    token_file = os.path.join(certs, "loadtest.token")
    tls = ["--tls-ca", os.path.join(certs, "ca.crt"), "--tls-cert",
           os.path.join(certs, "client.crt"), "--tls-key", os.path.join(certs, "client.key"),
           "--token-file", token_file]
    secured = run_load(tf_load, ["--server", servers["secure"].target] + tls + common,
                       "crowd-mtls", timeout)["service"]
    return {"plaintext": plain, "mtls_token": secured,
            "throughput_ratio": secured["throughput_per_s"] / plain["throughput_per_s"]
            if plain["throughput_per_s"] else 0.0}


def start_secure_server(binary, pack, out_dir):
    certs = os.path.join(out_dir, "certs")
    subprocess.run([os.path.join(HERE, "scripts", "make-test-certs"), certs], check=True,
                   stdout=subprocess.DEVNULL)
    with open(os.path.join(certs, "tokens"), "w") as f:
        f.write(f"loadtest {SECURE_TOKEN}\n")
    with open(os.path.join(certs, "loadtest.token"), "w") as f:
        f.write(SECURE_TOKEN + "\n")
    server = Server(binary, pack, os.path.join(out_dir, "tf-secure-server.log"), extra=(
        "--tls-cert", os.path.join(certs, "server.crt"), "--tls-key",
        os.path.join(certs, "server.key"), "--tls-client-ca", os.path.join(certs, "ca.crt"),
        "--tokens", os.path.join(certs, "tokens")))
    return server, certs


def time_limit_reached(signum, frame):
    raise Failure("the time limit was reached: stopping everything")


def write_report(out_dir, results):
    lines = [f"# Load test, {results['date']}", "",
             f"Commit `{results['commit']}`; machine: {results['machine'].get('cpu', '?')}, "
             f"{results['machine']['cpus']} CPUs, {results['machine'].get('memory_gib', '?')} GiB; "
             f"terrain: `{results['terrain']['dem']}` as a pack of "
             f"{results['terrain']['triangles']:,} triangles. tf-server and the null service "
             f"(`--locator null`: the same server with no terrain work, the ceiling) run on "
             f"loopback beside tf-load, all on the same cores. Walk model: random-waypoint "
             f"walkers inside the terrain's bounds. Latency: each update's round trip from its "
             f"planned send time (open loop), so a backlog shows. Server CPU is in cores "
             f"(its CPU seconds over the wall seconds of its run) and in CPU microseconds per "
             f"answered update; its context switches (every thread's) per answered update "
             f"count the wake-ups a message costs. tf-server arguments beyond the pack: "
             f"`{' '.join(results.get('server_args', [])) or 'none'}`.", "",
             "| scenario | offered/s | answered/s | ceiling answered/s | ratio | p50 ms | p99 ms "
             "| p99.9 ms | max ms | ceiling p99 ms | errors | lost | dup | order | heights "
             "checked | server cores | server CPU us/update | server switches/update | server RSS MiB |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    ms = lambda us: f"{us / 1000:.2f}"
    for s in results["scenarios"]:
        r, c = s["service"], s.get("ceiling", {})
        srv = s["server"]["service"]
        cores = srv["cpu_s"] / r["run_s"] if r.get("run_s") else 0
        cpu_us = srv["cpu_s"] * 1e6 / r["answered"] if r["answered"] else 0
        switches = srv.get("context_switches", 0) / r["answered"] if r["answered"] else 0
        lines.append(
            f"| {s['name']} | {r['offered_per_s']:,.0f} | {r['throughput_per_s']:,.0f} | "
            f"{c.get('throughput_per_s', 0):,.0f} | {s.get('throughput_ratio', 0):.3f} | "
            f"{ms(r['latency_us']['p50'])} | {ms(r['latency_us']['p99'])} | "
            f"{ms(r['latency_us']['p999'])} | {ms(r['latency_us']['max'])} | "
            f"{ms(c['latency_us']['p99']) if c else '-'} | {r['errors']} | {r['lost']} | "
            f"{r['duplicates']} | {r['out_of_order']} | {r['checked'] - r['mismatches']}/"
            f"{r['checked']} | {cores:.2f} | {cpu_us:.2f} | {switches:.2f} | "
            f"{srv.get('vmrss_kib', 0) / 1024:.0f} |")
    for ramp_result in saturation_ramps(results):
        limit = ramp_result["limit_us"] / 1000
        lines += ["", f"## Saturation: {ramp_result['what']}", "",
                  f"Rates rise a factor 1.41 a step (then 1.19 at the knee) until both servers "
                  f"fail; a step passes with p99 under {limit:g} ms, at least 95% of the offered "
                  "rate answered and every answer right.", "",
                  "| offered/s | service answered/s | p50 ms | p99 ms | ok | ceiling answered/s | "
                  "p50 ms | p99 ms | ok |", "|---|---|---|---|---|---|---|---|---|"]
        for step in ramp_result["steps"]:
            r, c = step["service"], step["ceiling"]
            lines.append(f"| {r['offered_per_s']:,.0f} | {r['throughput_per_s']:,.0f} | "
                         f"{ms(r['p50_us'])} | {ms(r['p99_us'])} | {'yes' if r['ok'] else 'no'} "
                         f"| {c['throughput_per_s']:,.0f} | {ms(c['p50_us'])} | "
                         f"{ms(c['p99_us'])} | {'yes' if c['ok'] else 'no'} |")
        lines += ["", "| server | knee: highest rate passed, updates/s | Hz per entity | p99 ms | "
                  "peak answered/s |", "|---|---|---|---|---|"]
        for name in ("service", "ceiling"):
            best = ramp_result["best"][name]
            peak = ramp_result.get("peak", {}).get(name, 0)
            if best:
                lines.append(f"| {name} | {best['throughput_per_s']:,.0f} | "
                             f"{best['rate_hz']:.1f} | {ms(best['p99_us'])} | {peak:,.0f} |")
            else:
                lines.append(f"| {name} | none passed | | | {peak:,.0f} |")
        sb, cb = ramp_result["best"]["service"], ramp_result["best"]["ceiling"]
        if sb and cb:
            lines += ["", f"Service / ceiling at the knee: "
                      f"{sb['throughput_per_s'] / cb['throughput_per_s']:.3f}."]
    sec = results.get("secure")
    if sec:
        lines += ["", "## The crowd over TLS with client certificates and a token", "",
                  "The same tf-load run against the plaintext service, then against the same pack "
                  "served with `--tls-cert`, `--tls-client-ca` and `--tokens`.", "",
                  "| transport | answered/s | p50 ms | p99 ms | p99.9 ms | lost | dup | order | "
                  "heights checked |", "|---|---|---|---|---|---|---|---|---|"]
        for label, key in (("plaintext", "plaintext"), ("mTLS + token", "mtls_token")):
            r = sec[key]
            lines.append(f"| {label} | {r['throughput_per_s']:,.0f} | {ms(r['latency_us']['p50'])} | "
                         f"{ms(r['latency_us']['p99'])} | {ms(r['latency_us']['p999'])} | "
                         f"{r['lost']} | {r['duplicates']} | {r['out_of_order']} | "
                         f"{r['checked'] - r['mismatches']}/{r['checked']} |")
        lines += ["", f"Secure / plaintext throughput: {sec['throughput_ratio']:.3f}."]
    lines += ["", "![latency](latency.png)", ""]
    with open(os.path.join(out_dir, "loadtest.md"), "w") as f:
        f.write("\n".join(lines))


def saturation_ramps(results):
    """The ramps of a report (a list; an older report had one ramp, the crowd's)."""
    ramps = results.get("saturation") or []
    return [ramps] if isinstance(ramps, dict) else ramps


def plot_ramps(ramp_axis, p99_axis, results):
    """The saturation ramps on two axes: answered and p99 against offered, knees starred.
    Hides both axes when the report has no ramps (bench_report.py draws them too)."""
    ramps = saturation_ramps(results)
    if not ramps:
        ramp_axis.set_visible(False)
        p99_axis.set_visible(False)
        return
    for index, ramp_result in enumerate(ramps):
        steps = ramp_result["steps"]
        color = f"C{index}"
        for name, style in (("service", "o-"), ("ceiling", "s:")):
            label = f"{ramp_result['shape']} ({'null service' if name == 'ceiling' else name})"
            offered = [s[name]["offered_per_s"] for s in steps]
            ramp_axis.plot(offered, [s[name]["throughput_per_s"] for s in steps], style,
                           color=color, label=label)
            p99_axis.plot(offered, [s[name]["p99_us"] / 1000 for s in steps], style,
                          color=color, label=label)
            best = ramp_result["best"][name]
            if best:
                ramp_axis.plot([best["offered_per_s"]], [best["throughput_per_s"]], "*",
                               color=color, markersize=12)
        p99_axis.axhline(ramp_result["limit_us"] / 1000, color=color, linestyle="--",
                         linewidth=0.8, label=f"{ramp_result['shape']} limit")
    top = max(s[k]["offered_per_s"] for r in ramps for s in r["steps"]
              for k in ("service", "ceiling"))
    ramp_axis.plot([1e4, top], [1e4, top], color="grey", linestyle="--",
                   label="answered = offered")
    for axis, ylabel, title in ((ramp_axis, "answered updates/s (log); * the knee",
                                 "Saturation ramps"),
                                (p99_axis, "p99 round trip, ms (log)",
                                 "Saturation ramps: p99 against its limit")):
        axis.set_xscale("log")
        axis.set_yscale("log")
        axis.set_xlabel("offered updates/s (log)")
        axis.set_ylabel(ylabel)
        axis.set_title(title)
        axis.grid(True, which="both", alpha=0.3)
        axis.legend(fontsize=7)


def plot(out_dir, results):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figure, (cdf_axis, ramp_axis, p99_axis) = plt.subplots(1, 3, figsize=(17, 4.5))
    for index, s in enumerate(results["scenarios"]):
        color = f"C{index}"
        for key, style in (("service", "-"), ("ceiling", ":")):
            points = s.get(key, {}).get("latency_cdf_us", [])
            if points:
                xs = [p[0] / 1000 for p in points]
                ys = [p[1] for p in points]
                cdf_axis.plot(xs, ys, style, color=color,
                              label=f"{s['name']} ({'null service' if key == 'ceiling' else key})")
    cdf_axis.set_xscale("log")
    cdf_axis.set_xlabel("round trip per update, ms (log)")
    cdf_axis.set_ylabel("fraction of updates at most")
    cdf_axis.set_title("Latency distribution per scenario")
    cdf_axis.grid(True, which="both", alpha=0.3)
    cdf_axis.legend(fontsize=7)
    plot_ramps(ramp_axis, p99_axis, results)
    figure.tight_layout()
    figure.savefig(os.path.join(out_dir, "latency.png"), dpi=110)


def main():
    parser = argparse.ArgumentParser(
        prog="scripts/loadtest", description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=os.path.join(HERE, "build", "loadtest"),
                        help="folder for loadtest.json, loadtest.md, latency.png and the logs "
                             "(default build/loadtest)")
    parser.add_argument("--dem", help="the DEM to serve (default: the Big Tujunga 30 m DEM of "
                                      "../shared/data/terrain, else the bundled terrain)")
    parser.add_argument("--build-dir", default=os.path.join(HERE, "build"))
    parser.add_argument("--seconds", type=float, default=10, help="per scenario run (default 10)")
    parser.add_argument("--quick", action="store_true",
                        help="3 s runs and a short ramp (about 2 minutes)")
    parser.add_argument("--only", help="comma-separated scenario names (vr-room, crowd, "
                                       "sim-host, sim-host-columns, vehicles, crowd-edits, "
                                       "vr-room-callback-api, crowd-callback-api, "
                                       "vr-room-async-floor, crowd-mtls, "
                                       "saturation)")
    parser.add_argument("--server-arg", action="append", default=[], metavar="ARG",
                        help="one more tf-server argument for the service and the null service "
                             "(repeat; e.g. --server-arg=--poll-threads=0)")
    parser.add_argument("--time-limit", type=float, default=1800,
                        help="stop everything after this many seconds (default 1800)")
    options = parser.parse_args()
    seconds = 3 if options.quick else options.seconds
    wanted = set(options.only.split(",")) if options.only else None
    known = {scenario[0] for scenario in SCENARIOS} | {"saturation", "crowd-mtls"}
    if wanted and not wanted <= known:
        parser.error(f"unknown scenario {', '.join(sorted(wanted - known))}")
    dem = options.dem or procs.default_dem()
    if not dem or not os.path.exists(dem):
        parser.error(f"no DEM at {dem}")
    binaries = procs.binaries(options.build_dir,
                              ("tf-server", "tf-pack", "tf-load", "tf-async-floor"))
    os.makedirs(options.out, exist_ok=True)
    signal.signal(signal.SIGALRM, time_limit_reached)
    signal.alarm(int(options.time_limit))

    pack = os.path.join(options.out, "terrain.pack")
    log(f"building the pack of {dem}")
    started = time.monotonic()
    procs.build_pack(binaries["tf-pack"], dem, pack)
    pack_seconds = time.monotonic() - started
    info = subprocess.run([binaries["tf-pack"], "info", pack], check=True, capture_output=True,
                          text=True).stdout
    triangles = re.search(r"(\d[\d,]*) (?:surface )?triangles", info)
    servers = {}
    results = {"date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
               "commit": procs.git_commit(HERE)[0], "machine": procs.machine(),
               "terrain": {"dem": os.path.relpath(os.path.realpath(dem), os.path.realpath(HERE)),
                           "triangles": int(triangles.group(1).replace(",", "")) if triangles else 0,
                           "pack_build_s": round(pack_seconds, 2)},
               "server_args": options.server_arg, "scenarios": []}
    try:
        servers["service"] = Server(binaries["tf-server"], pack,
                                    os.path.join(options.out, "tf-server.log"),
                                    extra=options.server_arg)
        servers["ceiling"] = Server(binaries["tf-server"], pack,
                                    os.path.join(options.out, "tf-null-server.log"), "null",
                                    extra=options.server_arg)
        timeout = seconds * 2 + 120
        for name, what, args, *variant in SCENARIOS:
            if wanted and name not in wanted:
                continue
            pair = {"service": servers["service"], "ceiling": servers["ceiling"]}
            check = ["--check-pack", pack]
            if variant:
                pair = variant_servers(servers, variant[0], binaries, pack, options)
                if variant[0] == "async-floor":
                    check = []  # its heights are all 0
            result = measured(pair, lambda: run_load(
                binaries["tf-load"],
                ["--server", pair["service"].target, "--null-server",
                 pair["ceiling"].target, "--duration", str(seconds), "--warmup", "1"]
                + check + args, name, timeout))
            result["name"], result["what"] = name, what
            results["scenarios"].append(result)
        for key in [key for key in servers if key not in ("service", "ceiling")]:
            servers.pop(key).stop()
        if not wanted or "crowd-mtls" in wanted:
            servers["secure"], certs = start_secure_server(binaries["tf-server"], pack, options.out)
            results["secure"] = secure(binaries["tf-load"], servers, certs, seconds, pack, timeout)
            servers.pop("secure").stop()
        if not wanted or "saturation" in wanted:
            # Shorter steps than the scenarios': a ramp has many.
            step_seconds = max(4.0, seconds / 2)
            results["saturation"] = [
                ramp(binaries["tf-load"], servers, shape, step_seconds, timeout,
                     4 if options.quick else 9) for shape in RAMPS]
    finally:
        for server in servers.values():
            server.stop()
        signal.alarm(0)
    with open(os.path.join(options.out, "loadtest.json"), "w") as f:
        json.dump(results, f, indent=1)
    write_report(options.out, results)
    plot(options.out, results)
    wrong = [s["name"] for s in results["scenarios"] if not s["service"]["correct"]
             or not s.get("ceiling", {"correct": True})["correct"]]
    if "secure" in results:
        wrong += [f"crowd-{k}" for k in ("plaintext", "mtls_token")
                  if not results["secure"][k]["correct"]]
    with open(os.path.join(options.out, "loadtest.md")) as f:
        print(f.read())
    log(f"wrote {options.out}/loadtest.json, loadtest.md, latency.png")
    if wrong:
        log(f"answers lost, duplicated, out of order or wrong in: {', '.join(wrong)}")
        return 1
    return 0


if __name__ == "__main__":
    procs.run_main(main, "loadtest")
