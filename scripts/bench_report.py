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

The work is in scripts/benchreport/: paper (the paper's constants), running, data, plots and
markdown; this is the command line.
"""

import argparse
import os
import subprocess
import sys

import procs
from benchreport.markdown import write_report
from benchreport.running import FULL_SIZES, HERE, PRIMARY_DEM, QUICK_SIZES, SECOND_DEM, do_run, log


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
    except procs.Failure as e:
        log(str(e))
        sys.exit(1)
    except subprocess.CalledProcessError as e:
        log(f"{' '.join(map(str, e.cmd))} exited {e.returncode}")
        sys.exit(1)
