// edit-bench: what a live edit costs the server from request to answer (Google Benchmark):
// EditDataset on a pack of a raster (the bundled one, and the 30 m Big Tujunga DEM of
// ../shared/data/terrain when it is there): the edit applied to a copy of the changed tables,
// the locator rebuilt, the record appended to the edit log and fdatasync'd, the catalogue
// swapped. Each iteration raises a disk of 10 mean edge lengths at a random place. Counters:
// triangles changed per edit.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <random>

#include "catalogue.h"
#include "terrain/pack.h"
#include "terrain/prepare.h"
#include "terrain_edits.h"

namespace {

namespace fs = std::filesystem;
using namespace terrain;
using namespace terrain::server;

void Edit(benchmark::State& state, const std::string& input) {
    if (!fs::exists(input)) {
        state.SkipWithError(("no " + input).c_str());
        return;
    }
    const std::string dir =
        (fs::temp_directory_path() / ("edit_bench_" + std::to_string(getpid()))).string();
    fs::remove_all(dir);
    PrepareOptions options;
    options.input = input;
    PreparedTerrain prepared = PrepareTerrain(options);
    (void)WritePack(dir, prepared.terrain, prepared.metadata);
    ServerConfig config;
    config.packs = {dir};
    LiveCatalogue live(LoadCatalogue(config));
    const Bounds b = prepared.terrain.bounds();
    const double edge = prepared.terrain.mean_edge_length();
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> ux(b.min_x, b.max_x), uy(b.min_y, b.max_y);
    uint64_t triangles = 0, edits = 0;
    for (auto _ : state) {
        v1::EditTerrainRequest request;
        request.set_operation(v1::EditTerrainRequest::RAISE);
        request.mutable_centre()->set_x(ux(rng));
        request.mutable_centre()->set_y(uy(rng));
        request.set_radius(10 * edge);
        request.set_falloff(5 * edge);
        request.set_amount(1);
        v1::EditTerrainResponse response;
        if (!EditDataset(live, request, response).ok()) {
            state.SkipWithError("an edit failed");
            break;
        }
        triangles += response.triangles();
        ++edits;
    }
    state.counters["triangles_changed"] = double(triangles) / double(std::max<uint64_t>(edits, 1));
    state.counters["terrain_triangles"] = double(prepared.terrain.triangle_count());
    fs::remove_all(dir);
}

BENCHMARK_CAPTURE(Edit, bundled, std::string(TERRAIN_DEFAULT_GRID))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(40);
BENCHMARK_CAPTURE(Edit, big_tujunga_30m,
                  std::string(TERRAIN_SHARED_DATA) +
                      "/dem/topotoolbox_srtm_bigtujunga30m_utm11.tif")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(20);

}  // namespace

BENCHMARK_MAIN();
