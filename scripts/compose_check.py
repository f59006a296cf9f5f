"""scripts/compose-check's work: docker/compose.yaml brought up as a user would (base images from
scripts/docker-base, every image built here), then tf-load from a container on the compose
network through nginx (TLS, a token, heights checked against the pack) while one failure at a
time is injected:

  kill       one replica container is killed (docker kill: SIGKILL), started again afterwards
  partition  one replica is cut off the network (docker network disconnect), then reconnected
  rolling    the replicas are replaced one by one by a rebuilt image (each drains on SIGTERM)
  edits      tf-load edits the terrain every 2 s through nginx (the replicas share edits through
             the compose file's redis, --edit-feed) while one replica is killed and started
             again; every checked answer is compared with the version it names, and at the end
             the three replicas must report the same version, the number of edits made, and
             answer a grid of probes alike

Prometheus (the compose file's monitoring profile) scrapes the replicas throughout; at the end every
replica must be up in it and every metric docker/grafana/terrain-follow.json reads must have series.

For each: updates sent and answered, lost, duplicated, out of order, heights checked, the longest
any update waited for its answer, how long after the event answers took 10 ms or more, and the
share of 100 ms bins that already held such an answer before the event (the host's own noise). Exits
non-zero on any loss or wrong answer; removes every container, network and volume it made.
"""

import argparse
import json
import os
import re
import subprocess
import sys
import threading
import time
import urllib.parse
import urllib.request

import procs
from procs import Failure

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SERVERS = ("server-1", "server-2", "server-3")
SLOW_MS = 10.0


def log(message):
    procs.log("compose-check", message)


class Compose:
    """docker-compose (or `docker compose`) on docker/compose.yaml under one project name."""

    def __init__(self, project, env, source):
        self.project = project
        self.file = os.path.join(source, "docker", "compose.yaml")
        self.env = dict(os.environ, **env)
        probe = subprocess.run(["docker-compose", "version"], capture_output=True)
        self.command = ["docker-compose"] if probe.returncode == 0 else ["docker", "compose"]

    def run(self, *args, check=True, capture=False, timeout=1800):
        command = self.command + ["-p", self.project, "-f", self.file, *args]
        done = subprocess.run(command, env=self.env, text=True, timeout=timeout,
                              capture_output=capture)
        if check and done.returncode != 0:
            raise Failure(f"{' '.join(command)} failed ({done.returncode})"
                          + (f": {done.stderr.strip()[-2000:]}" if capture else ""))
        return done

    def container(self, service):
        out = self.run("ps", "-q", service, capture=True).stdout.split()
        if not out:
            raise Failure(f"no container for {service}")
        return out[0]

    def network(self):
        return f"{self.project}_default"


def snapshot(out):
    """The tree as it is now (git's tracked files and the untracked ones it does not ignore),
    copied to `out`: the images are built from it, so edits made meanwhile change nothing."""
    import shutil
    target = os.path.join(out, "source")
    shutil.rmtree(target, ignore_errors=True)
    listed = subprocess.run(["git", "-C", HERE, "ls-files", "-co", "--exclude-standard", "-z"],
                            capture_output=True)
    if listed.returncode == 0:
        names = [n for n in listed.stdout.decode().split("\0") if n]
    else:  # not a checkout (a tarball): everything but build trees
        names = [os.path.relpath(os.path.join(d, f), HERE)
                 for d, dirs, files in os.walk(HERE)
                 for f in files if not os.path.relpath(d, HERE).startswith("build")]
    for name in names:
        source = os.path.join(HERE, name)
        if os.path.isfile(source):
            os.makedirs(os.path.dirname(os.path.join(target, name)), exist_ok=True)
            shutil.copy2(source, os.path.join(target, name))
    return target


def docker(*args, check=True):
    done = subprocess.run(["docker", *args], capture_output=True, text=True)
    if check and done.returncode != 0:
        raise Failure(f"docker {' '.join(args)} failed: {done.stderr.strip()}")
    return done.stdout.strip()


def reload_nginx(compose):
    """nginx resolves the replicas' names when it (re)loads its configuration: after a replica
    came back with another address, a graceful reload points it there (streams in flight stay
    on the old workers until they end)."""
    docker("exec", compose.container("nginx"), "nginx", "-s", "reload")


def wait_healthy(compose, services, timeout=180):
    deadline = time.monotonic() + timeout
    for service in services:
        while True:
            state = docker("inspect", "--format", "{{.State.Health.Status}}",
                           compose.container(service), check=False)
            if state == "healthy":
                break
            if time.monotonic() > deadline:
                raise Failure(f"{service} not healthy after {timeout} s (state {state})")
            time.sleep(1)


def dashboard_metrics():
    """The server's metric names the Grafana dashboard's expressions read (as DashboardTest
    finds them)."""
    with open(os.path.join(HERE, "docker", "grafana", "terrain-follow.json")) as f:
        dashboard = json.load(f)
    names = set()
    for panel in dashboard["panels"]:
        for target in panel["targets"]:
            names.update(re.findall(r"\b(?:terrain|grpc_server|process)_[a-z0-9_]+\b",
                                    target["expr"]))
    return sorted(names)


def prometheus_query(port, query):
    url = f"http://127.0.0.1:{port}/api/v1/query?" + urllib.parse.urlencode({"query": query})
    with urllib.request.urlopen(url, timeout=10) as response:
        answer = json.load(response)
    if answer.get("status") != "success":
        raise Failure(f"Prometheus refused {query!r}: {answer}")
    return answer["data"]["result"]


def check_prometheus(port, timeout=90):
    """Every replica up in Prometheus, and a series for every metric on the dashboard."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            up = {r["metric"]["instance"]: r["value"][1]
                  for r in prometheus_query(port, 'up{job="terrain-follow"}')}
        except OSError:
            up = {}
        if len(up) == 3 and set(up.values()) == {"1"}:
            break
        if time.monotonic() > deadline:
            raise Failure(f"Prometheus does not see the three replicas up after {timeout} s: {up}")
        time.sleep(2)
    missing = [m for m in dashboard_metrics()
               if not prometheus_query(port, f'count({{__name__="{m}",job="terrain-follow"}})')]
    if missing:
        raise Failure(f"no series in Prometheus for the dashboard's {', '.join(missing)}")
    # Over the whole run, restarts included (increase() sees a replaced replica's counter
    # start again): the loads' updates were scraped.
    updates = prometheus_query(port, 'sum(increase(terrain_updates_total{job="terrain-follow"}[2h]))')
    counted = float(updates[0]["value"][1]) if updates else 0.0
    if counted <= 0:
        raise Failure("Prometheus counted no Follow updates over the run's loads")
    log(f"Prometheus: 3 replicas up, {len(dashboard_metrics())} dashboard metrics all there, "
        f"about {counted:,.0f} Follow updates counted over the run")


def load(compose, seconds, entities, streams, reports, extra=(), token="/certs/loadtest.token"):
    """tf-load through nginx in a container on the compose network; returns its JSON report.

    tf-load writes the report into `reports` (a host folder mounted into the container): output
    attached through compose, or read back with `docker logs`, came back cut at a multiple of
    4 KiB here (docker/compose#658, moby/moby#49655), and the report is one long line."""
    name = f"load-{int(time.time() * 1000)}.json"
    command = ["tf-load", "--server", "nginx:50051", "--tls-ca", "/certs/ca.crt",
               "--token-file", token, "--entities", str(entities),
               "--streams", str(streams), "--rate", "30", "--batch", "50", "--duration",
               str(seconds), "--warmup", "2", "--answer-timeout", "2", "--flush-timeout", "60",
               "--check-pack", "/packs/terrain.pack", "--json", *extra]
    done = compose.run("--profile", "loadtest", "run", "--rm", "--no-deps", "-T", "-v",
                       f"{reports}:/reports", "loadtest", "sh", "-c",
                       f'exec "$@" > /reports/{name}', "sh", *command,
                       check=False, capture=True, timeout=seconds + 300)
    path = os.path.join(reports, name)
    if not os.path.exists(path) or os.path.getsize(path) == 0:
        raise Failure(f"tf-load gave no report ({done.returncode}): {done.stderr.strip()[-2000:]}")
    with open(path) as f:
        report = json.load(f)["service"]
    report["exit_code"] = done.returncode
    if done.returncode != 0:
        log(f"tf-load exited {done.returncode}: {done.stderr.strip()[-2000:]}")
    return report


def summarise(name, report, event_unix_s):
    timeline = report["timeline"]
    origin, width = timeline["origin_unix_s"], timeline["bin_s"]
    slow = [i for i, us in enumerate(timeline["max_latency_us"]) if us >= SLOW_MS * 1000]
    first_event_bin = int((event_unix_s - origin) / width)
    after = [i for i in slow if i >= first_event_bin]
    recovery_s = max(0.0, (after[-1] + 1) * width - (event_unix_s - origin)) if after else 0.0
    # How often the machine was already slow before the failure: a recovery time is only
    # meaningful when this is near 0 (a saturated host keeps slow bins to the run's end).
    before = min(first_event_bin, len(timeline["max_latency_us"]))
    slow_before_pct = 100.0 * sum(1 for i in slow if i < before) / before if before else 0.0
    return {"phase": name, "sent": report["sent"], "answered": report["answered"],
            "lost": report["lost"], "duplicates": report["duplicates"],
            "out_of_order": report["out_of_order"], "errors": report["errors"],
            "checked": report["checked"], "mismatches": report["mismatches"],
            "reconnects": report["reconnects"], "resent": report["resent"],
            "stalls": report.get("stalls", 0), "longest_wait_ms": report["latency_us"]["max"] / 1000,
            "p99_ms": report["latency_us"]["p99"] / 1000, "recovery_s": round(recovery_s, 2),
            "slow_bins_before_pct": round(slow_before_pct, 1),
            "correct": report["correct"] and report["exit_code"] == 0}


def record(phases, phase):
    log(json.dumps(phase))  # as it comes: a later phase's failure leaves this one on record
    phases.append(phase)


def during_load(compose, seconds, entities, streams, reports, at_s, action, **load_options):
    """Runs tf-load for `seconds` and `action()` `at_s` seconds into it; returns the report and
    the wall-clock time of the action."""
    result = {}

    def run():
        try:
            result["report"] = load(compose, seconds, entities, streams, reports, **load_options)
        except Exception as e:  # re-raised below, in the caller's thread
            result["error"] = e

    thread = threading.Thread(target=run)
    thread.start()
    time.sleep(at_s + 5)  # the container's start and tf-load's first call come first
    result["event"] = time.time()
    action()
    thread.join()
    if "error" in result:
        raise result["error"]
    return result["report"], result["event"]


def replica_answers(container):
    """`container`'s terrain version and its heights on a 20 x 20 grid of probes (tf-client in
    the replica's own container, over TLS to its own port)."""
    def client(*args):
        out = docker("exec", container, "tf-client", "--server", "127.0.0.1:50051", "--tls-ca",
                     "/certs/ca.crt", "--tls-server-name", "localhost", "--token-file",
                     "/certs/editor.token", "--json", *args)
        return [json.loads(line) for line in out.splitlines() if line.startswith("{")]

    info = client("info")[0]
    probes = procs.probe_grid(info)
    return info["terrain_version"], [line["height"] for line in client("query", "--", *probes)]


def main():
    parser = argparse.ArgumentParser(prog="scripts/compose-check", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=40, help="tf-load run per failure")
    parser.add_argument("--entities", type=int, default=1500)
    parser.add_argument("--streams", type=int, default=30)
    parser.add_argument("--short", action="store_true",
                        help="20 s runs of 600 entities over 12 streams (CI)")
    parser.add_argument("--keep", action="store_true", help="leave the deployment up")
    parser.add_argument("--out", default=os.path.join(HERE, "build", "compose-check"))
    options = parser.parse_args()
    if options.short:
        options.seconds, options.entities, options.streams = 20, 600, 12
    os.makedirs(options.out, exist_ok=True)
    project = f"tfcheck{os.getpid()}"
    source = snapshot(options.out)
    reports = os.path.join(options.out, "reports")  # tf-load's, written as the image's user
    os.makedirs(reports, exist_ok=True)
    os.chmod(reports, 0o777)
    prometheus_port = procs.free_port()
    compose = Compose(project, {"TERRAIN_IMAGE_TAG": project, "TERRAIN_PORT": str(procs.free_port()),
                                "TERRAIN_PROMETHEUS_PORT": str(prometheus_port),
                                "DOCKER_BUILDKIT": "0", "COMPOSE_DOCKER_CLI_BUILD": "0"}, source)
    phases = []
    started = time.monotonic()
    try:
        subprocess.run([os.path.join(HERE, "scripts", "docker-base")], check=True)
        log(f"building the images and bringing {project} up")
        compose.run("--profile", "monitoring", "build")
        compose.run("--profile", "monitoring", "up", "-d")
        wait_healthy(compose, SERVERS)
        log(f"up in {time.monotonic() - started:.0f} s: "
            + ", ".join(f"{s} {docker('inspect', '--format', '{{.State.Health.Status}}', compose.container(s))}"
                        for s in SERVERS))
        image = f"terrain-follow:{project}"
        size_mb = int(docker("image", "inspect", "--format", "{{.Size}}", image)) / 1e6
        log(f"runtime image {image}: {size_mb:.0f} MB")
        at = options.seconds / 3

        # (a) kill
        victim = compose.container("server-1")
        report, event = during_load(compose, options.seconds, options.entities, options.streams,
                                    reports, at, lambda: docker("kill", victim))
        record(phases, summarise("kill server-1", report, event))
        # A killed container stays down (Docker counts `docker kill` as a stop: no restart
        # policy); start it again for the next phase.
        docker("start", victim)
        wait_healthy(compose, SERVERS)
        reload_nginx(compose)

        # (b) partition
        cut = compose.container("server-2")

        def partition():
            docker("network", "disconnect", compose.network(), cut)
            time.sleep(5)
            docker("network", "connect", "--alias", "server-2", compose.network(), cut)
            reload_nginx(compose)  # its address may have changed

        report, event = during_load(compose, options.seconds, options.entities, options.streams,
                                    reports, at, partition)
        record(phases, summarise("partition server-2 for 5 s", report, event))
        wait_healthy(compose, SERVERS)

        # (c) rolling update to a rebuilt image (a new revision label)
        log("rebuilding the runtime image (revision 2)")
        docker("build", "-f", os.path.join(source, "docker", "Dockerfile"), "--build-arg",
               "REVISION=2", "-t", image, source)

        def roll():
            for service in SERVERS:
                compose.run("up", "-d", "--no-deps", service)
                wait_healthy(compose, [service])
                reload_nginx(compose)  # the new container's address

        report, event = during_load(compose, options.seconds * 1.5, options.entities,
                                    options.streams, reports, at, roll)
        record(phases, summarise("rolling update of 3 replicas", report, event))
        revisions = {docker("inspect", "--format",
                            '{{index .Config.Labels "org.opencontainers.image.revision"}}',
                            compose.container(s)) for s in SERVERS}
        if revisions != {"2"}:
            raise Failure(f"after the rolling update the replicas run revisions {revisions}")
        check_prometheus(prometheus_port)

        # (d) live edits, shared through redis, while a replica is killed and started again.
        # Last: the edits stay, and the other phases check against the pack as built.
        bounced = compose.container("server-3")

        def bounce():
            docker("kill", bounced)
            time.sleep(2)
            docker("start", bounced)

        report, event = during_load(compose, options.seconds, options.entities, options.streams,
                                    reports, at, bounce, extra=("--edit-every", "2"),
                                    token="/certs/editor.token")
        edits = report["edits"]
        phase = summarise("edits, server-3 killed", report, event)
        wait_healthy(compose, SERVERS)
        answers = {s: replica_answers(compose.container(s)) for s in SERVERS}
        for _ in range(50):  # the last edit reaches every replica within milliseconds
            if len({version for version, _ in answers.values()}) == 1:
                break
            time.sleep(0.1)
            answers = {s: replica_answers(compose.container(s)) for s in SERVERS}
        versions = {s: version for s, (version, _) in answers.items()}
        alike = len({tuple(heights) for _, heights in answers.values()}) == 1
        log(f"edits: {edits['count']} made (answered p50 {edits['answer_p50_ms']} ms, on every "
            f"stream p50 {edits['visible_p50_ms']} ms later, {edits['retries']} retried); "
            f"replica versions {versions}; probes alike: {alike}; "
            f"{report['version_regressions']} answers from an older version than seen")
        phase.update({"edits": edits["count"], "edit_answer_p50_ms": edits["answer_p50_ms"],
                      "edit_visible_p50_ms": edits["visible_p50_ms"],
                      "version_regressions": report["version_regressions"],
                      "replica_versions": versions, "probes_alike": alike})
        if edits["count"] == 0 or set(versions.values()) != {edits["count"]} or not alike:
            phase["correct"] = False
        record(phases, phase)
    finally:
        if not options.keep:
            compose.run("--profile", "loadtest", "--profile", "monitoring", "down", "-v",
                        "--remove-orphans", check=False)
            for suffix in ("", "-tools", "-nginx", "-certs", "-prometheus", "-redis"):
                docker("image", "rm", f"terrain-follow{suffix}:{project}", check=False)
    with open(os.path.join(options.out, "compose-check.json"), "w") as f:
        json.dump({"phases": phases, "image_mb": round(size_mb, 1)}, f, indent=1)
    print(f"{'phase':<30} {'sent':>9} {'answered':>9} {'lost':>5} {'dup':>4} {'order':>5} "
          f"{'heights':>13} {'reconnects':>10} {'stalls':>6} {'longest ms':>10} {'back <10ms s':>12} "
          f"{'slow before':>11}")
    for p in phases:
        print(f"{p['phase']:<30} {p['sent']:>9,} {p['answered']:>9,} {p['lost']:>5} "
              f"{p['duplicates']:>4} {p['out_of_order']:>5} "
              f"{p['checked'] - p['mismatches']:>6}/{p['checked']:<6} {p['reconnects']:>10} "
              f"{p['stalls']:>6} {p['longest_wait_ms']:>10.0f} {p['recovery_s']:>12.2f} "
              f"{p['slow_bins_before_pct']:>10.1f}%")
    print(f"runtime image: {size_mb:.0f} MB")
    wrong = [p["phase"] for p in phases if not p["correct"]]
    if wrong:
        log(f"answers lost, duplicated, out of order or wrong in: {', '.join(wrong)}")
        return 1
    return 0


if __name__ == "__main__":
    procs.run_main(main, "compose-check")
