#include "bench_options.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "terrain/locators.h"

namespace terrain::bench {

std::optional<int> ParseOptions(int argc, char** argv, const std::string& default_real,
                                Options& o) {
    o.locators = AllLocatorNames();
    o.real = default_real;
    CLI::App app{"tf-bench: every locator on the same random-waypoint walks"};
    app.footer(
        "Random-waypoint walkers (default 256), each stepping R mean edge lengths towards a "
        "random target in the footprint, interleaved round-robin, one session each. Terrains: "
        "DEM grids and irregular meshes of 972, 3,996, 13,346, ~1M and ~16M triangles "
        "(synthetic), then the bundled real DEM (--real).\n"
        "--dem RASTER: the terrains of --sizes come from this raster (any GDAL reads) instead: "
        "DEM grids are a centred window of about N triangles, or the whole raster resampled "
        "bilinearly (\"-x<factor>\" in the name) when it holds fewer; TINs are the whole "
        "raster simplified by greedy insertion to N triangles, resampled first when it has "
        "fewer than N samples. Geographic rasters are scaled to metres at their centre.");
    app.add_flag("--quick", o.quick,
                 "Terrains up to 13,346 triangles (unless --max-triangles) and few queries: a "
                 "smoke test, under 30 s");
    app.add_flag("--json", o.json, "One JSON object per line instead of the table");
    CLI::Option* walkers = app.add_option("--walkers", o.walkers, "Walkers, one session each")
                               ->check(CLI::Range(1, 100'000))
                               ->capture_default_str();
    app.add_option("--reps", o.reps, "Runs per locator; the median is printed")
        ->check(CLI::Range(1, 1000))
        ->capture_default_str();
    app.add_option("--queries", o.queries, "Queries per terrain, locator and step ratio")
        ->check(CLI::Range(uint64_t{1}, uint64_t{100'000'000}))
        ->capture_default_str();
    CLI::Option* max_triangles =
        app.add_option("--max-triangles", o.max_triangles, "Skip sizes above this")
            ->check(CLI::Range(uint64_t{2}, uint64_t{100'000'000}))
            ->capture_default_str();
    app.add_option("--locators", o.locators, "Locators to run (comma-separated)")
        ->delimiter(',')
        ->check(CLI::IsMember(AllLocatorNames()));
    app.add_option("--kinds", o.kinds, "Terrain kinds (comma-separated)")
        ->delimiter(',')
        ->check(CLI::IsMember({"dem", "tin"}));
    app.add_option("--ratios", o.ratios, "Step lengths R in mean edge lengths (comma-separated)")
        ->delimiter(',')
        ->check(CLI::Validator(
            [](std::string& text) -> std::string {
                char* end = nullptr;
                const double v = std::strtod(text.c_str(), &end);
                return end != text.c_str() && *end == '\0' && v > 0 && std::isfinite(v)
                           ? ""
                           : "takes positive numbers, not '" + text + "'";
            },
            "POSITIVE"));
    app.add_option("--sizes", o.sizes, "Triangle counts (comma-separated)")
        ->delimiter(',')
        ->check(CLI::Range(uint64_t{2}, uint64_t{100'000'000}));
    app.add_option("--seed", o.seed, "Seed of the walks")->capture_default_str();
    std::string real;
    CLI::Option* real_option =
        app.add_option("--real", real,
                       "A real DEM (ESRI ASCII grid) after the synthetic ones, or "
                       "'none' (default: the bundled one)");
    app.add_option("--dem", o.dem, "Terrains of --sizes from this raster instead (see below)");
    app.add_option("--dem-label", o.dem_label, "The --dem raster's name in terrain names");
    bool no_resample = false;
    app.add_flag("--no-resample", no_resample, "Skip the sizes that would need resampling");
    app.add_option("--write-grids", o.write_grids,
                   "Write each DEM grid (and each resampled TIN source) as DIR/<terrain>.tif in "
                   "the raster's CRS");
    app.add_flag("--describe", o.describe, "Print the walk model and exit");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // --help prints and succeeds; a bad argument is a usage error (2), as in the other tools.
        return app.exit(e) == 0 ? 0 : 2;
    }
    o.resample = !no_resample;
    if (real_option->count() > 0) o.real = real == "none" ? "" : real;
    if (o.quick) {
        o.queries = std::min<uint64_t>(o.queries, 20'000);
        o.reps = std::min(o.reps, 3);
        if (max_triangles->count() == 0)
            o.max_triangles = std::min<uint64_t>(o.max_triangles, 13'346);
        o.real.clear();
        if (walkers->count() == 0) o.walkers = 64;
    }
    if (!o.dem.empty() && real_option->count() == 0) o.real.clear();  // --dem: its terrains only
    return std::nullopt;
}

std::string WalkModel(const Options& o) {
    char text[512];
    std::snprintf(text, sizeof text,
                  "%d random-waypoint walkers, each stepping R mean edge lengths towards a "
                  "random target in the footprint (new target on arrival), interleaved "
                  "round-robin, one session each; %llu queries per run, median of %d runs; "
                  "seed %llu",
                  o.walkers, static_cast<unsigned long long>(o.queries), o.reps,
                  static_cast<unsigned long long>(o.seed));
    return text;
}

}  // namespace terrain::bench
