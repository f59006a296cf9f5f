"""scripts/scaleout-check's work: tf-server replicas on one pack behind nginx balancing gRPC, on
loopback; tf-load runs a crowd through nginx and one replica is killed with SIGKILL halfway.
The followers reconnect through nginx to a surviving replica and resume from their hints: the
run must end with no lost, duplicated or out-of-order answer and the sampled heights right.
Reports the time to recover and the latency spike. nginx runs with its own config and prefix
under --out; no system service is touched.

With --edit-every S the replicas share their edits through a redis-server the check starts
(tf-server --edit-feed): tf-load edits the terrain every S seconds through nginx (any replica
takes it), every checked answer is compared with the terrain of the version it names, no stream
may see an older version than it saw before (the followers send the version they last saw), and
the killed replica is restarted on its port; a second replica is then killed for good, so that
streams fail over to the restarted one. At the end every live replica must report the same
version, the number of edits made, and answer a grid of probes bit for bit alike."""

import argparse
import json
import os
import shutil
import subprocess
import sys
import threading
import time

import procs
from procs import Failure, Server

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

NGINX_CONF = """\
# Written by scripts/scaleout-check: gRPC over HTTP/2 balanced across the replicas.
worker_processes 1;
daemon off;
pid {work}/nginx.pid;
error_log {work}/nginx-error.log warn;
events {{ worker_connections 4096; }}
http {{
    access_log off;
    client_body_temp_path {work}/tmp/body;
    proxy_temp_path {work}/tmp/proxy;
    fastcgi_temp_path {work}/tmp/fastcgi;
    uwsgi_temp_path {work}/tmp/uwsgi;
    scgi_temp_path {work}/tmp/scgi;
    upstream terrain {{
{servers}
    }}
    server {{
        listen 127.0.0.1:{port} http2;
        # A Follow stream is one long request: no body limit, long timeouts.
        client_max_body_size 0;
        client_body_timeout 3600s;
        location / {{
            grpc_pass grpc://terrain;
            grpc_read_timeout 3600s;
            grpc_send_timeout 3600s;
            # A new stream whose replica is gone goes to the next one.
            grpc_next_upstream error timeout http_502 http_503 non_idempotent;
        }}
    }}
}}
"""


def log(message):
    procs.log("scaleout-check", message)


class Nginx(procs.Listener):
    def __init__(self, binary, work, replicas, restarting=False):
        self.work = work
        for sub in ("body", "proxy", "fastcgi", "uwsgi", "scgi"):
            os.makedirs(os.path.join(work, "tmp", sub), exist_ok=True)
        self.port = procs.free_port()
        # A replica restarted is tried again soon; one killed for good is left alone.
        fail_timeout = "1s" if restarting else "30s"
        servers = "\n".join(f"        server {r.target} max_fails=1 fail_timeout={fail_timeout};"
                            for r in replicas)
        conf = os.path.join(work, "nginx.conf")
        with open(conf, "w") as f:
            f.write(NGINX_CONF.format(work=work, servers=servers, port=self.port))
        self.log = open(os.path.join(work, "nginx.out"), "w")
        self.process = subprocess.Popen(
            [binary, "-p", work, "-c", conf, "-e", os.path.join(work, "nginx-error.log")],
            stdout=self.log, stderr=subprocess.STDOUT)
        self.wait_listening(self.port, "nginx", lambda: ": " + open(
            os.path.join(work, "nginx-error.log")).read())
        self.target = f"127.0.0.1:{self.port}"

    def stop(self):
        super().stop()
        self.log.close()


def streams_opened(replica):
    return replica.text().count("follow stream opened")


def recovery(report, kill_unix_s):
    """From the timeline: the latency before the kill, and after it the spike (the slowest answer:
    an update caught in the kill, answered by a surviving replica) and how long until the answers
    flow as before (the end of the last bin whose slowest answer exceeds max(10 ms, 3 x the
    median bin's slowest answer before the kill))."""
    timeline = report["timeline"]
    bin_s, origin = timeline["bin_s"], timeline["origin_unix_s"]
    kill_bin = int((kill_unix_s - origin) / bin_s)
    latencies = timeline["max_latency_us"]
    before = [v for v in latencies[max(0, kill_bin - 30):kill_bin] if v > 0]
    baseline = sorted(before)[len(before) // 2] if before else 0
    threshold = max(10_000.0, 3 * baseline)
    after = latencies[kill_bin:]
    slow = [i for i, v in enumerate(after) if v > threshold]
    gap_bins = 0
    answers = timeline["answers"][kill_bin:]
    for i, n in enumerate(answers):  # the longest run of bins without an answer after the kill
        if n == 0:
            run = 1
            while i + run < len(answers) and answers[i + run] == 0:
                run += 1
            gap_bins = max(gap_bins, run)
    return {
        "kill_at_s": round(kill_unix_s - origin, 3),
        "median_bin_max_latency_before_ms": round(baseline / 1000, 2),
        "threshold_ms": round(threshold / 1000, 2),
        "spike_ms": round(max(after, default=0) / 1000, 2),
        "recovered_after_s": round((slow[-1] + 1) * bin_s, 2) if slow else 0.0,
        "longest_gap_without_answers_s": round(gap_bins * bin_s, 2),
    }


def replicas_agree(tf_client, replicas):
    """Each replica's terrain version (once they stop changing) and whether a 20 x 20 grid of
    probes gets the same heights, bit for bit, from all of them."""
    def client(target, *args):
        run = subprocess.run([tf_client, "--server", target, "--timeout", "10", "--json", *args],
                             capture_output=True, text=True)
        if run.returncode != 0:
            raise Failure(f"tf-client {args[0]} on {target}: {run.stderr.strip()}")
        return [json.loads(line) for line in run.stdout.splitlines() if line.startswith("{")]

    deadline = time.monotonic() + 10
    while True:  # the last edit reaches every replica within milliseconds
        versions = [client(r.target, "info")[0]["terrain_version"] for r in replicas]
        if len(set(versions)) == 1 or time.monotonic() > deadline:
            break
        time.sleep(0.1)
    info = client(replicas[0].target, "info")[0]
    probes = procs.probe_grid(info)
    answers = [[line["height"] for line in client(r.target, "query", "--", *probes)]
               for r in replicas]
    return {"versions": versions, "probes_alike": all(a == answers[0] for a in answers)}


def main():
    parser = argparse.ArgumentParser(prog="scripts/scaleout-check", description=__doc__)
    parser.add_argument("--build-dir", default=os.path.join(HERE, "build"))
    parser.add_argument("--out", default=os.path.join(HERE, "build", "scaleout-check"))
    parser.add_argument("--terrain", default=os.path.join(HERE, "data", "default_terrain.asc"),
                        help="input of the pack the replicas serve (default: the bundled DEM)")
    parser.add_argument("--replicas", type=int, default=3)
    parser.add_argument("--entities", type=int, default=3000)
    parser.add_argument("--streams", type=int, default=30)
    parser.add_argument("--rate", type=float, default=30)
    parser.add_argument("--seconds", type=float, default=20)
    parser.add_argument("--kill-at", type=float, default=8, help="seconds into the run")
    parser.add_argument("--edit-every", type=float, default=0,
                        help="seconds between edits, shared through Redis (0: no edits)")
    parser.add_argument("--restart-after", type=float, default=None,
                        help="seconds after the kill to restart the replica on its port "
                             "(default: 2 with --edit-every, else never)")
    parser.add_argument("--short", action="store_true",
                        help="the test suite's version: 2 replicas, 6 s, kill at 2.5 s (with "
                             "--edit-every: 3 replicas, 8 s, restarted 1.5 s after the kill, "
                             "another killed 1 s later)")
    parser.add_argument("--nginx", default=shutil.which("nginx") or "/usr/sbin/nginx")
    options = parser.parse_args()
    if options.short:
        options.replicas, options.seconds, options.kill_at = 2, 6, 2.5
        options.entities, options.streams = 600, 12
        if options.edit_every > 0:
            options.replicas, options.seconds, options.restart_after = 3, 8, 1.5
    if options.restart_after is None:
        options.restart_after = 2.0 if options.edit_every > 0 else -1
    if options.replicas < 2:
        parser.error("--replicas must be at least 2: one is killed")
    if not os.access(options.nginx, os.X_OK):
        raise Failure(f"nginx not found ({options.nginx}); scripts/setup installs it")
    tools = procs.binaries(options.build_dir, ("tf-server", "tf-pack", "tf-load", "tf-client"))
    os.makedirs(options.out, exist_ok=True)
    work = os.path.realpath(options.out)
    pack = os.path.join(work, "terrain.pack")
    procs.build_pack(tools["tf-pack"], options.terrain, pack)

    replicas, nginx, redis = [], None, None
    restarted = None
    try:
        extras = []
        if options.edit_every > 0:
            shutil.rmtree(os.path.join(work, "redis"), ignore_errors=True)  # a fresh feed
            redis = procs.Redis(os.path.join(work, "redis"))
            for i in range(options.replicas):
                edits = os.path.join(work, f"edits-{i}")
                shutil.rmtree(edits, ignore_errors=True)
                os.makedirs(edits)
                extras.append(("--edits-dir", edits, "--edit-feed", redis.url))
        else:
            extras = [()] * options.replicas
        for i in range(options.replicas):
            replicas.append(Server(tools["tf-server"], pack, os.path.join(work, f"replica-{i}.log"),
                                   extra=extras[i]))
        nginx = Nginx(options.nginx, work, replicas, restarting=options.restart_after >= 0)
        log(f"{len(replicas)} replicas on {', '.join(r.target for r in replicas)}; "
            f"nginx on {nginx.target}")
        command = [tools["tf-load"], "--server", nginx.target, "--entities",
                   str(options.entities), "--streams", str(options.streams), "--rate",
                   str(options.rate), "--batch", "0", "--duration", str(options.seconds),
                   "--warmup", "0", "--check-pack", pack, "--check-every", "13", "--json",
                   "--label", "scaleout"]
        if options.edit_every > 0:
            command += ["--edit-every", str(options.edit_every)]
        log(" ".join(command[1:]))
        load = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        output = {}
        reader = threading.Thread(target=lambda: output.update(
            zip(("stdout", "stderr"), load.communicate())))
        reader.start()
        time.sleep(options.kill_at + 0.1)  # tf-load starts sending 0.1 s after it starts
        victim = max(replicas, key=streams_opened)
        opened = {r.target: streams_opened(r) for r in replicas}
        kill_unix_s = time.time()
        victim.kill()
        log(f"killed the replica on {victim.target} (streams opened so far: {opened})")
        if options.restart_after >= 0:
            time.sleep(options.restart_after)
            index = replicas.index(victim)
            restarted = Server(tools["tf-server"], pack,
                               os.path.join(work, f"replica-{index}.restarted.log"),
                               extra=extras[index], listen=victim.target)
            replicas[index] = restarted
            log(f"restarted the replica on {victim.target}")
            if options.edit_every > 0:
                # Another replica killed for good: its streams fail over, some of them to the
                # restarted one, and none may see an older version than it saw before.
                time.sleep(1.0)
                second = max((r for r in replicas if r is not restarted), key=streams_opened)
                second.kill()
                log(f"killed the replica on {second.target} for good")
        reader.join(timeout=options.seconds + 180)
        if reader.is_alive():
            load.kill()
            raise Failure("tf-load did not finish")
        if not output.get("stdout", "").strip():
            raise Failure(f"tf-load failed ({load.returncode}): {output.get('stderr', '')}")
        result = json.loads(output["stdout"])
        live = [r for r in replicas if r.process.poll() is None]
        agreement = replicas_agree(tools["tf-client"], live) if redis else None
    finally:
        if nginx:
            nginx.stop()
        for r in replicas:
            r.stop()
        if redis:
            redis.stop()
    report = result["service"]
    summary = {
        "replicas": options.replicas, "entities": options.entities, "streams": options.streams,
        "rate_hz": options.rate, "seconds": options.seconds,
        "streams_opened_before_kill": opened, "killed": victim.target,
        "sent": report["sent"], "answered": report["answered"], "lost": report["lost"],
        "duplicates": report["duplicates"], "out_of_order": report["out_of_order"],
        "errors": report["errors"], "heights_checked": report["checked"],
        "height_mismatches": report["mismatches"], "reconnects": report["reconnects"],
        "resent_updates": report["resent"], "dropped_duplicates": report["dropped_duplicates"],
        "latency_us": report["latency_us"], **recovery(report, kill_unix_s),
        "restarted": restarted is not None,
        "streams_opened_on_restarted": streams_opened(restarted) if restarted else 0,
    }
    if agreement is not None:
        edits = report["edits"]
        summary.update({
            "edits": edits["count"], "edit_retries": edits["retries"],
            "edit_answer_p50_ms": edits["answer_p50_ms"],
            "edit_visible_p50_ms": edits["visible_p50_ms"],
            "edit_visible_max_ms": edits["visible_max_ms"],
            "version_regressions": report["version_regressions"],
            "replica_versions": agreement["versions"],
            "probes_alike": agreement["probes_alike"],
        })
    with open(os.path.join(work, "scaleout.json"), "w") as f:
        json.dump({"summary": summary, "tf_load": result}, f, indent=1)
    for key, value in summary.items():
        print(f"{key:32} {value}")
    problems = []
    if not report["correct"]:
        problems.append("answers lost, duplicated, out of order or wrong")
    if report["reconnects"] == 0:
        problems.append("no follower reconnected: the kill hit no stream")
    if report["checked"] == 0:
        problems.append("no height was checked")
    if agreement is not None:
        if report["edits"]["count"] == 0:
            problems.append("no edit was made")
        if set(agreement["versions"]) != {report["edits"]["count"]}:
            problems.append(f"the replicas report versions {agreement['versions']} after "
                            f"{report['edits']['count']} edits")
        if not agreement["probes_alike"]:
            problems.append("the replicas answer the probes differently")
        if restarted is not None and streams_opened(restarted) == 0:
            # nginx chose the other survivor for every stream: the floor was still checked on
            # each failover, only not against the replica that caught up.
            log("note: no stream failed over to the restarted replica")
    if problems:
        log("FAILED: " + "; ".join(problems) + f" ({output.get('stderr', '').strip()})")
        return 1
    log(f"passed; wrote {work}/scaleout.json")
    return 0


if __name__ == "__main__":
    procs.run_main(main, "scaleout-check")
