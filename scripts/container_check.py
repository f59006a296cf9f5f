"""scripts/container-check's work: docker/Dockerfile's runtime and tools images built and checked
end to end, also where no Docker engine runs.

With a Docker engine (`docker info` succeeds): the base images of scripts/docker-base, docker build
(the classic builder), docker run --network host. Without one (or with
CONTAINER_CHECK_ENGINE=buildah; buildah and debootstrap are installed with apt-get when missing):
the same base images made by scripts/docker-base --engine buildah, `buildah bud --pull=never
--isolation chroot`, and the servers run with `buildah run --isolation chroot --network host` as
the image's user.

Checks, against servers on free loopback ports: tf-client health (SERVING) and the image's own
HEALTHCHECK command, tf-client info (the bundled terrain), heights at grid samples of
data/default_terrain.asc (QueryHeights and a Follow stream: exactly the file's values), a
random-walk Follow summary, Prometheus /metrics, a SIGTERM drain; then the compose flow: tf-pack
build into a /packs mount, tf-pack verify, a second server on TERRAIN_PACK, a short tf-load
against it; last, docker/nginx.conf (the host's nginx, where installed) in front of three replicas
with TLS on both legs, as compose runs them, and tf-load through it.

Everything it started is stopped on exit; a summary lists each check, the image size and the time
of each stage. Needs root. Takes 15-30 minutes the first time on 2 cores (the image build compiles
the project), a few minutes when the base images and build layers are cached.
"""

import argparse
import json
import os
import re
import shutil
import signal
import struct
import time
import urllib.request

import procs
from container_engines import IMAGE, TOOLS_IMAGE, log, one_line, pick_engine, run
from procs import Failure

HERE = procs.HERE
GRID = os.path.join(HERE, "data", "default_terrain.asc")


# ---- the bundled grid, read once: samples to check and the bounds the server must report ----

def grid_facts(path, picks=((0, 0), (0, -1), (-1, 0), (-1, -1), (None, None), (17, 101),
                            (93, 5), (150, 200), (61, 149), (120, 33))):
    header, rows = {}, []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if not parts:
                continue
            if parts[0][0].isalpha():
                header[parts[0].lower()] = float(parts[1])
            else:
                rows.append(parts)
    ncols, nrows, cell = int(header["ncols"]), int(header["nrows"]), header["cellsize"]
    if "xllcenter" in header:
        x0, y0 = header["xllcenter"], header["yllcenter"]
    else:
        x0, y0 = header["xllcorner"] + cell / 2, header["yllcorner"] + cell / 2
    if len(rows) != nrows or any(len(r) != ncols for r in rows):
        raise Failure(f"{path}: the grid's rows do not match its header")
    samples = []  # (x, y, the height as float32, as the pack holds it)
    for r, c in picks:
        r = nrows // 2 if r is None else r % nrows
        c = ncols // 2 if c is None else c % ncols
        height = struct.unpack("f", struct.pack("f", float(rows[r][c])))[0]
        samples.append((x0 + c * cell, y0 + (nrows - 1 - r) * cell, height))
    bounds = [x0, y0, x0 + (ncols - 1) * cell, y0 + (nrows - 1) * cell]
    return samples, bounds


def json_lines(text):
    return [json.loads(line) for line in text.splitlines() if line.strip().startswith("{")]


def compare_heights(samples, text):
    """None when every answer is OK with exactly the grid's height, else what is wrong."""
    expected = {(x, y): h for x, y, h in samples}
    got = json_lines(text)
    bad = [f"({g['x']}, {g['y']}): {g.get('status')} {g.get('height')!r}, file "
           f"{expected.get((g['x'], g['y']))!r}" for g in got
           if g.get("status") != "OK" or g.get("height") != expected.get((g["x"], g["y"]))]
    if len(got) != len(expected):
        bad.append(f"{len(got)} answers for {len(expected)} points")
    return "; ".join(bad[:4]) or None


# ---- the run: stages and checks ----

class Report:
    def __init__(self):
        self.stages, self.checks, self.current = [], [], None

    def stage(self, name):
        self.end_stage()
        self.current = (name, time.monotonic())
        log(f"== stage: {name}")

    def end_stage(self):
        if self.current:
            name, started = self.current
            self.stages.append((name, f"{time.monotonic() - started:.0f} s"))
            self.current = None

    def check(self, name, passed, detail):
        self.checks.append((name, ("PASS" if passed else "FAIL") + (f": {detail}" if detail else "")))
        log(f"{'PASS' if passed else 'FAIL'} {name}: {detail}")

    def skip(self, name, why):
        self.checks.append((name, f"SKIPPED: {why}"))
        log(f"SKIP {name}: {why}")

    def failed(self):
        return sum(1 for _, r in self.checks if r.startswith("FAIL"))

    def print(self, engine, work_dir, image_size, started):
        if self.current:
            name, at = self.current
            self.stages.append((name, f"FAILED after {time.monotonic() - at:.0f} s"))
            self.current = None
        print(f"\ncontainer-check summary ({engine}, image {IMAGE}, work dir {work_dir})")
        for name, took in self.stages:
            print(f"  stage {name:<34} {took}")
        for name, result in self.checks:
            print(f"  check {name:<34} {result}")
        print(f"  image size {image_size}\n  total {time.monotonic() - started:.0f} s")


class Checker:
    def __init__(self, engine, report, work_dir):
        self.engine, self.report, self.work_dir = engine, report, work_dir

    def client(self, args, env=(), stdin=None, image=IMAGE):
        return self.engine.run_in(image, args, env, stdin)

    def start_server(self, name, env=()):
        port, metrics_port = procs.free_port(), procs.free_port()
        while metrics_port == port:
            metrics_port = procs.free_port()
        log_path = os.path.join(self.work_dir, f"{name}.log")
        log(f"starting {name} on 127.0.0.1:{port} (metrics {metrics_port}; log {log_path})")
        self.engine.start_server(name, [f"TERRAIN_LISTEN=127.0.0.1:{port}",
                                        f"TERRAIN_METRICS_LISTEN=127.0.0.1:{metrics_port}",
                                        f"CONTAINER_CHECK_RUN={self.engine.run_id}/{name}", *env],
                                 log_path)
        return port, metrics_port, log_path

    def wait_serving(self, name, port, log_path, env=()):
        deadline = time.monotonic() + 120
        while True:
            if self.client(["tf-client", "health", "--timeout", "2", "--server",
                            f"127.0.0.1:{port}"], env).returncode == 0:
                return
            tail = open(log_path).read()[-2000:]
            if not self.engine.alive(name):
                raise Failure(f"{name} exited before serving ({log_path}): {tail}")
            if time.monotonic() > deadline:
                raise Failure(f"{name} not SERVING after 120 s ({log_path}): {tail}")
            time.sleep(1)

    def expect(self, name, done, judge):
        """Records the check `name` on a finished command: `judge(stdout)` gives (passed,
        detail); a failed command fails with its output."""
        if done.returncode != 0:
            self.report.check(name, False, one_line(done.stdout + done.stderr))
            return None
        try:
            passed, detail = judge(done.stdout)
        except (ValueError, KeyError, StopIteration) as e:
            passed, detail = False, f"{e!r}: {one_line(done.stdout)}"
        self.report.check(name, passed, detail)
        return done.stdout if passed else None


def heights_judge(samples):
    def judge(out):
        wrong = compare_heights(samples, out)
        return wrong is None, wrong or f"{len(samples)} grid samples, heights exactly the file's"
    return judge


def main():
    parser = argparse.ArgumentParser(prog="scripts/container-check", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--keep", action="store_true",
                        help="keep the working containers (buildah) or stopped containers (docker)")
    parser.add_argument("--work-dir", default=os.path.join(HERE, "build", "container-check"),
                        help="logs and the /packs mount (default: build/container-check)")
    options = parser.parse_args()
    if os.geteuid() != 0:
        raise Failure("needs root (buildah's chroot isolation, container storage, debootstrap): "
                      "run it as root, e.g. sudo scripts/container-check")
    work_dir = os.path.abspath(options.work_dir)
    os.makedirs(work_dir, exist_ok=True)
    packs_dir = os.path.join(work_dir, "packs")
    shutil.rmtree(packs_dir, ignore_errors=True)
    os.makedirs(packs_dir)
    samples, bounds = grid_facts(GRID)
    engine = pick_engine(work_dir, packs_dir, f"cc{os.getpid()}")
    report, started, image_size = Report(), time.monotonic(), "-"
    check = Checker(engine, report, work_dir)
    nginx_pid = None
    try:
        report.stage("base images")
        engine.base_images()
        report.stage("image build")
        build_log = os.path.join(work_dir, "build.log")
        log(f"building {TOOLS_IMAGE} and {IMAGE} from docker/Dockerfile (log: {build_log})")
        engine.build("tools", TOOLS_IMAGE, build_log)
        engine.build("", IMAGE, build_log)
        image_size = engine.inspect(IMAGE)
        if not engine.config.get("User"):
            raise Failure("the image has no USER: it should run as a non-root user")
        if not engine.command():
            raise Failure("the image has neither ENTRYPOINT nor CMD")
        log(f"image {IMAGE}: {image_size}; user {engine.config['User']}; command "
            f"{' '.join(engine.command())}; health check {engine.health_command()}")
        uid, gid = engine.user_ids(IMAGE)
        os.chown(packs_dir, uid, gid)  # as a fresh volume would be

        report.stage("server (bundled terrain)")
        port, metrics_port, server_log = check.start_server("server")
        check.wait_serving("server", port, server_log)
        server = ["--server", f"127.0.0.1:{port}"]

        report.stage("checks (bundled terrain)")
        check.expect("tf-client health", check.client(["tf-client", "health", *server]),
                     lambda out: (out.strip() == "SERVING", out.strip()))
        health = engine.health_command()
        if health is None:
            report.check("image HEALTHCHECK", False, "the image has none")
        else:
            check.expect("image HEALTHCHECK",
                         check.client(["sh", "-c", health], [f"TERRAIN_LISTEN=127.0.0.1:{port}"]),
                         lambda out: (True, f"'{health}': {one_line(out)}"))
        if engine.health_status("server") is not None:  # the engine runs HEALTHCHECK itself
            status = engine.health_status("server")
            for _ in range(90):
                if status != "starting":
                    break
                time.sleep(1)
                status = engine.health_status("server")
            report.check("docker health status", status == "healthy", f"'{status}'")

        def info_judge(out):
            info = json_lines(out)[0]
            got = [info["min_x"], info["min_y"], info["max_x"], info["max_y"]]
            ok = info["source_name"] == "default_terrain.asc" and got == bounds and \
                info["epsg"] == 26918
            return ok, (f"source {info['source_name']}, EPSG {info['epsg']}, bounds {got} "
                        f"(grid {bounds}), {info['surface_triangle_count']} triangles")
        info_out = check.expect("tf-client info",
                                check.client(["tf-client", "info", "--json", *server]), info_judge)
        points = [f"{v!r}" for x, y, _ in samples for v in (x, y)]
        check.expect("tf-client query", check.client(["tf-client", "query", "--json", *server,
                                                      *points]), heights_judge(samples))
        check.expect("tf-client follow --path",
                     check.client(["tf-client", "follow", "--json", "--path", "-", *server],
                                  stdin="".join(f"{x!r},{y!r}\n" for x, y, _ in samples)),
                     heights_judge(samples))
        entities, steps = 50, 200

        def summary_judge(out):
            s = json_lines(out)[0]
            want = entities * steps
            ok = s["sent"] == want and s["answered"] == want and s["ok"] == want and \
                s["reconnects"] == 0
            return ok, (f"{s['answered']}/{s['sent']} answered, {s['ok']} OK, "
                        f"{s['tests_per_update']:.2f} tests/update, "
                        f"{s['updates_per_second']:.0f} updates/s")
        check.expect("tf-client follow --summary",
                     check.client(["tf-client", "follow", "--entities", str(entities), "--steps",
                                   str(steps), "--summary", "--json", *server]), summary_judge)
        url = f"http://127.0.0.1:{metrics_port}/metrics"
        try:
            body = urllib.request.urlopen(url, timeout=5).read().decode()
            report.check("metrics", "terrain_updates_total" in body and
                         "grpc_server_handled_total" in body,
                         f"GET {url} has terrain_updates_total and grpc_server_handled_total")
        except OSError as e:
            report.check("metrics", False, f"GET {url}: {e}")
        stop_started = time.monotonic()
        drained = engine.stop("server") and " stopped" in open(server_log).read()
        report.check("SIGTERM stop", drained,
                     f"drained and exited 0 in {time.monotonic() - stop_started:.0f} s" if drained
                     else f"the server did not drain and exit 0 ({server_log})")

        report.stage("pack, pack server, tf-load")
        pack = "/packs/terrain.pack"
        bundled = next((kv.split("=", 1)[1] for kv in engine.config.get("Env") or []
                        if kv.startswith("TERRAIN_TERRAIN=")),
                       "/usr/local/share/terrain-follow/default_terrain.asc")
        built = check.client(["tf-pack", "build", bundled, "-o", pack], image=TOOLS_IMAGE)
        verified = check.client(["tf-pack", "verify", pack], image=TOOLS_IMAGE) \
            if built.returncode == 0 else built
        pack_ok = check.expect("tf-pack build + verify", verified,
                               lambda out: (True, f"{pack} from {bundled}")) is not None
        if pack_ok:
            port2, _, log2 = check.start_server("pack-server", [f"TERRAIN_PACK={pack}"])
            check.wait_serving("pack-server", port2, log2)
            server2 = ["--server", f"127.0.0.1:{port2}"]

            def pack_info_judge(out):
                info = json_lines(out)[0]
                first = json_lines(info_out or "{}")
                same = bool(first) and info["vertex_count"] == first[0]["vertex_count"]
                return same and info["pack_format_version"] != 0, (
                    f"pack id {info['pack_id']}, format {info['pack_format_version']}, "
                    f"layout {info.get('layout')}")
            check.expect("server on TERRAIN_PACK",
                         check.client(["tf-client", "info", "--json", *server2]), pack_info_judge)
            check.expect("tf-client query (pack)",
                         check.client(["tf-client", "query", "--json", *server2, *points]),
                         heights_judge(samples))
            check.expect("tf-load (pack server)",
                         check.client(["tf-load", *server2, "--entities", "200", "--streams", "2",
                                       "--rate", "10", "--duration", "5", "--check-pack", pack]),
                         lambda out: (True, "200 entities, 2 streams, 10 Hz, 5 s, heights "
                                            "checked against the pack"))

        report.stage("balancer (nginx)")
        if not pack_ok:
            report.check("nginx balancer", False, "no pack to serve (tf-pack failed)")
        elif not shutil.which("nginx"):
            report.skip("nginx balancer", "no nginx on this machine (with Debian's nginx "
                                          "installed, docker/nginx.conf is checked too)")
        else:
            nginx_pid = check_balancer(check, report, work_dir, packs_dir, pack, uid, gid)
        report.end_stage()
    finally:
        if nginx_pid:
            try:
                os.kill(nginx_pid, signal.SIGQUIT)
            except OSError:
                pass
        engine.cleanup(options.keep)
        report.print(engine.name, work_dir, image_size, started)
    if report.failed():
        raise Failure(f"{report.failed()} check(s) failed")
    log("all checks passed")
    return 0


def check_balancer(check, report, work_dir, packs_dir, pack, uid, gid):
    """docker/nginx.conf in front of three TLS replicas, as compose runs them (the compose file's
    names and ports become loopback ports, its /certs the test certificates). Returns nginx's
    pid."""
    certs = os.path.join(packs_dir, "certs")
    run([os.path.join(HERE, "scripts", "make-test-certs"), certs, "terrain-replica"])
    for root, dirs, files in os.walk(certs):
        for entry in [root] + [os.path.join(root, f) for f in dirs + files]:
            os.chown(entry, uid, gid)
    tls = [f"TERRAIN_PACK={pack}", "TERRAIN_TLS_CERT=/packs/certs/server.crt",
           "TERRAIN_TLS_KEY=/packs/certs/server.key", "TERRAIN_TLS_CA=/packs/certs/ca.crt"]
    trust = ["TERRAIN_TLS_CA=/packs/certs/ca.crt"]
    replica_ports = []
    for r in (1, 2, 3):
        port, _, log_path = check.start_server(f"replica-{r}", tls)
        check.wait_serving(f"replica-{r}", port, log_path, trust)
        replica_ports.append(port)
    lb_port = procs.free_port()
    ngx = os.path.join(work_dir, "nginx")
    shutil.rmtree(ngx, ignore_errors=True)
    os.makedirs(ngx)
    conf = open(os.path.join(HERE, "docker", "nginx.conf")).read()
    if not re.search(r"^pid .*;$", conf, re.M):
        raise Failure("docker/nginx.conf has no pid line to rewrite")
    conf = re.sub(r"^pid .*;$", f"pid {ngx}/nginx.pid;", conf, flags=re.M)
    for i, port in enumerate(replica_ports, start=1):
        conf = conf.replace(f"server server-{i}:50051", f"server 127.0.0.1:{port}")
    conf = conf.replace("listen 50051 ", f"listen 127.0.0.1:{lb_port} ")
    conf = conf.replace("/certs/", certs + "/")
    conf = conf.replace("access_log /dev/stdout", f"access_log {ngx}/access.log")
    conf = conf.replace("error_log /dev/stderr", f"error_log {ngx}/error.log")
    with open(os.path.join(ngx, "nginx.conf"), "w") as f:
        f.write(conf)
    base = ["nginx", "-p", ngx, "-e", f"{ngx}/error.log", "-c", f"{ngx}/nginx.conf"]
    tested = run(base[:1] + ["-t", "-q"] + base[1:], check=False)
    if tested.returncode != 0:
        report.check("nginx balancer", False, f"nginx -t rejects docker/nginx.conf: "
                                              f"{one_line(tested.stderr)}")
        return None
    started = run(base, check=False)
    if started.returncode != 0:
        report.check("nginx balancer", False, f"nginx did not start: {one_line(started.stderr)}")
        return None
    for _ in range(50):
        if os.path.exists(f"{ngx}/nginx.pid") and os.path.getsize(f"{ngx}/nginx.pid"):
            break
        time.sleep(0.1)
    pid = int(open(f"{ngx}/nginx.pid").read().strip())
    log(f"nginx on 127.0.0.1:{lb_port} in front of {replica_ports} (pid {pid})")
    lb = ["--server", f"127.0.0.1:{lb_port}"]
    health = check.client(["tf-client", "health", *lb], trust)
    load = check.client(["tf-load", *lb, "--entities", "600", "--streams", "6", "--rate", "10",
                         "--duration", "6", "--check-pack", pack], trust) \
        if health.returncode == 0 else health
    if load.returncode != 0:
        report.check("nginx balancer", False, one_line(load.stdout + load.stderr))
        return pid
    upstreams = set()
    for line in open(f"{ngx}/access.log"):
        words = line.split()
        for i, w in enumerate(words[:-1]):
            if w == "upstream":
                upstreams.update(u for u in words[i + 1].split(",") if u)
    report.check("nginx balancer", len(upstreams) >= 2,
                 f"health SERVING and tf-load (6 streams, heights checked) through nginx, TLS on "
                 f"both legs, spread over {len(upstreams)} replicas")
    return pid


if __name__ == "__main__":
    procs.run_main(main, "container-check")
