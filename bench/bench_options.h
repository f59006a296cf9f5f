// tf-bench's command line (CLI11): what to measure, on which terrains, how often.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace terrain::bench {

struct Options {
    bool quick = false;
    bool json = false;
    bool describe = false;  // print the walk model and exit
    int walkers = 256;
    int reps = 5;
    uint64_t queries = 100'000;  // per terrain, locator and step ratio
    uint64_t seed = 1;
    uint64_t max_triangles = 16'000'000;
    std::vector<double> ratios{0.05, 0.1, 0.25, 0.5, 1, 2, 4, 16};
    std::vector<std::string> locators;  // every locator by default
    std::vector<std::string> kinds{"dem", "tin"};
    std::vector<uint64_t> sizes{972, 3996, 13346, 1'000'000, 16'000'000};
    std::string real;         // a real DEM (ESRI ASCII grid); "" for none
    std::string dem;          // terrains from this raster instead of synthetic
    std::string dem_label;    // its name in terrain names (default: file stem)
    bool resample = true;     // DEM sizes beyond the raster: resample (or skip)
    std::string write_grids;  // folder for the DEM terrains' grids as GeoTIFF
};

// Parses argv into `o` (`default_real`: the bundled DEM), applying --quick's limits. Returns the
// exit code when the program should stop (--help: 0; a bad argument: 2, with CLI11's message on
// stderr), else nothing.
[[nodiscard]] std::optional<int> ParseOptions(int argc, char** argv,
                                              const std::string& default_real, Options& o);

// The walk model, as the table's header and --describe print it.
[[nodiscard]] std::string WalkModel(const Options& o);

}  // namespace terrain::bench
