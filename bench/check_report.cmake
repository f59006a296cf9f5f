# ctest of scripts/bench's report generator (scripts/bench_report.py) end to end on a tiny run:
# tf-bench --dem on one small real DEM at two sizes with few queries, the pack build, no load
# test. The markdown must have every section, the date, the commit and the walk model, and the
# plots must exist; --report-only must write the same page again from the run's JSON.
# Usage: cmake -DPYTHON=/usr/bin/python3 -DSCRIPT=scripts/bench_report.py -DBUILD_DIR=build
#              -DDEM=raster -DWORK=dir -P check_report.cmake
cmake_minimum_required(VERSION 3.25)
file(REMOVE_RECURSE "${WORK}")
set(args --build-dir "${BUILD_DIR}" --out "${WORK}/out" --docs "${WORK}/docs" --no-loadtest)
execute_process(
  COMMAND "${PYTHON}" "${SCRIPT}" ${args} --no-build --dem "${DEM}" --dem-label smoke
          --second-dem none --sizes 972,13346 --queries 2000 --reps 1 --walkers 32 --ratios 0.1,1
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "bench_report.py exited ${rc}:\n${out}\n${err}")
endif()
set(page "${WORK}/docs/benchmarks.md")
if(NOT EXISTS "${page}")
  message(FATAL_ERROR "no ${page}")
endif()
file(READ "${page}" text)
foreach(expected
    "# Benchmarks" "## The machine" "## The walk model" "random-waypoint walkers"
    "## The terrains" "dem-smoke-972" "tin-smoke-13346"
    "## Table 3" "paper \\(Table 3\\)" "1881" "crossing floor" "`embree`"
    "## Table 4" "paper \\(Table 4\\)" "## Table 6" "paper \\(Table 6\\)" "86.6"
    "## Tests per query against step length" "benchmarks/tests_per_query.png"
    "## Time per query against terrain size" "benchmarks/ns_per_query.png"
    "## Pack builds" "M triangles/s" "## The server under load" "not run \\(--no-loadtest\\)"
    "## What this means" "\\*\\*Table 3\\.\\*\\*" "\\*\\*Table 4\\.\\*\\*" "\\*\\*Table 6\\.\\*\\*"
    " UTC from commit `([0-9a-f]+|unknown)`"
    # None but Bullet's triangle-mesh ray test, whose edge tolerance the page explains.
    "Mismatches against the oracle over the whole run: (0 |[0-9,]+ in [0-9,]+ checked answers \\(`bullet-mesh` [0-9,]+\\))")
  if(NOT text MATCHES "${expected}")
    message(FATAL_ERROR "${page} lacks '${expected}':\n${text}")
  endif()
endforeach()
foreach(png tests_per_query ns_per_query)
  set(file "${WORK}/docs/benchmarks/${png}.png")
  if(NOT EXISTS "${file}")
    message(FATAL_ERROR "no plot ${file}")
  endif()
  file(SIZE "${file}" size)
  if(size LESS 10000)
    message(FATAL_ERROR "${file} is only ${size} bytes")
  endif()
endforeach()
execute_process(COMMAND "${PYTHON}" "${SCRIPT}" ${args} --report-only RESULT_VARIABLE rc
                ERROR_VARIABLE err)
file(READ "${page}" again)
if(NOT rc EQUAL 0 OR NOT again STREQUAL text)
  message(FATAL_ERROR "--report-only exited ${rc} or wrote another page: ${err}")
endif()
file(REMOVE_RECURSE "${WORK}")
message(STATUS "bench_report.py: every section and both plots from a tiny run")
