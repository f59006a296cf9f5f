"""Processes the project's scripts start and stop: tf-server on a loopback port it picks."""

import os
import platform
import re
import signal
import subprocess
import sys
import time


class Failure(Exception):
    pass


HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# The terrain the scripts serve unless told: a real 30 m DEM of ../shared/data/terrain, else the
# bundled one.
DEFAULT_DEMS = [
    os.path.join(HERE, "..", "shared", "data", "terrain", "dem",
                 "topotoolbox_srtm_bigtujunga30m_utm11.tif"),
    os.path.join(HERE, "data", "default_terrain.asc"),
]


def default_dem():
    """The first of DEFAULT_DEMS that exists, or None."""
    return next((d for d in DEFAULT_DEMS if os.path.exists(d)), None)


def run_main(main, prefix):
    """sys.exit(main()), a Failure logged as `prefix: message` with exit status 1."""
    try:
        sys.exit(main())
    except Failure as e:
        log(prefix, str(e))
        sys.exit(1)


def log(prefix, message):
    print(f"{prefix}: {message}", file=sys.stderr, flush=True)


class Server:
    """A tf-server process on `listen` (127.0.0.1, port 0 by default): the port it bound is read
    from its port file (--port-file, written once it listens)."""

    def __init__(self, binary, pack, log_path, locator="nas", extra=(), listen="127.0.0.1:0",
                 argv=None):
        """argv: another server's whole command line but its --port-file (which it must take),
        instead of tf-server's."""
        self.log_path = log_path
        self.log = open(log_path, "w")
        self.locator = locator
        port_file = log_path + ".port"
        if os.path.exists(port_file):
            os.unlink(port_file)
        if argv is None:
            argv = [binary, "--pack", pack, "--locator", locator, "--listen", listen,
                    "--metrics-listen", "off", "--log-level", "info", *extra]
        self.process = subprocess.Popen([*argv, "--port-file", port_file],
                                        stdout=self.log, stderr=subprocess.STDOUT)
        self.port = None
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and self.process.poll() is None:
            if os.path.exists(port_file):
                with open(port_file) as f:
                    self.port = int(f.read().strip())
                break
            time.sleep(0.05)
        if self.port is None:
            self.stop()
            raise Failure(f"tf-server --locator {locator} did not start:\n{self.text()}")
        self.target = f"127.0.0.1:{self.port}"

    def text(self):
        with open(self.log_path) as f:
            return f.read()

    def cpu_seconds(self):
        with open(f"/proc/{self.process.pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")

    def context_switches(self):
        """Voluntary and involuntary context switches of every thread alive now: a thread's
        wake-ups, which is what a message costs when it arrives alone."""
        total = 0
        task_dir = f"/proc/{self.process.pid}/task"
        for task in os.listdir(task_dir):
            try:
                with open(f"{task_dir}/{task}/status") as f:
                    for line in f:
                        key, _, value = line.partition(":")
                        if key.endswith("ctxt_switches"):  # voluntary_ and nonvoluntary_
                            total += int(value)
            except FileNotFoundError:  # the thread ended meanwhile
                pass
        return total

    def memory_kib(self):
        values = {}
        with open(f"/proc/{self.process.pid}/status") as f:
            for line in f:
                key, _, rest = line.partition(":")
                if key in ("VmRSS", "VmHWM"):
                    values[key] = int(rest.split()[0])
        return values

    def kill(self):
        """SIGKILL: a replica dying without a goodbye."""
        self.process.send_signal(signal.SIGKILL)
        self.process.wait()

    def stop(self):
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if not self.log.closed:
            self.log.close()


def free_port():
    """A loopback port nothing listens on right now."""
    import socket
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def build_pack(tf_pack, source, pack):
    subprocess.run([tf_pack, "build", source, "-o", pack], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def binaries(build_dir, names):
    paths = {"tf-server": "server/tf-server", "tf-pack": "loader/tf_pack/tf-pack",
             "tf-load": "loadtest/tf-load", "tf-bench": "bench/tf-bench",
             "tf-client": "client/tf-client", "tf-async-floor": "bench/tf-async-floor"}
    found = {name: os.path.join(build_dir, paths[name]) for name in names}
    for name, path in found.items():
        if not os.access(path, os.X_OK):
            raise Failure(f"{name} is not built at {path} (run scripts/setup)")
    return found


def machine():
    """What a report says of the machine: CPU model, cores, memory, kernel."""
    info = {"cpus": os.cpu_count(), "kernel": platform.uname().release,
            "platform": platform.platform()}
    try:
        with open("/proc/cpuinfo") as f:
            text = f.read()
        names = re.findall(r"model name\s*:\s*(.*)", text)
        info["cpu"] = names[0].strip() if names else platform.processor() or "unknown"
        flags = re.search(r"^flags\s*:\s*(.*)$", text, re.M)
        info["avx512"] = bool(flags and "avx512f" in flags.group(1).split())
        with open("/proc/meminfo") as f:
            info["memory_gib"] = round(int(f.readline().split()[1]) / 2**20, 1)
    except OSError:
        pass
    return info


def git_commit(repo):
    """(short commit, dirty): dirty when tracked files changed, docs/benchmarks* (a report's own
    output) aside."""
    try:
        short = subprocess.run(["git", "-C", repo, "rev-parse", "--short", "HEAD"],
                               capture_output=True, text=True, check=True).stdout.strip()
        status = subprocess.run(["git", "-C", repo, "status", "--porcelain",
                                 "--untracked-files=no", "--", ".", ":!docs/benchmarks.md",
                                 ":!docs/benchmarks"],
                                capture_output=True, text=True, check=True).stdout
        return short, bool(status.strip())
    except (OSError, subprocess.CalledProcessError):
        return "unknown", False


def probe_grid(info, side=20):
    """tf-client query's arguments for a side x side grid of points over a terrain's bounds
    (`info`: tf-client --json info), cell centres: what replicas are compared on."""
    args = []
    for i in range(side * side):
        u, v = (i % side + 0.5) / side, (i // side + 0.5) / side
        args += [f"{info['min_x'] + u * (info['max_x'] - info['min_x']):.6f}",
                 f"{info['min_y'] + v * (info['max_y'] - info['min_y']):.6f}"]
    return args


class Listener:
    """A process of the caller's that listens on a loopback port: waited for until it listens,
    terminated (then killed) at the end."""

    process = None

    def wait_listening(self, port, name, exit_detail=lambda: ""):
        import socket
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise Failure(f"{name} exited {self.process.returncode}{exit_detail()}")
            try:
                socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
                return
            except OSError:
                time.sleep(0.05)
        raise Failure(f"{name} did not listen")

    def stop(self):
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()


class Redis(Listener):
    """A redis-server of the caller's on a free loopback port, its files in `work`, every write
    fsync'd (appendfsync always): the edit feed of replicas (tf-server --edit-feed)."""

    def __init__(self, work, binary=None):
        import shutil
        binary = binary or shutil.which("redis-server") or "/usr/bin/redis-server"
        if not os.access(binary, os.X_OK):
            raise Failure(f"redis-server not found ({binary}); scripts/setup installs it")
        os.makedirs(work, exist_ok=True)
        self.port = free_port()
        self.process = subprocess.Popen(
            [binary, "--port", str(self.port), "--bind", "127.0.0.1", "--dir", work,
             "--appendonly", "yes", "--appendfsync", "always", "--save", "",
             "--logfile", os.path.join(work, "redis.log")],
            stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
        self.wait_listening(self.port, "redis-server")
        self.url = f"redis://127.0.0.1:{self.port}"
