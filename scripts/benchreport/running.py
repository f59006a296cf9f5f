"""The benchmark run: builds the targets, runs tf-bench on terrains made from real DEMs, the pack
builds and scripts/loadtest.py, and writes everything into --out as JSON (run.json and the
files it names)."""

import datetime
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import time

import procs
from benchreport.paper import PAPER_SIZES
from benchreport.data import read_jsonl


# The checkout (this file is scripts/benchreport/running.py).
HERE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DEM_DIR = os.path.normpath(os.path.join(HERE, "..", "shared", "data", "terrain", "dem"))

# The primary DEM takes every size (resampled past its 2.88M triangles); the second DEM, in UTM
# metres, the sizes it holds as it is (up to 1.54M triangles).
PRIMARY_DEM = (os.path.join(DEM_DIR, "N44W072.hgt"), "N44W072")
SECOND_DEM = (os.path.join(DEM_DIR, "topotoolbox_srtm_bigtujunga30m_utm11.tif"), "BigTujunga")

FULL_SIZES = PAPER_SIZES + [1_000_000, 16_000_000]
QUICK_SIZES = PAPER_SIZES + [250_000]


def log(message):
    print(f"bench: {message}", file=sys.stderr, flush=True)


def run_command(command, out_path=None):
    """Runs command; returns (seconds, the child's peak RSS in KiB, stdout, stderr). stdout goes
    to out_path when given (and is then returned empty)."""
    import tempfile
    started = time.monotonic()
    with tempfile.TemporaryFile("w+") as err, \
            (open(out_path, "w") if out_path else tempfile.TemporaryFile("w+")) as out:
        process = subprocess.Popen(command, stdout=out, stderr=err)
        # wait4, not wait: the child's own resource usage (its peak resident memory).
        _, status, usage = os.wait4(process.pid, 0)
        process.returncode = os.waitstatus_to_exitcode(status)
        seconds = time.monotonic() - started
        err.seek(0)
        err_text = err.read()
        out_text = ""
        if not out_path:
            out.seek(0)
            out_text = out.read()
    if process.returncode != 0:
        raise procs.Failure(f"{' '.join(command)} exited {process.returncode}: "
                      f"{err_text.strip()[-2000:]}")
    return seconds, usage.ru_maxrss, out_text, err_text


def build(options):
    targets = ["tf-bench", "tf-pack"]
    if not options.no_loadtest:
        targets += ["tf-server", "tf-load"]
    if not os.path.exists(os.path.join(options.build_dir, "CMakeCache.txt")):
        command = ["cmake", "-S", HERE, "-B", options.build_dir, "-G", "Ninja",
                   "-DCMAKE_BUILD_TYPE=Release"]
        if shutil.which("ccache"):
            command.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
        log(" ".join(command))
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    command = ["cmake", "--build", options.build_dir, "-j", str(options.jobs), "--target"] + targets
    log(" ".join(command))
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)


def first_line(command):
    try:
        return subprocess.run(command, capture_output=True, text=True,
                              check=True).stdout.splitlines()[0].strip()
    except (OSError, subprocess.CalledProcessError, IndexError):
        return "unknown"


def machine(build_dir):
    info = procs.machine()
    compiler = "g++"
    try:
        with open(os.path.join(build_dir, "CMakeCache.txt")) as f:
            match = re.search(r"^CMAKE_CXX_COMPILER:\w+=(.*)$", f.read(), re.M)
            if match and match.group(1):
                compiler = match.group(1)
    except OSError:
        pass
    info["compiler"] = first_line([compiler, "--version"])
    libraries = {}
    for package in ("libembree-dev", "libbullet-dev", "libgdal-dev", "libcgal-dev",
                    "libgrpc++-dev"):
        version = first_line(["dpkg-query", "-W", "-f=${Version}", package])
        libraries[package.removesuffix("-dev")] = version
    info["libraries"] = libraries
    return info


def load_average():
    try:
        return os.getloadavg()[0]
    except OSError:
        return None


def tf_bench_args(options, dem, label, sizes, extra):
    args = ["--dem", dem, "--dem-label", label, "--sizes", ",".join(map(str, sizes)),
            "--queries", str(options.queries), "--reps", str(options.reps),
            "--walkers", str(options.walkers)]
    if options.ratios:
        args += ["--ratios", options.ratios]
    return args + extra


def run_tf_bench(options, run):
    tf_bench = procs.binaries(options.build_dir, ["tf-bench"])["tf-bench"]
    grids = os.path.join(options.out, "grids")
    dems = [(PRIMARY_DEM[0] if not options.dem else options.dem,
             PRIMARY_DEM[1] if not options.dem else options.dem_label, options.sizes,
             ["--write-grids", grids])]
    second = SECOND_DEM[0] if options.second_dem is None else options.second_dem
    if second and second != "none":
        label = SECOND_DEM[1] if options.second_dem is None else options.second_dem_label
        dems.append((second, label, [s for s in options.sizes if s <= 2_000_000],
                     ["--no-resample"]))
    run["tf_bench"] = []
    for index, (dem, label, sizes, extra) in enumerate(dems):
        if not os.path.exists(dem):
            raise procs.Failure(f"no DEM at {dem}")
        args = tf_bench_args(options, dem, label, sizes, extra)
        walk = first_line([tf_bench, "--describe"] + args)
        out = os.path.join(options.out, f"tf-bench-{label}.jsonl")
        log(f"tf-bench on {label}: sizes {', '.join(map(str, sizes))}")
        seconds, peak_kib, _, err = run_command([tf_bench, "--json"] + args, out_path=out)
        rows = read_jsonl(out)
        run["tf_bench"].append({"dem": os.path.relpath(dem, HERE), "label": label,
                                "primary": index == 0, "sizes": sizes, "args": args,
                                "walk_model": walk, "rows_file": os.path.basename(out),
                                "rows": len(rows), "seconds": round(seconds, 1),
                                "peak_rss_mib": round(peak_kib / 1024), "stderr": err.strip()})
        log(f"tf-bench on {label}: {len(rows)} rows in {seconds:.0f} s")


def pack_size(path):
    total = 0
    for root, _, files in os.walk(path):
        total += sum(os.path.getsize(os.path.join(root, f)) for f in files)
    return total


def run_packs(options, run):
    tf_pack = procs.binaries(options.build_dir, ["tf-pack"])["tf-pack"]
    primary = next(b for b in run["tf_bench"] if b["primary"])
    rows = read_jsonl(os.path.join(options.out, primary["rows_file"]))
    terrains = {}
    for r in rows:
        terrains.setdefault(r["terrain"], r)
    dem_path = os.path.join(HERE, primary["dem"])
    # A raster in both layouts: the grid (tf-pack's default) and the mesh.
    jobs = [("DEM as it is", "dem", dem_path, [], os.path.basename(dem_path)),
            ("DEM as it is, mesh layout", "dem", dem_path, ["--layout", "mesh"],
             os.path.basename(dem_path))]
    by_kind = {k: sorted((t for t in terrains.values() if t["kind"] == k),
                         key=lambda t: t["triangles"]) for k in ("dem", "tin")}
    for kind in ("dem", "tin"):
        big = [t for t in by_kind[kind] if t["triangles"] >= 200_000]
        chosen = []
        if big:
            near_1m = min(big, key=lambda t: abs(math.log(t["triangles"] / 1e6)))
            chosen = [near_1m] + ([big[-1]] if big[-1] is not near_1m else [])
        for t in chosen:
            target = next((s for s in primary["sizes"] if abs(s - t["triangles"]) <= 0.01 * s),
                          t["triangles"])
            if kind == "dem":
                if not t["grid_file"]:
                    continue
                for extra, layout in (([], ""), (["--layout", "mesh"], ", mesh layout")):
                    jobs.append((f"DEM grid {t['terrain']}{layout}", "dem", t["grid_file"],
                                 extra, os.path.basename(t["grid_file"])))
            else:
                source = t["grid_file"] or dem_path
                jobs.append((f"TIN {t['terrain']}", "tin", source,
                             ["--tin-triangles", str(target)], os.path.basename(source)))
    packs_dir = os.path.join(options.out, "packs")
    os.makedirs(packs_dir, exist_ok=True)
    run["packs"] = []
    for index, (what, kind, source, extra, source_name) in enumerate(jobs):
        pack = os.path.join(packs_dir, f"pack{index}")
        shutil.rmtree(pack, ignore_errors=True)
        log(f"tf-pack build {source_name} {' '.join(extra)}")
        seconds, peak_kib, out, _ = run_command([tf_pack, "build", source, "-o", pack] + extra)
        triangles = int(re.search(r": (\d+) triangles", out).group(1))
        tables = re.search(r"read, tables and index ([\d.]+) s .*written in ([\d.]+) s", out)
        tin_error = re.search(r"max ([\d.]+), RMS ([\d.]+)", out)
        opens = []
        for _ in range(3):
            info = subprocess.run([tf_pack, "info", pack], capture_output=True, text=True,
                                  check=True).stdout
            opens.append(float(re.search(r"opened in ([\d.]+) s", info).group(1)))
        memory = re.search(r"memory\s+([\d.]+) bytes per triangle", info)
        run["packs"].append({
            "what": what, "kind": kind, "source": source_name, "options": " ".join(extra),
            "triangles": triangles, "seconds": round(seconds, 3),
            "tables_s": float(tables.group(1)) if tables else None,
            "write_s": float(tables.group(2)) if tables else None,
            "peak_rss_kib": peak_kib, "pack_bytes": pack_size(pack),
            "open_s": opens, "open_median_s": statistics.median(opens),
            "memory_bytes_per_triangle": float(memory.group(1)) if memory else None,
            "tin_max_error": float(tin_error.group(1)) if tin_error else None,
            "tin_rms_error": float(tin_error.group(2)) if tin_error else None})
        log(f"  {triangles:,} triangles in {seconds:.1f} s, peak {peak_kib / 1024:.0f} MiB")
        if not options.keep:
            shutil.rmtree(pack, ignore_errors=True)
    if not options.keep:
        shutil.rmtree(packs_dir, ignore_errors=True)


def run_loadtest(options, run):
    out = os.path.join(options.out, "loadtest")
    command = ["/usr/bin/python3", os.path.join(HERE, "scripts", "loadtest.py"), "--build-dir",
               options.build_dir, "--out", out]
    if options.quick:
        command.append("--quick")
    if not os.path.exists(command[1]):
        run["loadtest"] = {"status": "not run: scripts/loadtest.py is not there"}
        return
    log(" ".join(command[1:]))
    started = time.monotonic()
    done = subprocess.run(command, capture_output=True, text=True)
    seconds = time.monotonic() - started
    path = os.path.join(out, "loadtest.json")
    if done.returncode != 0 and not os.path.exists(path):
        tail = (done.stderr.strip().splitlines() or ["(no output)"])[-1]
        run["loadtest"] = {"status": f"not run: scripts/loadtest.py exited {done.returncode} "
                                     f"({tail})", "seconds": round(seconds, 1)}
        log(run["loadtest"]["status"])
        return
    if not options.keep:  # the pack loadtest.py served (the run's JSON stays)
        shutil.rmtree(os.path.join(out, "terrain.pack"), ignore_errors=True)
    run["loadtest"] = {"status": "ok" if done.returncode == 0 else
                       f"ran, but scripts/loadtest.py exited {done.returncode}",
                       "file": os.path.relpath(path, options.out), "seconds": round(seconds, 1)}


def do_run(options):
    run_started = time.monotonic()
    os.makedirs(options.out, exist_ok=True)
    commit, dirty = procs.git_commit(HERE)
    run = {"date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
           "commit": commit, "dirty": dirty, "quick": options.quick,
           "load_average_start": load_average(), "phases": {}}
    if not options.no_build:
        started = time.monotonic()
        build(options)
        run["phases"]["build"] = round(time.monotonic() - started, 1)
    run["machine"] = machine(options.build_dir)
    for name, work, skip in (("tf-bench", run_tf_bench, False),
                             ("packs", run_packs, options.no_packs),
                             ("loadtest", run_loadtest, options.no_loadtest)):
        if skip:
            if name == "loadtest":
                run["loadtest"] = {"status": "not run (--no-loadtest)"}
            continue
        started = time.monotonic()
        work(options, run)
        run["phases"][name] = round(time.monotonic() - started, 1)
    if not options.keep:
        shutil.rmtree(os.path.join(options.out, "grids"), ignore_errors=True)
    run["load_average_end"] = load_average()
    run["seconds"] = round(time.monotonic() - run_started, 1)
    with open(os.path.join(options.out, "run.json"), "w") as f:
        json.dump(run, f, indent=1)
    log(f"the run took {run['seconds'] / 60:.1f} min; wrote {options.out}/run.json")
