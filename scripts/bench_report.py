"""scripts/bench's work: the benchmark run behind docs/benchmarks.md, and the report.

The run (everything into --out, as JSON):
  tf-bench    every locator on random-waypoint walks over terrains made from real DEMs of
              ../shared/data/terrain: the paper's sizes (972, 3,996, 13,346 triangles), about 1M
              and about 16M; DEM grids (a centred window of the raster, or the whole raster
              resampled bilinearly when it holds fewer triangles) and TINs (the whole raster
              simplified by greedy insertion, resampled first when it has fewer samples than
              the TIN has triangles). The primary DEM takes every size; the second DEM the
              sizes it holds without resampling.
  packs       tf-pack build of the primary DEM as it is, of the ~1M and largest DEM grids and
              of the ~1M and largest TINs: triangles per second, peak memory, pack size, and
              the time tf-pack info takes to open the pack.
  load test   scripts/loadtest.py's scenarios (tf-server against the null-service ceiling).
The report (docs/benchmarks.md and docs/benchmarks/*.png) is made from that JSON only: every
figure in it comes from the run, except the paper's own figures, which are constants in this
script (PAPER_TABLE3, PAPER_TABLE4, PAPER_TABLE6), each cited to its table.
"""

import argparse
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

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEM_DIR = os.path.normpath(os.path.join(HERE, "..", "shared", "data", "terrain", "dem"))
# The primary DEM takes every size (resampled past its 2.88M triangles); the second DEM, in UTM
# metres, the sizes it holds as it is (up to 1.54M triangles).
PRIMARY_DEM = (os.path.join(DEM_DIR, "N44W072.hgt"), "N44W072")
SECOND_DEM = (os.path.join(DEM_DIR, "topotoolbox_srtm_bigtujunga30m_utm11.tif"), "BigTujunga")
PAPER_SIZES = [972, 3996, 13346]
FULL_SIZES = PAPER_SIZES + [1_000_000, 16_000_000]
QUICK_SIZES = PAPER_SIZES + [250_000]
LOCATOR_ORDER = ["nas", "nas-grid", "nas-zones", "qota", "qota-local", "embree", "bullet-mesh",
                 "bullet-heightfield", "cgal", "grid-index", "brute"]
# Floors, not alternatives: the O(1) cell lookup of a raster (no session, no blocked rule), the
# mark nas-grid is held to (issue: within 2x). Left out of the locator tables and "fastest".
FLOORS = ("grid-cell",)
# Libraries that expose no triangle-test count (the ray casters, CGAL): left out of the
# tests-per-query tables and plots.
UNCOUNTED = ("embree", "bullet-mesh", "bullet-heightfield", "cgal")
LOCATOR_ROLE = {
    "grid-cell": "the O(1) cell lookup of a raster: the floor nas-grid is held to (DEMs only)",
    "nas": "ours: the last triangle, then a directed walk; the grid index for long jumps",
    "nas-grid": "ours on a raster's grid layout: the last triangle, then the cell by arithmetic "
                "(DEMs only)",
    "nas-zones": "the paper's neighbouring area search (zones 1-3, then the path)",
    "qota": "QOTA: a quadtree from the root every query",
    "qota-local": "the paper's improved QOTA: the last triangle first",
    "embree": "Embree 3 vertical ray cast (collision detection)",
    "bullet-mesh": "Bullet 3 btBvhTriangleMeshShape, a vertical ray test (a physics engine's mesh)",
    "bullet-heightfield": "Bullet 3 btHeightfieldTerrainShape, a vertical ray test (DEMs only)",
    "cgal": "CGAL's constrained triangulation, locate() hinted with the last face",
    "grid-index": "a uniform grid of buckets, every query from scratch",
    "brute": "every triangle in index order (collision detection without a structure)",
}

# ---- The paper's figures: Kim, Choy and Koh, "A Neighboring Area Search Algorithm for Terrain
# Following", J. KISS 2001 (../shared/docs/paper-notes.md). The only numbers typed in here.
PAPER_MACHINE = "Pentium II 400 MHz, 256 MB"
# Table 3: average comparisons (point-in-polygon tests) per query, 13,346 polygons.
PAPER_TABLE3 = {"brute": 1881, "qota": 19.2, "qota-local": 4.87, "nas-zones": 1.66}
PAPER_TABLE3_NAMES = {"brute": "Performer collision detection", "qota": "QOTA",
                      "qota-local": "QOTA + locality", "nas-zones": "neighbouring area search"}
# Table 4: the neighbouring area search's comparisons per query by terrain and size.
PAPER_TABLE4 = {"tin": {13346: 1.66, 3996: 1.58, 972: 1.70},
                "dem": {13346: 1.36, 3996: 1.42, 972: 1.33}}
# Table 6: bytes per polygon in the paper's 2001 layout (2-byte ints, 4-byte floats, 15.3
# neighbours for the neighbouring area search, 7.2 for QOTA's quadtree).
PAPER_TABLE6 = {"nas-zones": 86.6, "qota": 70.4}
# Our locators on the same structure as a paper row (the table puts the paper's figure there too).
SAME_STRUCTURE = {"nas": "nas-zones", "qota-local": "qota"}
# ----

CALIBRATION_R = 0.1  # the step ratio the paper's figures correspond to (calibration.md)


def log(message):
    print(f"bench: {message}", file=sys.stderr, flush=True)


class Failure(Exception):
    pass


# ------------------------------------------------------------------------------------ the run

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
        raise Failure(f"{' '.join(command)} exited {process.returncode}: "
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


def binary(options, name):
    path = {"tf-bench": "bench/tf-bench", "tf-pack": "loader/tf_pack/tf-pack"}[name]
    path = os.path.join(options.build_dir, path)
    if not os.access(path, os.X_OK):
        raise Failure(f"{name} is not built at {path} (run without --no-build)")
    return path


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


def read_jsonl(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def tf_bench_args(options, dem, label, sizes, extra):
    args = ["--dem", dem, "--dem-label", label, "--sizes", ",".join(map(str, sizes)),
            "--queries", str(options.queries), "--reps", str(options.reps),
            "--walkers", str(options.walkers)]
    if options.ratios:
        args += ["--ratios", options.ratios]
    return args + extra


def run_tf_bench(options, run):
    tf_bench = binary(options, "tf-bench")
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
            raise Failure(f"no DEM at {dem}")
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
    tf_pack = binary(options, "tf-pack")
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


# --------------------------------------------------------------------------------- the report

def fmt(value, digits=2):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if abs(value) >= 1000:
        return f"{value:,.0f}"
    if abs(value) >= 100:
        return f"{value:.0f}"
    if abs(value) >= 10:
        return f"{value:.1f}"
    return f"{value:.{digits}f}"


def size_label(n):
    if n >= 1_000_000:
        return f"~{n / 1e6:.0f}M" if abs(n / 1e6 - round(n / 1e6)) < 0.05 else f"{n / 1e6:.1f}M"
    if n >= 100_000:
        return f"~{n / 1e3:.0f}k"
    return f"{n:,}"


class Data:
    """The run's rows, indexed: (dem label, kind, target size, locator, R) -> row."""

    def __init__(self, out):
        with open(os.path.join(out, "run.json")) as f:
            self.run = json.load(f)
        self.rows = []
        self.benches = self.run.get("tf_bench", [])
        for bench in self.benches:
            for row in read_jsonl(os.path.join(out, bench["rows_file"])):
                row["dem_label"] = bench["label"]
                row["primary"] = bench["primary"]
                row["target"] = min(bench["sizes"], key=lambda s: abs(math.log(
                    max(row["triangles"], 1) / s)))
                self.rows.append(row)
        self.index = {(r["dem_label"], r["kind"], r["target"], r["locator"], r["step_ratio"]): r
                      for r in self.rows}
        primary = [b for b in self.benches if b["primary"]]
        self.primary = primary[0]["label"] if primary else None
        self.ratios = sorted({r["step_ratio"] for r in self.rows})
        self.locators = [l for l in LOCATOR_ORDER if any(r["locator"] == l for r in self.rows)]
        self.floors = [l for l in FLOORS if any(r["locator"] == l for r in self.rows)]
        # Per kind: nas-grid and bullet-heightfield answer on DEMs only.
        self.kind_locators = {k: [l for l in self.locators
                                  if any(r["locator"] == l and r["kind"] == k for r in self.rows)]
                              for k in ("tin", "dem")}
        self.loadtest = None
        lt = self.run.get("loadtest", {})
        if lt.get("file") and os.path.exists(os.path.join(out, lt["file"])):
            with open(os.path.join(out, lt["file"])) as f:
                self.loadtest = json.load(f)

    def get(self, kind, size, locator, ratio, dem=None):
        return self.index.get((dem or self.primary, kind, size, locator, ratio))

    def value(self, kind, size, locator, ratio, field, dem=None):
        row = self.get(kind, size, locator, ratio, dem)
        return row[field] if row else None

    def sizes(self, dem=None, kind=None):
        dem = dem or self.primary
        return sorted({r["target"] for r in self.rows if r["dem_label"] == dem
                       and (kind is None or r["kind"] == kind)})

    def terrains(self):
        seen = {}
        for r in self.rows:
            seen.setdefault((r["dem_label"], r["kind"], r["target"]), r)
        return [seen[k] for k in sorted(seen, key=lambda k: (not seen[k]["primary"], k[0],
                                                              k[1], k[2]))]

    def ratio_near(self, wanted):
        return min(self.ratios, key=lambda r: abs(math.log(r / wanted))) if self.ratios else None

    def paper_size(self, wanted=13346):
        sizes = self.sizes()
        return min(sizes, key=lambda s: abs(math.log(s / wanted))) if sizes else None


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return lines


def ratio_text(a, b):
    """'3.2x' for a / b."""
    if not a or not b:
        return "-"
    return f"{a / b:.1f}x" if a / b >= 1.95 else f"{a / b:.2f}x"


TIE = 0.05  # ns per query within 5% of the fastest: a tie on a shared machine


def fastest(data, kind, size, ratio, candidates=None):
    """(the fastest locator, its ns, every locator within TIE of it) or None."""
    times = [(data.value(kind, size, loc, ratio, "ns_per_query"), loc)
             for loc in candidates or data.locators]
    times = sorted((ns, loc) for ns, loc in times if ns is not None)
    if not times:
        return None
    best_ns, best = times[0]
    return best, best_ns, [loc for ns, loc in times if ns <= best_ns * (1 + TIE)]


def winners_text(b):
    """'`nas`', or '`nas` and `nas-zones` (within 5%)'."""
    names = [f"`{loc}`" for loc in b[2]]
    if len(names) == 1:
        return names[0]
    return (", ".join(names[:-1]) + " and " + names[-1] + f" (within {100 * TIE:.0f}%)")


def section_header(data, docs_rel):
    run = data.run
    m = run.get("machine", {})
    dirty = " (dirty: the work tree had uncommitted changes)" if run.get("dirty") else ""
    lines = ["# Benchmarks: the paper reproduced, and surpassed", "",
             "Generated by `scripts/bench` (`scripts/bench_report.py`) on "
             f"{run['date']} from commit `{run['commit']}`{dirty}"
             f"{', a --quick run' if run.get('quick') else ''}; the run took "
             f"{run.get('seconds', 0) / 60:.1f} minutes "
             f"({', '.join(f'{k} {v / 60:.1f} min' for k, v in run.get('phases', {}).items())}). "
             "Every figure in this page and its plots comes from that run's JSON "
             "(`tf-bench --json` lines, the pack builds, `loadtest.json`); the only numbers "
             "typed in are the paper's, constants in `scripts/bench_report.py` cited to its "
             "tables (Kim, Choy and Koh 2001, `../shared/docs/paper-notes.md`), measured on a "
             f"{PAPER_MACHINE}. ns per query is the median of the repetitions; ratios are "
             "between figures of this same run.", ""]
    load = run.get("load_average_start")
    lines += ["## The machine", ""]
    lines += table(["CPU", "cores", "memory", "kernel", "compiler", "libraries",
                    "load average at start / end"],
                   [[f"{m.get('cpu', '?')}{' (AVX-512)' if m.get('avx512') else ''}",
                     m.get("cpus", "?"), f"{m.get('memory_gib', '?')} GiB",
                     m.get("kernel", "?"), m.get("compiler", "?"),
                     ", ".join(f"{k} {v}" for k, v in m.get("libraries", {}).items()),
                     f"{fmt(load)} / {fmt(run.get('load_average_end'))}"]])
    if load is not None and m.get("cpus") and load > 0.5 * m["cpus"]:
        lines += ["", f"Other work was running when the run started (load average {load:.1f} "
                  f"on {m['cpus']} cores): timings are noisier than on a quiet machine; tests "
                  "per query and bytes per triangle do not depend on it."]
    lines += ["", "## The walk model", ""]
    for bench in data.benches:
        lines.append(f"- `tf-bench` on {bench['label']} (`{bench['dem']}`), in its own words: "
                     f"{bench['walk_model']}. Sizes asked: "
                     f"{', '.join(f'{s:,}' for s in bench['sizes'])} triangles; the run took "
                     f"{bench['seconds'] / 60:.1f} min, peak memory {bench['peak_rss_mib']:,} MiB.")
    lines += ["", "R is the step length over the terrain's mean edge length. The paper does not "
              "say how its walks moved; calibration (`../shared/docs/calibration.md`) puts its "
              f"figures near R = {CALIBRATION_R}, so the tables compare at that R and the plot "
              "shows every R. Tests per query are point-in-triangle tests (the paper's "
              "\"comparisons\"); node tests (quadtree nodes, grid cells) are counted apart. The "
              "crossing floor is 1 + the number of triangle edges a straight step crosses: what "
              "a walk that follows every step's path costs at least (counted by walking every "
              "path, the oracle's way). Every answer of the first queries of every run is "
              "checked against the brute-force oracle (the mismatches column below).", ""]
    return lines


def section_terrains(data):
    lines = ["## The terrains", "",
             "Made by `tf-bench --dem` from the real DEMs of `../shared/data/terrain/dem`: a "
             "DEM grid is a window centred on the raster (two triangles a cell, the core's "
             "diagonal rule), or, when the raster holds fewer triangles than asked, the whole "
             "raster resampled bilinearly (the factor is in the name: `-x<factor>`); a TIN is the "
             "whole raster simplified by greedy insertion (the loader's `SimplifyGrid`) to the "
             "triangle count, from the raster resampled first when it has fewer samples than "
             "the TIN has triangles. Geographic rasters (degrees) are scaled to metres at their "
             "centre (WGS 84 radii of curvature: a local equirectangular projection) so that "
             "edge lengths and steps are in metres.", ""]
    rows = []
    mismatches = 0
    checked = 0
    tolerated = 0
    for t in data.terrains():
        made = ("greedy-insertion TIN" if t["kind"] == "tin" else "window")
        if t["resample"] > 1.0001:
            made = (f"resampled x{t['resample']:.3g}, " +
                    ("then simplified" if t["kind"] == "tin" else "whole raster"))
        error = (f"{fmt(t['tin_max_error'])} / {fmt(t['tin_rms_error'])}" if t["kind"] == "tin"
                 else "-")
        prepare = f"{t['prepare_ms'] / 1000:.1f} s + {t['mesh_build_ms'] / 1000:.1f} s"
        bad = sum(r["mismatches"] for r in data.rows if r["terrain"] == t["terrain"]
                  and r["dem_label"] == t["dem_label"])
        sample = sum(r["mismatch_sample"] for r in data.rows if r["terrain"] == t["terrain"]
                     and r["dem_label"] == t["dem_label"])
        mismatches += bad
        checked += sample
        tolerated += sum(r.get("float_tolerated", 0) for r in data.rows
                         if r["terrain"] == t["terrain"] and r["dem_label"] == t["dem_label"])
        rows.append([f"`{t['terrain']}`", t["kind"].upper(), t["source"], made,
                     f"{t['triangles']:,}", fmt(t["mean_edge_length"]), error, prepare,
                     f"{bad} / {sample:,}"])
    lines += table(["terrain", "kind", "source", "made as", "triangles", "mean edge, m",
                    "TIN error max / RMS, m", "made + tables", "mismatches / checked"], rows)
    by_locator = {}
    for r in data.rows:
        if r["mismatches"]:
            by_locator[r["locator"]] = by_locator.get(r["locator"], 0) + r["mismatches"]
    whose = ("" if not by_locator else " (" + ", ".join(
        f"`{loc}` {n:,}" for loc, n in sorted(by_locator.items())) + ")")
    bullet = (" Bullet accepts a ray's hit up to 10^-4 of the triangle's size outside its edges "
              "(`btTriangleRaycastCallback`'s edge tolerance), so near an edge it may answer the "
              "neighbour's plane, centimetres off on a steep TIN sliver." if "bullet-mesh" in
              by_locator else "")
    lines += ["", f"Mismatches against the oracle over the whole run: {mismatches} in "
              f"{checked:,} checked answers{whose} (besides {tolerated:,} answers of the float32 "
              "ray casters, Embree and Bullet, on the neighbouring triangle at a shared edge, "
              f"their height within 1 mm: the tolerance `tests/baseline` states).{bullet}"]
    resampled = [t for t in data.terrains() if t["resample"] > 1.0001]
    if resampled:
        lines += ["", "Resampled terrains: " + "; ".join(
            f"`{t['terrain']}` is `{t['source']}` resampled bilinearly by {t['resample']:.3g}"
            + (" and then simplified" if t["kind"] == "tin" else "") for t in resampled) +
            ". They are real terrain at the source's resolution; the detail between its "
            "samples is interpolated, not measured (no synthetic terrain is used)."]
    return lines + [""]


def section_table3(data, notes):
    size = data.paper_size()
    r0 = data.ratio_near(CALIBRATION_R)
    lines = ["## Table 3: tests per query, QOTA, Performer and the neighbouring area search", ""]
    if size is None or data.get("tin", size, "nas", r0) is None:
        notes["table3"] = "Table 3 was not part of this run."
        return lines + ["Not in this run (no TIN of the paper's size).", ""]
    t = data.get("tin", size, "nas", r0)
    lines += [f"The TIN `{t['terrain']}` ({t['triangles']:,} triangles; the paper's Table 3 "
              f"used 13,346 polygons, and its {PAPER_TABLE3['nas-zones']} is Table 4's TIN "
              "figure). Tests per query at "
              "every step ratio R, node tests in brackets; the paper's column is its Table 3.",
              ""]
    header = ["locator", "role", "paper (Table 3)"] + [f"R = {r:g}" for r in data.ratios]
    rows = []
    for loc in data.kind_locators["tin"]:
        if loc in UNCOUNTED:
            continue
        cells = []
        for r in data.ratios:
            row = data.get("tin", size, loc, r)
            if row is None:
                cells.append("-")
            elif row["node_tests_per_query"] > 0.005:
                cells.append(f"{fmt(row['tests_per_query'])} (+{fmt(row['node_tests_per_query'])})")
            else:
                cells.append(fmt(row["tests_per_query"]))
        paper = PAPER_TABLE3.get(loc)
        rows.append([f"`{loc}`", LOCATOR_ROLE[loc],
                     f"{paper:g} ({PAPER_TABLE3_NAMES[loc]})" if paper else "-"] + cells)
    rows.append(["crossing floor", "1 + edges crossed by the step", "-"] +
                [fmt(data.value("tin", size, "nas", r, "floor_tests_per_query")) for r in
                 data.ratios])
    lines += table(header, rows)
    lines += ["", "In time (ns per query, median of the repetitions), Embree's ray cast beside "
              "them:", ""]
    rows = []
    for loc in data.kind_locators["tin"]:
        rows.append([f"`{loc}`"] + [fmt(data.value("tin", size, loc, r, "ns_per_query"))
                                    for r in data.ratios])
    best = [fastest(data, "tin", size, r) for r in data.ratios]
    rows.append(["fastest (within 5%)"] +
                [", ".join(f"`{loc}`" for loc in b[2]) if b else "-" for b in best])
    lines += table(["locator"] + [f"R = {r:g}" for r in data.ratios], rows)

    # What this means.
    zones = data.value("tin", size, "nas-zones", r0, "tests_per_query")
    nas = data.value("tin", size, "nas", r0, "tests_per_query")
    floor = data.value("tin", size, "nas", r0, "floor_tests_per_query")
    qota = data.get("tin", size, "qota", r0)
    local = data.value("tin", size, "qota-local", r0, "tests_per_query")
    brute = data.value("tin", size, "brute", r0, "tests_per_query")
    paper = PAPER_TABLE3["nas-zones"]
    closeness = ("close to" if abs(zones / paper - 1) < 0.15 else
                 "below" if zones < paper else "above")
    text = [f"At R = {r0:g} the paper's own order (`nas-zones`) costs {fmt(zones)} tests per "
            f"query on this TIN, {closeness} the paper's {paper}; our walk (`nas`) costs "
            f"{fmt(nas)}, {100 * (1 - nas / zones):.0f}% fewer, and "
            + (f"sits on the crossing floor ({fmt(floor)})" if abs(nas - floor) < 0.02 * floor
               else f"{'above' if nas > floor else 'below'} the crossing floor ({fmt(floor)})")
            + "."]
    if qota and local:
        text.append(f"QOTA from the root takes {fmt(qota['tests_per_query'])} triangle tests "
                    f"plus {fmt(qota['node_tests_per_query'])} node tests (the paper: "
                    f"{PAPER_TABLE3['qota']}), and with the last triangle first {fmt(local)} "
                    f"(the paper: {PAPER_TABLE3['qota-local']}).")
        ours = [v for v in (brute, qota["tests_per_query"], local, zones) if v is not None]
        if ours == sorted(ours, reverse=True):
            text.append("The order of the paper's columns holds in triangle tests: each step "
                        "of locality cuts them, and the neighbouring area search needs fewest.")
        else:
            text.append("The order of the paper's columns does not fully hold here in "
                        "triangle tests: " + ", ".join(
                            f"{n} {fmt(v)}" for n, v in zip(
                                ("brute", "qota", "qota-local", "nas-zones"),
                                (brute, qota["tests_per_query"], local, zones)) if v) + ".")
    if brute:
        text.append(f"Brute force in index order takes {fmt(brute)} tests, about half the "
                    f"{t['triangles']:,} triangles, as any scan without a structure must; "
                    f"the paper's {PAPER_TABLE3['brute']} for Performer's collision detection is "
                    f"{ratio_text(brute, PAPER_TABLE3['brute'])} less: a different routine in "
                    "the same role, whose culling the paper does not describe.")
    long_r = [r for r in data.ratios if r >= 1]
    wins = []
    for r in long_r:
        z = data.value("tin", size, "nas-zones", r, "tests_per_query")
        q = data.value("tin", size, "qota", r, "tests_per_query")
        if z and q and q + data.value("tin", size, "qota", r, "node_tests_per_query") < z:
            wins.append(r)
    if wins:
        text.append(f"The zone order stops paying at long steps: from R = {wins[0]:g} QOTA's "
                    "tests and node tests together are fewer than the zone order's tests; "
                    "`nas` leaves such jumps to the grid index and stays at "
                    f"{fmt(data.value('tin', size, 'nas', wins[0], 'tests_per_query'))}.")
    ns_nas = data.value("tin", size, "nas", r0, "ns_per_query")
    ns_embree = data.value("tin", size, "embree", r0, "ns_per_query")
    if ns_nas and ns_embree:
        text.append(f"In time at R = {r0:g}, `nas` answers in {fmt(ns_nas)} ns, Embree's ray "
                    f"cast in {fmt(ns_embree)} ns ({ratio_text(ns_embree, ns_nas)} slower).")
    lost = [(r, b) for b, r in zip(best, data.ratios) if b and "nas" not in b[2]]
    if lost:
        text.append("`nas` is not the fastest everywhere: " + "; ".join(
            f"at R = {r:g} {winners_text(b)} ({fmt(b[1])} ns against "
            f"{fmt(data.value('tin', size, 'nas', r, 'ns_per_query'))})" for r, b in lost) + ".")
    else:
        text.append("`nas` is the fastest (or within 5% of it) at every R on this terrain.")
    notes["table3"] = " ".join(text)
    return lines + [""]


def section_table4(data, notes):
    r0 = data.ratio_near(CALIBRATION_R)
    lines = ["## Table 4: TIN and DEM at the paper's sizes, and at about 1M and 16M triangles", "",
             f"Tests per query at R = {r0:g}. The paper's rows are its Table 4 (neighbouring "
             "area search), which lists 13,346, 3,996, 972; here the sizes ascend. A cell "
             "with \"-\" is a size that DEM does not reach without resampling (the second DEM "
             "is taken as it is).", ""]
    sizes = sorted({r["target"] for r in data.rows})
    if not sizes:
        notes["table4"] = "Table 4 was not part of this run."
        return lines + ["Not in this run.", ""]
    rows = []
    for kind in ("tin", "dem"):
        rows.append([f"**{kind.upper()}**", "paper (Table 4)"] +
                    [fmt(PAPER_TABLE4[kind].get(s)) for s in sizes])
        for bench in data.benches:
            for loc in ("nas-zones", "nas"):
                rows.append([f"{kind.upper()} {bench['label']}", f"`{loc}`"] +
                            [fmt(data.value(kind, s, loc, r0, "tests_per_query", bench["label"]))
                             for s in sizes])
            rows.append([f"{kind.upper()} {bench['label']}", "crossing floor"] +
                        [fmt(data.value(kind, s, "nas", r0, "floor_tests_per_query",
                                        bench["label"])) for s in sizes])
    lines += table(["terrain", "locator"] + [size_label(s) for s in sizes], rows)
    lines += ["", f"In time (ns per query at R = {r0:g}, {data.primary}):", ""]
    rows = []
    primary_sizes = data.sizes()
    for kind in ("tin", "dem"):
        for loc in data.kind_locators[kind]:
            rows.append([kind.upper(), f"`{loc}`"] +
                        [fmt(data.value(kind, s, loc, r0, "ns_per_query")) for s in primary_sizes])
        for ours in ("nas", "nas-grid"):
            if ours not in data.kind_locators[kind]:
                continue
            rows.append([kind.upper(), f"embree / {ours}"] +
                        [ratio_text(data.value(kind, s, "embree", r0, "ns_per_query"),
                                    data.value(kind, s, ours, r0, "ns_per_query"))
                         for s in primary_sizes])
    lines += table(["kind", "locator"] + [size_label(s) for s in primary_sizes], rows)

    text = []
    for kind in ("tin", "dem"):
        values = [data.value(kind, s, "nas-zones", r0, "tests_per_query") for s in primary_sizes]
        values = [v for v in values if v]
        ours = [data.value(kind, s, "nas", r0, "tests_per_query") for s in primary_sizes]
        ours = [v for v in ours if v]
        if not values:
            continue
        spread = max(values) / min(values) - 1
        paper = PAPER_TABLE4[kind]
        span = lambda v: (f"{fmt(min(v))} tests per query at every size"
                          if fmt(min(v)) == fmt(max(v))
                          else f"{fmt(min(v))} to {fmt(max(v))} tests per query")
        text.append(
            f"On the {kind.upper()}s of {data.primary}, from {size_label(primary_sizes[0])} to "
            f"{size_label(primary_sizes[-1])} triangles, the paper's order costs {span(values)} "
            f"(the paper: {fmt(min(paper.values()))} to {fmt(max(paper.values()))}); "
            + ("the paper's finding that the cost does not grow with the number of polygons "
               f"holds (a spread of {100 * spread:.0f}%)" if spread < 0.25 else
               f"a spread of {100 * spread:.0f}%, more than the paper's")
            + (f"; ours costs {span(ours)}." if ours else "."))
    dem_z = data.value("dem", data.paper_size(), "nas-zones", r0, "tests_per_query")
    tin_z = data.value("tin", data.paper_size(), "nas-zones", r0, "tests_per_query")
    if dem_z and tin_z:
        paper = f"{PAPER_TABLE4['dem'][13346]} against {PAPER_TABLE4['tin'][13346]}"
        text.append("At the paper's largest size the DEM costs "
                    f"{'less' if dem_z < tin_z else 'more'} than the TIN ({fmt(dem_z)} against "
                    f"{fmt(tin_z)}), " + (f"as in the paper ({paper})." if dem_z < tin_z else
                                          f"unlike the paper ({paper})."))
    nas_small = data.value("dem", primary_sizes[0], "nas", r0, "ns_per_query")
    nas_big = data.value("dem", primary_sizes[-1], "nas", r0, "ns_per_query")
    if nas_small and nas_big:
        if nas_big / nas_small >= 1.3:
            text.append(f"The time is another matter: `nas` on the DEM takes {fmt(nas_small)} ns "
                        f"at {size_label(primary_sizes[0])} and {fmt(nas_big)} ns at "
                        f"{size_label(primary_sizes[-1])} ({ratio_text(nas_big, nas_small)}) for "
                        "the same number of tests: a large table's cache and TLB misses, not "
                        "search.")
        else:
            text.append(f"In time too `nas` on the DEM stays nearly flat: {fmt(nas_small)} ns at "
                        f"{size_label(primary_sizes[0])}, {fmt(nas_big)} ns at "
                        f"{size_label(primary_sizes[-1])}.")
    ratios = [(s, data.value(k, s, "embree", r0, "ns_per_query") /
               data.value(k, s, "nas", r0, "ns_per_query"))
              for k in ("tin", "dem") for s in primary_sizes
              if data.value(k, s, "embree", r0, "ns_per_query")
              and data.value(k, s, "nas", r0, "ns_per_query")]
    if ratios:
        lo, hi = min(r for _, r in ratios), max(r for _, r in ratios)
        text.append(f"Embree's ray cast is {lo:.1f}x to {hi:.1f}x slower than `nas` at this "
                    "step over every size and kind.")
    grid_wins = [(k, s) for k in ("dem", "tin") for s in primary_sizes
                 if (b := fastest(data, k, s, r0)) and "grid-index" in b[2]]
    if grid_wins:
        text.append("The plain grid index is the fastest at R = "
                    f"{r0:g} on " + ", ".join(f"the {k.upper()} of {size_label(s)}"
                                              for k, s in grid_wins) + ".")
    notes["table4"] = " ".join(text)
    return lines + [""]


def section_table6(data, notes):
    lines = ["## Table 6: bytes per triangle of every structure", "",
             "Everything a locator needs, per triangle: the mesh (vertices, triangles, edge "
             "neighbours, attributes) plus the locator's own structure (its part in "
             "brackets); Embree's peak while building after the slash. The paper's figures "
             "are its Table 6, its 2001 layout computed by hand (2-byte ids, 4-byte floats, "
             "15.3 neighbours a polygon).", ""]
    r0 = data.ratio_near(CALIBRATION_R)
    cols = []
    for kind in ("dem", "tin"):
        sizes = data.sizes(kind=kind)
        picked = sorted({s for s in sizes if s == data.paper_size()} |
                        {s for s in sizes if s >= 200_000})
        cols += [(kind, s) for s in picked]
    if not cols:
        notes["table6"] = "Table 6 was not part of this run."
        return lines + ["Not in this run.", ""]
    rows = []
    for loc in data.locators:
        cells = []
        for kind, s in cols:
            row = data.get(kind, s, loc, r0)
            if row is None:
                cells.append("-")
                continue
            own = row["structure_bytes_per_triangle"]
            cell = f"{fmt(row['bytes_per_triangle'], 1)} ({fmt(own, 1)})"
            if row["peak_structure_bytes_per_triangle"] > own + 0.05:
                peak = (row["bytes_per_triangle"] - row["structure_bytes_per_triangle"] +
                        row["peak_structure_bytes_per_triangle"])
                cell += f" / {fmt(peak, 1)}"
            cells.append(cell)
        paper = PAPER_TABLE6.get(SAME_STRUCTURE.get(loc, loc))
        rows.append([f"`{loc}`", f"{paper:g}" if paper else "-"] + cells)
    lines += table(["locator", "paper (Table 6)"] +
                   [f"{k.upper()} {size_label(s)}" for k, s in cols], rows)

    big_kind, big = max(cols, key=lambda c: c[1])
    nas = data.value(big_kind, big, "nas", r0, "bytes_per_triangle")
    qota = data.value(big_kind, big, "qota", r0, "bytes_per_triangle")
    embree = data.get(big_kind, big, "embree", r0)
    text = []
    if nas:
        versus = lambda paper: (f"{100 * (1 - nas / paper):.0f}% less than" if nas < paper
                                else f"{100 * (nas / paper - 1):.0f}% more than")
        text.append(f"At {size_label(big)} triangles ({big_kind.upper()}) `nas` needs "
                    f"{fmt(nas, 1)} bytes per triangle with its index, "
                    f"{versus(PAPER_TABLE6['nas-zones'])} the paper's {PAPER_TABLE6['nas-zones']} "
                    f"for its structure and {versus(PAPER_TABLE6['qota'])} the "
                    f"{PAPER_TABLE6['qota']} it gave QOTA"
                    + (": the paper's open question, keep the speed and store less than QOTA, "
                       "is answered." if nas < PAPER_TABLE6["qota"] and (qota is None or nas < qota)
                       else "."))
    if qota:
        text.append(f"The QOTA quadtree here takes {fmt(qota, 1)} bytes per triangle in all.")
    if embree:
        peak = (embree["bytes_per_triangle"] - embree["structure_bytes_per_triangle"] +
                embree["peak_structure_bytes_per_triangle"])
        text.append(f"Embree takes {fmt(embree['bytes_per_triangle'], 1)} "
                    f"({fmt(peak, 1)} at its peak while building).")
    blowups = [(k, s, data.value(k, s, "qota", r0, "bytes_per_triangle"))
               for k in ("dem", "tin") for s in data.sizes(kind=k)
               if (data.value(k, s, "qota", r0, "bytes_per_triangle") or 0) > 1000]
    if blowups:
        text.append("An outlier on the baseline's side: the quadtree takes " + ", ".join(
            f"{fmt(b)} bytes per triangle on the {k.upper()} of {size_label(s)}"
            for k, s, b in blowups) + " triangles: these coarse greedy TINs have long thin "
            "triangles whose bounding boxes overlap over whole areas, and a leaf that meets "
            "more boxes than a leaf may hold is split down to the tree's depth limit there.")
    notes["table6"] = " ".join(text)
    return lines + [""] + section_floor(data)


def section_floor(data):
    """nas-grid against the O(1) cell lookup (grid-cell) on the largest DEM, every R."""
    if "grid-cell" not in data.floors or "nas-grid" not in data.locators:
        return []
    sizes = [s for s in data.sizes(kind="dem")
             if data.value("dem", s, "grid-cell", data.ratios[0], "ns_per_query")]
    if not sizes:
        return []
    big = max(sizes)
    rows = []
    for r in data.ratios:
        floor = data.value("dem", big, "grid-cell", r, "ns_per_query")
        ours = data.value("dem", big, "nas-grid", r, "ns_per_query")
        rows.append([f"{r:g}", fmt(floor), fmt(ours), ratio_text(ours, floor)])
    lines = [f"### The grid layout against the O(1) cell lookup (DEM {size_label(big)})", "",
             "`grid-cell` is the floor a raster allows: the cell by arithmetic on the world "
             "position, the triangle by the side of its diagonal, no session, no lattice, no "
             "blocked rule (a benchmark's mark, not served).", ""]
    return lines + table(["R", "grid-cell ns", "nas-grid ns", "nas-grid / floor"], rows) + [""]


def colour(locator):
    """One colour per locator across every plot."""
    return f"C{LOCATOR_ORDER.index(locator)}" if locator in LOCATOR_ORDER else "k"


def plot_tests(data, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    panels = []
    for kind in ("tin", "dem"):
        sizes = data.sizes(kind=kind)
        if sizes:
            panels.append((kind, data.paper_size() if data.paper_size() in sizes else sizes[0]))
            if sizes[-1] != panels[-1][1]:
                panels.append((kind, sizes[-1]))
    if not panels:
        return False
    columns = 2
    rows = (len(panels) + 1) // 2
    figure, axes = plt.subplots(rows, columns, figsize=(12, 4.6 * rows), squeeze=False)
    for axis, (kind, size) in zip(axes.flat, panels):
        for loc in data.locators:
            if loc in UNCOUNTED:
                continue
            points = [(r, data.value(kind, size, loc, r, "tests_per_query")) for r in data.ratios]
            points = [(r, v) for r, v in points if v]
            if points:
                axis.plot(*zip(*points), "o-", color=colour(loc), label=loc, markersize=4)
        floor = [(r, data.value(kind, size, "nas", r, "floor_tests_per_query"))
                 for r in data.ratios]
        floor = [(r, v) for r, v in floor if v]
        if floor:
            axis.plot(*zip(*floor), "k--", linewidth=2, label="crossing floor")
        paper = PAPER_TABLE4[kind].get(size)
        if paper:
            axis.axhline(paper, color="grey", linestyle=":",
                         label=f"paper, Table 4 ({paper}; its R unknown)")
        name = data.get(kind, size, "nas", data.ratios[0])["terrain"]
        axis.set_title(f"{name}")
        axis.set_xscale("log")
        axis.set_yscale("log")
        axis.set_xlabel("step ratio R (step / mean edge length, log)")
        axis.set_ylabel("point-in-triangle tests per query (log)")
        axis.grid(True, which="both", alpha=0.3)
        axis.legend(fontsize=7)
    for axis in list(axes.flat)[len(panels):]:
        axis.set_visible(False)
    figure.suptitle("Tests per query against step length")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return True


def plot_time(data, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ratios = []
    for wanted in (CALIBRATION_R, 1):
        r = data.ratio_near(wanted)
        if r is not None and r not in ratios:
            ratios.append(r)
    if not ratios:
        return False
    figure, axes = plt.subplots(len(ratios), 2, figsize=(12, 4.6 * len(ratios)), squeeze=False)
    for row, r in enumerate(ratios):
        for col, kind in enumerate(("dem", "tin")):
            axis = axes[row][col]
            for loc in data.locators:
                points = [(data.get(kind, s, loc, r)["triangles"],
                           data.value(kind, s, loc, r, "ns_per_query"))
                          for s in data.sizes(kind=kind) if data.get(kind, s, loc, r)]
                if points:
                    axis.plot(*zip(*points), "o-", color=colour(loc), label=loc, markersize=4)
            axis.set_xscale("log")
            axis.set_yscale("log")
            axis.set_title(f"{kind.upper()} ({data.primary}), R = {r:g}")
            axis.set_xlabel("triangles (log)")
            axis.set_ylabel("ns per query, median (log)")
            axis.grid(True, which="both", alpha=0.3)
            axis.legend(fontsize=7)
    figure.suptitle("Time per query against terrain size")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return True


def section_plots(data, docs_rel, made, notes):
    lines = ["## Tests per query against step length", ""]
    if made.get("tests"):
        lines += [f"![tests per query against step length]({docs_rel}/tests_per_query.png)", "",
                  "Every locator but Embree (which counts no triangle tests) on the paper-size "
                  "and the largest terrain of each kind; the dashed line is the crossing floor, "
                  "the dotted one the paper's figure (its step length unknown).", ""]
    else:
        lines += ["Not in this run.", ""]
    text = []
    size = data.paper_size()
    for kind in ("tin", "dem"):
        crossing = []
        for r in data.ratios:
            z = data.value(kind, size, "nas-zones", r, "tests_per_query")
            f = data.value(kind, size, "nas", r, "floor_tests_per_query")
            if z and f:
                crossing.append((r, z / f))
        if crossing:
            text.append(f"On the {kind.upper()} of {size_label(size)} the zone order costs "
                        f"{crossing[0][1]:.2f}x the crossing floor at R = {crossing[0][0]:g} "
                        f"and {crossing[-1][1]:.2f}x at R = {crossing[-1][0]:g}.")
    if text:
        text.append("Blind zone-2 and zone-3 tests are what the zone order pays over the "
                    "floor; `nas` follows the edge the point lies beyond and pays one test per "
                    "triangle entered, until the step is long enough that the grid index "
                    "answers in fewer.")
    notes["tests"] = " ".join(text)
    lines += ["## Time per query against terrain size", ""]
    if made.get("time"):
        brute = [r["triangles"] for r in data.rows if r["locator"] == "brute"]
        lines += [f"![ns per query against triangle count]({docs_rel}/ns_per_query.png)", "",
                  f"Every locator on the {data.primary} terrains, log-log"
                  + (f"; brute force only where tf-bench runs it (up to {max(brute):,} "
                     "triangles here)." if brute else "."), ""]
    else:
        lines += ["Not in this run.", ""]
    text = []
    for r in [data.ratio_near(CALIBRATION_R), data.ratio_near(1)]:
        if r is None:
            continue
        for kind in ("dem", "tin"):
            won = {}
            for s in data.sizes(kind=kind):
                b = fastest(data, kind, s, r)
                if b:
                    won.setdefault(winners_text(b), []).append(size_label(s))
            if won:
                text.append(f"Fastest at R = {r:g} on the {kind.upper()}s: " + "; ".join(
                    f"{who} at {', '.join(sizes)}" for who, sizes in won.items()) + ".")
    big = data.sizes(kind="dem")
    if big:
        r1 = data.ratio_near(1)
        g = data.value("dem", big[-1], "grid-index", r1, "ns_per_query")
        n = data.value("dem", big[-1], "nas", r1, "ns_per_query")
        if g and n:
            text.append(("On a regular DEM a plain grid index is hard to beat once steps reach "
                         f"an edge length: at R = {r1:g} and {size_label(big[-1])} triangles it "
                         f"answers in {fmt(g)} ns against `nas`'s {fmt(n)}.")
                        if g < n else
                        (f"At R = {r1:g} and {size_label(big[-1])} triangles `nas` ({fmt(n)} "
                         f"ns) still beats the grid index ({fmt(g)} ns) on the DEM."))
    notes["time"] = " ".join(text)
    return lines


def section_packs(data, notes):
    packs = data.run.get("packs")
    lines = ["## Pack builds", ""]
    if not packs:
        notes["packs"] = "The pack builds were not part of this run."
        return lines + ["Not run (--no-packs).", ""]
    lines += ["`tf-pack build` on the primary DEM and on grids written by this run's `tf-bench "
              "--write-grids` (the same resampled grids as the benchmark's, in the DEM's own "
              "CRS); TINs are simplified inside `tf-pack` by the same greedy insertion. Build "
              "time is the whole command (read, simplify, tables, index, checksums, write); "
              "peak memory is the child's own (`ru_maxrss` from `wait4`); open time is "
              "`tf-pack info`'s \"opened in\" (memory-mapped, every checksum checked), the "
              "median of 3.", ""]
    rows = []
    for p in packs:
        rows.append([p["what"], f"`{p['source']}` {p['options']}".strip(), f"{p['triangles']:,}",
                     fmt(p["seconds"]), fmt(p["triangles"] / p["seconds"] / 1e6),
                     f"{p['peak_rss_kib'] / 1024:,.0f}",
                     fmt(p["peak_rss_kib"] * 1024 / p["triangles"], 1),
                     f"{p['pack_bytes'] / 2**20:,.1f}", fmt(p["pack_bytes"] / p["triangles"], 1),
                     fmt(p["open_median_s"] * 1000)])
    lines += table(["pack", "input", "triangles", "build s", "M triangles/s", "peak MiB",
                    "peak B/triangle", "pack MiB", "pack B/triangle", "open ms"], rows)
    dems = [p for p in packs if p["kind"] == "dem"]
    tins = [p for p in packs if p["kind"] == "tin"]
    text = []
    if dems:
        big = max(dems, key=lambda p: p["triangles"])
        text.append(f"A DEM of {big['triangles']:,} triangles packs in {fmt(big['seconds'])} s "
                    f"({fmt(big['triangles'] / big['seconds'] / 1e6)} M triangles/s) with a "
                    f"peak of {big['peak_rss_kib'] / 1024:,.0f} MiB and opens in "
                    f"{fmt(big['open_median_s'] * 1000)} ms.")
    if tins:
        big = max(tins, key=lambda p: p["triangles"])
        text.append(f"Simplifying into a TIN is the slow step: {big['triangles']:,} triangles "
                    f"take {fmt(big['seconds'])} s "
                    f"({fmt(big['triangles'] / big['seconds'] / 1e6)} M triangles/s).")
    notes["packs"] = " ".join(text)
    return lines + [""]


def plot_loadtest(loadtest, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    scenarios = loadtest.get("scenarios", [])
    if not scenarios:
        return False
    ramps = bool(loadtest.get("saturation"))
    figure, axes = plt.subplots(2 if ramps else 1, 2, figsize=(12, 8.4 if ramps else 4.2),
                                squeeze=False)
    (left, right) = axes[0]
    if ramps:
        import loadtest as loadtest_script  # the ramps are drawn as scripts/loadtest draws them
        loadtest_script.plot_ramps(axes[1][0], axes[1][1], loadtest)
    names = [s["name"] for s in scenarios]
    xs = range(len(names))
    service = [s["service"]["throughput_per_s"] for s in scenarios]
    ceiling = [s.get("ceiling", {}).get("throughput_per_s", 0) for s in scenarios]
    left.bar([x - 0.2 for x in xs], service, 0.4, label="tf-server")
    left.bar([x + 0.2 for x in xs], ceiling, 0.4, label="null service (ceiling)")
    left.set_xticks(list(xs), names)
    left.set_yscale("log")
    left.set_ylabel("answered updates per second (log)")
    left.set_title("Throughput per scenario")
    left.legend(fontsize=8)
    for key, offset, label in (("p50", -0.3, "p50"), ("p99", -0.1, "p99"),
                               ("p999", 0.1, "p99.9"), ("max", 0.3, "max")):
        right.bar([x + offset for x in xs],
                  [s["service"]["latency_us"][key] / 1000 for s in scenarios], 0.2, label=label)
    right.set_xticks(list(xs), names)
    right.set_yscale("log")
    right.set_ylabel("round trip per update, ms (log)")
    right.set_title("tf-server latency per scenario")
    right.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return True


def ladder_step(saturation):
    """The factor between the knee's rate and the next rate of the saturation ramp."""
    rates = sorted({s["rate_hz"] for s in saturation.get("steps", [])})
    knee = (saturation.get("best", {}).get("service") or {}).get("rate_hz")
    above = [r for r in rates if knee is not None and r > knee]
    if above:
        return above[0] / knee
    return rates[1] / rates[0] if len(rates) > 1 else float("nan")


def section_loadtest(data, docs_rel, made, notes):
    lines = ["## The server under load", ""]
    status = data.run.get("loadtest", {}).get("status", "not run")
    lt = data.loadtest
    if not lt:
        notes["loadtest"] = f"The load test was {status}."
        return lines + [f"{status[0].upper()}{status[1:]}.", ""]
    terrain = lt.get("terrain", {})
    lines += [f"`scripts/loadtest.py` ({status}): tf-server (`nas`) and the null service "
              "(`--locator null`: the same server and messages, no terrain work, the ceiling) "
              f"on loopback beside the load generator, on `{terrain.get('dem', '?')}` "
              f"({terrain.get('triangles', 0):,} triangles); latency is each update's round "
              "trip from its planned send time. Ratio: the service's answered rate over the "
              "ceiling's.", ""]
    rows = []
    for s in lt.get("scenarios", []):
        r, c = s["service"], s.get("ceiling", {})
        srv = s.get("server", {}).get("service", {})
        ratio = s.get("throughput_ratio")
        if ratio is None and c.get("throughput_per_s"):
            ratio = r["throughput_per_s"] / c["throughput_per_s"]
        lat = r["latency_us"]
        null = s.get("server", {}).get("ceiling", {})
        per_update = lambda server, report: (f"{server['cpu_s'] * 1e6 / report['answered']:.2f}"
                                             if server.get("cpu_s") is not None
                                             and report.get("answered") else "-")
        rows.append([s["name"], s.get("what", ""), f"{r.get('offered_per_s', 0):,.0f}",
                     f"{r['throughput_per_s']:,.0f}", f"{c.get('throughput_per_s', 0):,.0f}",
                     f"{ratio:.3f}" if ratio is not None else "-",
                     *[f"{lat[k] / 1000:.2f}" for k in ("p50", "p99", "p999", "max")],
                     f"{c['latency_us']['p99'] / 1000:.2f}" if c.get("latency_us") else "-",
                     f"{r.get('errors', 0)} / {r.get('lost', 0)} / {r.get('duplicates', 0)}",
                     f"{per_update(srv, r)} / {per_update(null, c) if c else '-'}",
                     f"{srv.get('vmrss_kib', 0) / 1024:,.0f}"])
    lines += table(["scenario", "what", "offered/s", "answered/s", "ceiling/s", "ratio",
                    "p50 ms", "p99 ms", "p99.9 ms", "max ms", "ceiling p99 ms",
                    "errors / lost / dup", "server CPU us/update (ceiling's)",
                    "server RSS MiB"], rows)
    ramps = lt.get("saturation") or []
    ramps = [ramps] if isinstance(ramps, dict) else ramps  # an older report: the crowd's alone
    text = []
    for sat in ramps:
        best, peak = sat.get("best", {}), sat.get("peak", {})
        limit = sat.get("limit_us", 10000) / 1000
        what = sat.get("what", "the crowd's shape")
        lines += ["", f"Saturation ({what}, at rising rates until both servers fail; the knee "
                  f"is the highest rate with p99 under {limit:g} ms and 95% of the offered rate "
                  "answered):", ""]
        srows = []
        for name in ("service", "ceiling"):
            b = best.get(name)
            srows.append([name, f"{b['throughput_per_s']:,.0f}" if b else "none passed",
                          f"{b['p99_us'] / 1000:.2f}" if b else "-",
                          f"{peak[name]:,.0f}" if name in peak else "-"])
        lines += table(["server", "knee, updates/s", "p99 ms", "peak answered/s"], srows)
        sb, cb = best.get("service"), best.get("ceiling")
        shape = sat.get("shape", "crowd")
        if sb and cb:
            text.append(f"At saturation ({shape}) the service carries "
                        f"{sb['throughput_per_s'] / cb['throughput_per_s']:.2f} of the null "
                        f"service's rate ({sb['throughput_per_s']:,.0f} against "
                        f"{cb['throughput_per_s']:,.0f} updates/s)"
                        + (": both passed the same last step of a ladder whose steps are a "
                           f"factor {ladder_step(sat):.2f} apart at the knee, so their "
                           "capacities are within that factor of each other."
                           if sb.get("rate_hz") == cb.get("rate_hz") else "."))
        elif cb and not sb:
            text.append(f"The service passed no step of the {shape} ramp; the ceiling "
                        f"passed up to {cb['throughput_per_s']:,.0f} updates/s.")
    if made.get("loadtest"):
        lines += ["", f"![throughput and latency per scenario]({docs_rel}/loadtest.png)"]
    ratios = [(s["name"], s.get("throughput_ratio")) for s in lt.get("scenarios", [])
              if s.get("throughput_ratio") is not None]
    if ratios:
        sentence = ("Throughput against the ceiling: " +
                    ", ".join(f"{n} {r:.2f}" for n, r in ratios) + ".")
        kept = [s for s in lt.get("scenarios", [])
                if s.get("throughput_ratio") is not None and s["throughput_ratio"] >= 0.95]
        behind = [s for s in lt.get("scenarios", [])
                  if s.get("throughput_ratio") is not None and s["throughput_ratio"] < 0.95]
        if kept:
            sentence += (" The service answers as many updates as the ceiling in " + ", ".join(
                f"{s['name']} (p99 {s['service']['latency_us']['p99'] / 1000:.2f} ms against "
                f"the ceiling's {s['ceiling']['latency_us']['p99'] / 1000:.2f})" for s in kept
                if s.get("ceiling")) + "; there the terrain work shows only in latency and "
                "CPU.")
        for s in behind:
            sentence += (f" In {s['name']} it answers {100 * s['throughput_ratio']:.0f}% of "
                         f"the ceiling's {s['ceiling']['throughput_per_s']:,.0f} updates/s: at "
                         "that load the work the null service does not do (locating, heights) "
                         "is the bottleneck.")
        text.insert(0, sentence)
    notes["loadtest"] = " ".join(text)
    return lines + [""]


def write_report(options):
    data = Data(options.out)
    docs = options.docs
    images = os.path.join(docs, "benchmarks")
    os.makedirs(images, exist_ok=True)
    docs_rel = "benchmarks"
    made = {"tests": plot_tests(data, os.path.join(images, "tests_per_query.png")),
            "time": plot_time(data, os.path.join(images, "ns_per_query.png"))}
    if data.loadtest:
        made["loadtest"] = plot_loadtest(data.loadtest, os.path.join(images, "loadtest.png"))
    notes = {}
    lines = section_header(data, docs_rel)
    lines += section_terrains(data)
    lines += section_table3(data, notes)
    lines += section_table4(data, notes)
    lines += section_table6(data, notes)
    lines += section_plots(data, docs_rel, made, notes)
    lines += section_packs(data, notes)
    lines += section_loadtest(data, docs_rel, made, notes)
    lines += ["## What this means", ""]
    for key, title in (("table3", "Table 3"), ("table4", "Table 4"), ("table6", "Table 6"),
                       ("tests", "Tests against step length"), ("time", "Time against size"),
                       ("packs", "Pack builds"), ("loadtest", "Under load")):
        if notes.get(key):
            lines += [f"**{title}.** {notes[key]}", ""]
    path = os.path.join(docs, "benchmarks.md")
    with open(path, "w") as f:
        f.write("\n".join(lines).rstrip() + "\n")
    log(f"wrote {path} and {images}/")


# ------------------------------------------------------------------------------------- main

def parse_sizes(text):
    try:
        sizes = sorted({int(s.replace("_", "")) for s in text.split(",") if s.strip()})
    except ValueError:
        raise argparse.ArgumentTypeError(f"--sizes takes triangle counts, not '{text}'")
    if not sizes or sizes[0] < 2:
        raise argparse.ArgumentTypeError("--sizes takes triangle counts of at least 2")
    return sizes


def main():
    parser = argparse.ArgumentParser(
        prog="scripts/bench", description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true",
                        help="sizes 972, 3,996, 13,346 and 250,000, 20,000 queries, 3 reps, the "
                             "load test's --quick (a few minutes)")
    parser.add_argument("--out", default=os.path.join(HERE, "build", "bench"),
                        help="folder for the run's JSON (default build/bench)")
    parser.add_argument("--docs", default=os.path.join(HERE, "docs"),
                        help="folder for benchmarks.md and benchmarks/*.png (default docs)")
    parser.add_argument("--build-dir", default=os.path.join(HERE, "build"),
                        help="the CMake build folder (default build; configured if it is not)")
    parser.add_argument("--no-build", action="store_true",
                        help="use the built binaries as they are")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 2,
                        help="build jobs (default: the number of CPUs)")
    parser.add_argument("--no-loadtest", action="store_true", help="skip the load test")
    parser.add_argument("--no-packs", action="store_true", help="skip the pack builds")
    parser.add_argument("--sizes", type=parse_sizes,
                        help="triangle counts (default 972,3996,13346,1000000,16000000)")
    parser.add_argument("--ratios", help="tf-bench step ratios (default tf-bench's)")
    parser.add_argument("--queries", type=int, help="per terrain, locator and R (default 100,000; "
                                                    "--quick 20,000)")
    parser.add_argument("--reps", type=int, help="repetitions (default 5; --quick 3)")
    parser.add_argument("--walkers", type=int, default=256, help="walkers (default 256)")
    parser.add_argument("--dem", help="the primary DEM (default "
                                      f"{os.path.relpath(PRIMARY_DEM[0], HERE)})")
    parser.add_argument("--dem-label", help="its name in terrain names (default: the file's stem)")
    parser.add_argument("--second-dem", help="a second DEM, taken as it is (no resampling), or "
                                             "none (default "
                                             f"{os.path.relpath(SECOND_DEM[0], HERE)})")
    parser.add_argument("--second-dem-label")
    parser.add_argument("--keep", action="store_true", help="keep the packs and grids written")
    parser.add_argument("--report-only", action="store_true",
                        help="only write the report, from the JSON already in --out")
    options = parser.parse_args()
    if options.dem and not options.dem_label:
        options.dem_label = os.path.splitext(os.path.basename(options.dem))[0]
    if options.second_dem and options.second_dem != "none" and not options.second_dem_label:
        options.second_dem_label = os.path.splitext(os.path.basename(options.second_dem))[0]
    options.sizes = options.sizes or (QUICK_SIZES if options.quick else FULL_SIZES)
    options.queries = options.queries or (20_000 if options.quick else 100_000)
    options.reps = options.reps or (3 if options.quick else 5)
    options.out = os.path.abspath(options.out)
    options.build_dir = os.path.abspath(options.build_dir)
    if not options.report_only:
        do_run(options)
    write_report(options)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Failure as e:
        log(str(e))
        sys.exit(1)
    except subprocess.CalledProcessError as e:
        log(f"{' '.join(map(str, e.cmd))} exited {e.returncode}")
        sys.exit(1)
