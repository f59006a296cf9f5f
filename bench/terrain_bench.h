// One terrain measured: its tables built, every requested locator built on it once, then for
// each step ratio the same walk through all of them, repetitions interleaved, each row printed
// (a table line, or a JSON line with --json) as soon as it is known.
#pragma once

#include <stdexcept>
#include <string>

#include "bench_options.h"
#include "bench_terrains.h"

namespace terrain::bench {

// What stops the run, with the exit code tf-bench returns (1: bad data, 2: a bad request).
class BenchError : public std::runtime_error {
  public:
    BenchError(const std::string& message, int exit_code)
        : std::runtime_error(message), exit_code_(exit_code) {}
    [[nodiscard]] int exit_code() const { return exit_code_; }

  private:
    int exit_code_;
};

// The table's header line (without --json).
void PrintTableHeader(const Options& o);

// Measures `prepared` (of `spec`). Throws BenchError.
void MeasureTerrain(const Spec& spec, Prepared prepared, const Options& o);

}  // namespace terrain::bench
