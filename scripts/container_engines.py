"""The container engines scripts/container-check drives: the Docker engine, or buildah where none
runs. Each builds the images, reads an image's configuration, runs a command from an image as its
user, and starts, watches and stops a server container; container_check.py holds the checks."""

import json
import os
import shutil
import signal
import subprocess
import time

import procs
from procs import Failure

HERE = procs.HERE
IMAGE, TOOLS_IMAGE = "terrain-follow:check", "terrain-follow-tools:check"
BUILD_JOBS = "2"


def log(message):
    procs.log("container-check", message)


def run(args, check=True, **kwargs):
    done = subprocess.run(args, capture_output=True, text=True, **kwargs)
    if check and done.returncode != 0:
        raise Failure(f"{' '.join(args[:3])} ... failed: {(done.stderr or done.stdout).strip()[-400:]}")
    return done


def one_line(text):
    return " ".join(text.split())[:300]


def ensure_packages(packages, work_dir):
    missing = [p for p in packages
               if "install ok installed" not in run(["dpkg-query", "-W", "-f=${Status}", p],
                                                    check=False).stdout]
    if not missing:
        return
    log(f"installing with apt-get: {' '.join(missing)}")
    run(["apt-get", "update", "-qq"])
    with open(os.path.join(work_dir, "apt-install.log"), "w") as out:
        done = subprocess.run(["apt-get", "install", "-y", "--no-install-recommends", *missing],
                              stdout=out, stderr=subprocess.STDOUT,
                              env={**os.environ, "DEBIAN_FRONTEND": "noninteractive"})
    if done.returncode != 0:
        raise Failure(f"apt-get install {' '.join(missing)} failed ({out.name})")


class Engine:
    name = ""

    def __init__(self, work_dir, packs_dir, run_id):
        self.work_dir, self.packs_dir, self.run_id = work_dir, packs_dir, run_id
        self.config = {}

    def env_args(self, overrides):
        """The image's environment with `overrides` (NAME=VALUE ...) first, as -e options."""
        names = {kv.split("=", 1)[0] for kv in overrides}
        args = []
        for kv in list(overrides) + [kv for kv in self.config.get("Env") or []
                                     if kv.split("=", 1)[0] not in names]:
            args += ["-e", kv]
        return args

    def command(self):
        return (self.config.get("Entrypoint") or []) + (self.config.get("Cmd") or [])

    def health_command(self):
        test = (self.config.get("Healthcheck") or {}).get("Test") or []
        return test[1] if test[:1] == ["CMD-SHELL"] and len(test) > 1 else (
            " ".join(test[1:]) if test[:1] == ["CMD"] else None)


class Docker(Engine):
    name = "docker"

    def __init__(self, *args):
        super().__init__(*args)
        self.containers, self.followers = [], []

    def base_images(self):
        run([os.path.join(HERE, "scripts", "docker-base")])

    def build(self, target, tag, build_log):
        args = ["docker", "build", "-f", "docker/Dockerfile", "--build-arg", f"BUILD_JOBS={BUILD_JOBS}",
                *(["--target", target] if target else []), "-t", tag, "."]
        with open(build_log, "a") as out:
            if subprocess.run(args, cwd=HERE, stdout=out, stderr=subprocess.STDOUT,
                              env={**os.environ, "DOCKER_BUILDKIT": "0"}).returncode != 0:
                raise Failure(f"docker build failed ({build_log})")

    def inspect(self, image):
        self.config = json.loads(run(["docker", "image", "inspect", "--format", "{{json .Config}}",
                                      image]).stdout) or {}
        size = int(run(["docker", "image", "inspect", "--format", "{{.Size}}", image]).stdout)
        return f"{size / 1e6:.0f} MB"

    def user_ids(self, image):
        ids = [run(["docker", "run", "--rm", "--entrypoint", "id", image, flag]).stdout.strip()
               for flag in ("-u", "-g")]
        return int(ids[0]), int(ids[1])

    def run_in(self, image, argv, env=(), stdin=None):
        return subprocess.run(["docker", "run", "--rm", "-i", "--network", "host", "-v",
                               f"{self.packs_dir}:/packs", *self.env_args(env), "--entrypoint",
                               argv[0], image, *argv[1:]],
                              input=stdin, capture_output=True, text=True)

    def start_server(self, name, env, log_path):
        container = f"{self.run_id}-{name}"
        run(["docker", "run", "-d", "--name", container, "--network", "host", "-v",
             f"{self.packs_dir}:/packs", *self.env_args(env), IMAGE])
        self.containers.append(container)
        out = open(log_path, "w")
        self.followers.append(subprocess.Popen(["docker", "logs", "-f", container], stdout=out,
                                               stderr=subprocess.STDOUT))

    def alive(self, name):
        return run(["docker", "inspect", "--format", "{{.State.Running}}", f"{self.run_id}-{name}"],
                   check=False).stdout.strip() == "true"

    def stop(self, name):
        container = f"{self.run_id}-{name}"
        if run(["docker", "stop", "-t", "15", container], check=False).returncode != 0:
            return False
        time.sleep(1)  # docker logs -f flushes
        return run(["docker", "inspect", "--format", "{{.State.ExitCode}}", container]
                   ).stdout.strip() == "0"

    def health_status(self, name):
        return run(["docker", "inspect", "--format",
                    "{{if .State.Health}}{{.State.Health.Status}}{{end}}", f"{self.run_id}-{name}"],
                   check=False).stdout.strip()

    def cleanup(self, keep):
        for c in self.containers:
            run(["docker", "stop", "-t", "10", c], check=False)
        for p in self.followers:
            p.terminate()
            p.wait()
        if not keep:
            for c in self.containers:
                run(["docker", "rm", "-f", c], check=False)


class Buildah(Engine):
    name = "buildah"

    def __init__(self, *args):
        super().__init__(*args)
        self.containers, self.servers, self.user = [], {}, ""

    def base_images(self):
        ensure_packages(["debootstrap", "buildah"], self.work_dir)
        mirror = os.environ.get("CONTAINER_CHECK_MIRROR")
        run([os.path.join(HERE, "scripts", "docker-base"), "--engine", "buildah",
             *(["--mirror", mirror] if mirror else [])])

    def build(self, target, tag, build_log):
        args = ["buildah", "bud", "--pull=never", "--isolation", "chroot", "--format", "docker",
                "--layers", "--force-rm", "--build-arg", f"BUILD_JOBS={BUILD_JOBS}",
                *(["--target", target] if target else []), "-f", "docker/Dockerfile", "-t", tag, "."]
        with open(build_log, "a") as out:
            if subprocess.run(args, cwd=HERE, stdout=out, stderr=subprocess.STDOUT).returncode:
                raise Failure(f"buildah bud failed ({build_log})")

    def inspect(self, image):
        self.config = json.loads(run(["buildah", "inspect", "--type", "image", image]).stdout
                                 )["Docker"]["config"] or {}
        self.user = self.config.get("User") or ""
        return run(["buildah", "images", "--format", "{{.Size}}", image]).stdout.split("\n")[0]

    def container(self, name, image):
        """A working container of `image`. buildah 1.28's `run` mounts a fresh directory on each
        of the image's VOLUMEs over a -v bind mount there, so they are taken out of its
        configuration: /packs is bind-mounted instead, as compose does."""
        ctr = f"{self.run_id}-{name}"
        if ctr not in self.containers:
            run(["buildah", "from", "--pull=never", "--name", ctr, image])
            self.containers.append(ctr)
            for volume in self.config.get("Volumes") or {}:
                run(["buildah", "config", "--volume", f"{volume}-", ctr])
        return ctr

    def runner(self, image, env):
        name = "tools" if image == TOOLS_IMAGE else "client"
        return ["buildah", "run", "--isolation", "chroot", "--network", "host", "--user", self.user,
                "-v", f"{self.packs_dir}:/packs", *self.env_args(env), self.container(name, image),
                "--"]

    def user_ids(self, image):
        ctr = self.container("client", image)
        ids = [run(["buildah", "run", "--isolation", "chroot", ctr, "--", "id", flag, self.user]
                   ).stdout.strip() for flag in ("-u", "-g")]
        return int(ids[0]), int(ids[1])

    def run_in(self, image, argv, env=(), stdin=None):
        return subprocess.run(self.runner(image, env) + list(argv), input=stdin,
                              capture_output=True, text=True)

    def start_server(self, name, env, log_path):
        args = ["buildah", "run", "--isolation", "chroot", "--network", "host", "--user", self.user,
                "-v", f"{self.packs_dir}:/packs", *self.env_args(env),
                self.container(name, IMAGE), "--", *self.command()]
        self.servers[name] = subprocess.Popen(args, stdout=open(log_path, "w"),
                                              stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)

    def marked(self, name=""):
        """The tf-servers started here (all, or `name`), found by the marker in their
        environment, whatever wraps them: buildah run would SIGKILL them, SIGTERM drains."""
        marker = f"CONTAINER_CHECK_RUN={self.run_id}/{name}".encode()
        pids = []
        for pid in filter(str.isdigit, os.listdir("/proc")):
            try:
                with open(f"/proc/{pid}/environ", "rb") as f:
                    entries = f.read().split(b"\0")
            except OSError:
                continue
            if any(e == marker or (not name and e.startswith(marker)) for e in entries):
                pids.append(int(pid))
        return pids

    def alive(self, name):
        return self.servers[name].poll() is None

    def stop(self, name):
        pids = self.marked(name)
        if not pids:
            return False
        for pid in pids:
            os.kill(pid, signal.SIGTERM)
        return self.servers[name].wait(timeout=30) == 0  # buildah run's status is the server's

    def health_status(self, name):
        return None  # buildah runs no HEALTHCHECK itself

    def cleanup(self, keep):
        for pid in self.marked():
            os.kill(pid, signal.SIGTERM)
        deadline = time.monotonic() + 10
        while self.marked() and time.monotonic() < deadline:
            time.sleep(0.2)
        for pid in self.marked():
            log(f"killing {pid}, which did not stop on SIGTERM")
            os.kill(pid, signal.SIGKILL)
        for p in self.servers.values():
            if p.poll() is None:
                p.terminate()
            p.wait()
        if keep:
            log(f"kept working containers: {' '.join(self.containers)}")
        else:
            for c in self.containers:
                run(["buildah", "rm", c], check=False)


def pick_engine(*args):
    if os.environ.get("CONTAINER_CHECK_ENGINE") != "buildah" and shutil.which("docker") and \
            run(["docker", "info"], check=False).returncode == 0:
        return Docker(*args)
    log("no Docker engine (docker info fails or no docker): using buildah with chroot isolation")
    return Buildah(*args)
