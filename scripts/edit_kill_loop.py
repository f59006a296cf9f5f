"""scripts/edit-kill-loop's work: edits survive SIGKILL. tf-server serves a pack of the bundled
terrain while a client sends edits one after another (tf-client edit, each raising its own disk
by 10 m, each with an id), and the server is killed with SIGKILL at a random moment of every
round. After each restart:
  - the edit log opens (a damaged log is a failure: the server would not start);
  - the terrain version is the number of edits answered, or one more when the edit in flight at
    the kill had reached the disk;
  - every answered edit's disk stands 10 m above the ground before it, and no disk more;
  - the edit in flight is sent again under its id: applied now, or answered as applied before,
    never twice.
At the end every edit was applied exactly once. Prints the counts; exits 1 on any violation.

With --edit-feed the server is a replica on an edit feed (a redis-server started here, and
--edits-dir): an edit is answered once the replica has applied it from the feed, so a kill can
fall between the feed taking it and the replica's log; after the restart the replica must
read it from the feed (the edit in flight found applied), never lose or repeat one.
"""

import argparse
import json
import os
import random
import shutil
import subprocess
import threading
import time

import procs
from procs import Failure, Server

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RAISE = 10.0


def log(message):
    procs.log("edit-kill-loop", message)


def client(binary, target, *args, timeout=5):
    """tf-client --json ARGS against `target`: (exit code, the JSON lines it printed)."""
    run = subprocess.run([binary, "--server", target, "--timeout", str(timeout), "--json", *args],
                         capture_output=True, text=True)
    lines = [json.loads(line) for line in run.stdout.splitlines() if line.startswith("{")]
    return run.returncode, lines, run.stderr.strip()


def heights(binary, target, centres):
    code, lines, error = client(binary, target, "query", "--",
                                *[f"{v:.6f}" for c in centres for v in c])
    if code != 0 or len(lines) != len(centres):
        raise Failure(f"query failed ({code}): {error}")
    return [line["height"] for line in lines]


def version(binary, target):
    code, lines, error = client(binary, target, "info")
    if code != 0:
        raise Failure(f"info failed: {error}")
    return lines[0]["terrain_version"], lines[0]


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=50, help="kills (default 50)")
    parser.add_argument("--short", action="store_true", help="5 rounds, for the test suite")
    parser.add_argument("--build-dir", default=os.path.join(HERE, "build"))
    parser.add_argument("--out", default=os.path.join(HERE, "build", "edit-kill-loop"))
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--edit-feed", action="store_true",
                        help="a replica on an edit feed (a redis-server started here)")
    options = parser.parse_args()
    rounds = 5 if options.short else options.rounds
    rng = random.Random(options.seed)
    binaries = procs.binaries(options.build_dir, ("tf-server", "tf-pack", "tf-client"))
    tf_client = binaries["tf-client"]
    shutil.rmtree(options.out, ignore_errors=True)
    os.makedirs(options.out)
    pack = os.path.join(options.out, "terrain.pack")
    procs.build_pack(binaries["tf-pack"], os.path.join(HERE, "data", "default_terrain.asc"), pack)
    server_log = os.path.join(options.out, "tf-server.log")
    extra, log_path, redis = (), os.path.join(pack, "edits.log"), None
    if options.edit_feed:
        redis = procs.Redis(os.path.join(options.out, "redis"))
        edits = os.path.join(options.out, "edits")
        os.makedirs(edits)
        extra = ("--edits-dir", edits, "--edit-feed", redis.url)
        log_path = os.path.join(edits, "terrain.pack.edits")

    server = Server(binaries["tf-server"], pack, server_log, extra=extra)
    _, info = version(tf_client, server.target)
    # Disks far enough apart that no two overlap, inside the terrain.
    side = 24
    dx = (info["max_x"] - info["min_x"]) / (side + 1)
    dy = (info["max_y"] - info["min_y"]) / (side + 1)
    radius = min(dx, dy) / 4
    centres = [(info["min_x"] + (i % side + 1) * dx, info["min_y"] + (i // side + 1) * dy)
               for i in range(side * side)]
    base = heights(tf_client, server.target, centres)

    acked = set()  # edits answered
    in_flight = None  # the edit sent when the server died, answer unknown
    counts = {"rounds": 0, "edits_answered": 0, "killed_mid_edit": 0,
              "in_flight_found_applied": 0, "retries_answered_as_applied": 0,
              "retries_applied_now": 0}
    next_edit = 0

    def send(i):
        x, y = centres[i]
        return client(tf_client, server.target, "edit", "--raise", str(RAISE), "--disk",
                      f"{x:.6f} {y:.6f} {radius:.3f}", "--id", f"edit-{i}")

    try:
        for round_number in range(rounds):
            counts["rounds"] += 1
            kill_after = rng.uniform(0.05, 0.6)
            killer = threading.Timer(kill_after, server.kill)
            killer.start()
            while server.process.poll() is None:
                if in_flight is None and next_edit >= len(centres):
                    break
                retry = in_flight is not None
                i = in_flight if retry else next_edit
                if not retry:
                    next_edit += 1
                code, lines, error = send(i)
                if code != 0:
                    if server.process.poll() is None and "UNAVAILABLE" not in error:
                        raise Failure(f"edit {i} refused: {error}")
                    in_flight = i
                    counts["killed_mid_edit"] += 1
                    break
                if retry:
                    key = ("retries_answered_as_applied" if lines[0]["repeated_edit"]
                           else "retries_applied_now")
                    counts[key] += 1
                acked.add(i)
                in_flight = None
            killer.join()
            if server.process.poll() is None:
                server.kill()
            server.stop()
            # A new server on the same pack: the log must replay.
            server = Server(binaries["tf-server"], pack, server_log + f".{round_number + 1}",
                            extra=extra)
            v, _ = version(tf_client, server.target)
            applied_in_flight = in_flight is not None and v == len(acked) + 1
            if v != len(acked) and not applied_in_flight:
                raise Failure(f"round {round_number}: terrain version {v} after {len(acked)} "
                              f"answered edits (in flight: {in_flight})")
            if applied_in_flight:
                counts["in_flight_found_applied"] += 1
            now = heights(tf_client, server.target, centres)
            for i, (h, h0) in enumerate(zip(now, base)):
                raised = abs(h - (h0 + RAISE)) < 1e-3
                unchanged = h == h0
                if i in acked and not raised:
                    raise Failure(f"round {round_number}: answered edit {i} is not in the "
                                  f"replayed terrain ({h0} -> {h})")
                if i not in acked and i != in_flight and not unchanged:
                    raise Failure(f"round {round_number}: disk {i} changed without an edit")
                if i == in_flight and not (raised or unchanged):
                    raise Failure(f"round {round_number}: the edit in flight applied partly")
            log(f"round {round_number + 1}/{rounds}: killed after {kill_after:.2f} s, version "
                f"{v}, {len(acked)} edits answered" +
                (f", edit {in_flight} in flight ({'on disk' if applied_in_flight else 'lost'})"
                 if in_flight is not None else ""))
        # The last edit in flight, sent again; then every edit applied once.
        if in_flight is not None:
            code, lines, error = send(in_flight)
            if code != 0:
                raise Failure(f"the last retry failed: {error}")
            acked.add(in_flight)
        v, _ = version(tf_client, server.target)
        if v != len(acked):
            raise Failure(f"terrain version {v} after {len(acked)} distinct edits")
        now = heights(tf_client, server.target, centres)
        for i in acked:
            if abs(now[i] - (base[i] + RAISE)) >= 1e-3:
                raise Failure(f"edit {i} applied {(now[i] - base[i]) / RAISE:.2f} times")
    finally:
        server.stop()
        if redis:
            redis.stop()
    counts["edits_answered"] = len(acked)
    counts["log_bytes"] = os.path.getsize(log_path)
    print(json.dumps(counts))
    log("every answered edit survived every kill, each applied once")
    return 0


if __name__ == "__main__":
    procs.run_main(main, "edit-kill-loop")
