"""scripts/fuzz's work: the fuzz targets (fuzz/*_fuzz.cpp) built with clang++-14, libFuzzer,
ASan and UBSan into build-fuzz/, each run from fuzz/corpus/NAME (seeds from real data, made by
fuzz/make_seeds.py, and every input fuzzing found new coverage with, once merged).

  scripts/fuzz --runs 1000000            every target until it ran a million inputs
  scripts/fuzz --seconds 300 pack        one target for five minutes
  scripts/fuzz --merge ...               afterwards, add what raised coverage to fuzz/corpus/NAME
                                         (minimised), for the suite's replay and the next run

A crash, leak, timeout or sanitizer report stops the target; its input is kept in
build-fuzz/artifacts/ and the script exits 1. The suite replays fuzz/corpus with ordinary builds
(ctest fuzz.*); this script is the heavy check, run before a release.
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import time

import procs

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TARGETS = {  # name: libFuzzer options beyond the common ones
    "server_requests": ["-max_len=65536"],
    "tin_readers": ["-max_len=65536"],
    "grid_readers": ["-max_len=65536"],
    "pack": ["-max_len=1048576"],
}


def log(message):
    procs.log("fuzz", message)


def build(build_dir, names):
    if not os.path.exists(os.path.join(build_dir, "build.ninja")):
        subprocess.run(["cmake", "-S", HERE, "-B", build_dir, "-G", "Ninja",
                        "-DCMAKE_CXX_COMPILER=clang++-14", "-DCMAKE_BUILD_TYPE=RelWithDebInfo",
                        "-DTERRAIN_FUZZ=ON", "-DTERRAIN_BUILD_TESTS=OFF",
                        "-DCMAKE_CXX_COMPILER_LAUNCHER=ccache"], check=True,
                       stdout=subprocess.DEVNULL)
    subprocess.run(["cmake", "--build", build_dir, "--target"] + [f"{n}_fuzz" for n in names],
                   check=True)


def run(build_dir, name, runs, seconds, jobs):
    corpus = os.path.join(HERE, "fuzz", "corpus", name)
    found = os.path.join(build_dir, "corpus", name)  # new inputs land here, not in the repo
    artifacts = os.path.join(build_dir, "artifacts")
    os.makedirs(found, exist_ok=True)
    os.makedirs(artifacts, exist_ok=True)
    command = [os.path.join(build_dir, "fuzz", f"{name}_fuzz"), found, corpus,
               f"-artifact_prefix={artifacts}/{name}-", "-rss_limit_mb=3072", "-timeout=20",
               "-print_final_stats=1"] + TARGETS[name]
    if runs:
        command.append(f"-runs={runs}")
    if seconds:
        command.append(f"-max_total_time={int(seconds)}")
    log(f"{name}: {' '.join(command[1:])}")
    started = time.monotonic()
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
    done = subprocess.run(command, stderr=subprocess.PIPE, text=True, env=env)
    elapsed = time.monotonic() - started
    tail = done.stderr[-4000:]
    executed = re.findall(r"stat::number_of_executed_units:\s*(\d+)", done.stderr)
    runs_done = int(executed[-1]) if executed else 0
    coverage = re.findall(r"cov: (\d+)", done.stderr)
    result = {"target": name, "runs": runs_done, "seconds": round(elapsed, 1),
              "coverage": int(coverage[-1]) if coverage else 0, "exit": done.returncode,
              "corpus": len(os.listdir(found))}
    if done.returncode != 0:
        log(f"{name}: FINDING (exit {done.returncode}):\n{tail}")
    return result


def merge(build_dir, name):
    """Adds the found inputs that raise coverage to fuzz/corpus/NAME, minimised (-merge=1)."""
    corpus = os.path.join(HERE, "fuzz", "corpus", name)
    found = os.path.join(build_dir, "corpus", name)
    before = len(os.listdir(corpus))
    subprocess.run([os.path.join(build_dir, "fuzz", f"{name}_fuzz"), "-merge=1", corpus, found]
                   + TARGETS[name], check=True, stderr=subprocess.DEVNULL)
    log(f"{name}: fuzz/corpus/{name} {before} -> {len(os.listdir(corpus))} inputs")


def main():
    parser = argparse.ArgumentParser(prog="scripts/fuzz", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("targets", nargs="*", help=f"default: all ({', '.join(TARGETS)})")
    parser.add_argument("--runs", type=int, default=0, help="inputs per target")
    parser.add_argument("--seconds", type=float, default=0, help="time per target")
    parser.add_argument("--merge", action="store_true",
                        help="after the runs, merge what they found into fuzz/corpus")
    parser.add_argument("--build-dir", default=os.path.join(HERE, "build-fuzz"))
    options = parser.parse_args()
    names = options.targets or list(TARGETS)
    unknown = [n for n in names if n not in TARGETS]
    if unknown:
        parser.error(f"unknown target {', '.join(unknown)} (one of {', '.join(TARGETS)})")
    if not options.runs and not options.seconds:
        options.seconds = 60
    if not shutil.which("clang++-14"):
        raise procs.Failure("clang++-14 is not installed (scripts/setup installs it)")
    build(options.build_dir, names)
    results = [run(options.build_dir, n, options.runs, options.seconds, 1) for n in names]
    if options.merge:
        for n in names:
            merge(options.build_dir, n)
    print(f"{'target':<18} {'inputs run':>12} {'seconds':>9} {'coverage':>9} {'corpus':>7}  result")
    for r in results:
        print(f"{r['target']:<18} {r['runs']:>12,} {r['seconds']:>9.0f} {r['coverage']:>9} "
              f"{r['corpus']:>7}  {'no finding' if r['exit'] == 0 else 'FINDING'}")
    return 0 if all(r["exit"] == 0 for r in results) else 1


if __name__ == "__main__":
    try:
        sys.exit(main())
    except procs.Failure as e:
        log(str(e))
        sys.exit(1)
