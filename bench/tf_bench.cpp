// tf-bench: every locator on the same random-waypoint walks over DEM grids and irregular
// meshes of the paper's sizes and larger; prints tests per query (the paper's comparisons),
// ns per query (median of repetitions), mismatches against the brute-force oracle and bytes
// per triangle, as a table or as JSON lines. The work is in bench_terrains (which terrains),
// terrain_bench (one terrain measured) and locator_pass (one locator over one walk).
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "bench_options.h"
#include "bench_terrains.h"
#include "dem_terrain.h"
#include "terrain/load_error.h"
#include "terrain_bench.h"

using namespace terrain::bench;

int main(int argc, char** argv) {
    Options o;
    if (const std::optional<int> exit = ParseOptions(argc, argv, TERRAIN_DEFAULT_GRID, o)) {
        return *exit;
    }
    if (o.describe) {
        std::printf("%s\n", WalkModel(o).c_str());
        return 0;
    }
    std::vector<uint64_t> sizes;
    for (uint64_t s : o.sizes)
        if (s <= o.max_triangles) sizes.push_back(s);

    if (!o.json) PrintTableHeader(o);
    // Terrains: the synthetic sizes (or those of --dem), then (for DEMs) the real one.
    std::vector<Spec> specs;
    for (const std::string& kind : o.kinds) {
        for (uint64_t size : sizes) specs.push_back({kind, size});
        if (kind == "dem" && !o.real.empty()) specs.push_back({kind, 0});
    }
    std::optional<DemSource> dem;
    if (!o.dem.empty()) {
        try {
            dem = ReadDem(o.dem, o.dem_label);
        } catch (const terrain::LoadError& e) {
            std::fprintf(stderr, "tf-bench: %s\n", e.what());
            return 1;
        }
    }
    if (!o.write_grids.empty()) {
        std::error_code error;
        std::filesystem::create_directories(o.write_grids, error);
        if (error) {
            std::fprintf(stderr, "tf-bench: %s: %s\n", o.write_grids.c_str(),
                         error.message().c_str());
            return 1;
        }
    }
    for (const Spec& spec : specs) {
        try {
            Prepared prepared = Prepare(spec, o, dem ? &*dem : nullptr);
            if (prepared.skip) continue;
            MeasureTerrain(spec, std::move(prepared), o);
        } catch (const terrain::LoadError& e) {
            std::fprintf(stderr, "tf-bench: %s\n", e.what());
            return 1;
        } catch (const BenchError& e) {
            std::fprintf(stderr, "tf-bench: %s\n", e.what());
            return e.exit_code();
        }
    }
    return 0;
}
