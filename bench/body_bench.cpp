// body-bench: what a body costs against a point (Google Benchmark), on the bundled terrain's
// mesh and grid layouts: one entity walking random waypoints at 0.1 mean edge lengths a step,
// as a point, as a car of four wheels (2 x 1 mean edge lengths) turning 0.05 rad a step on the
// spot, as the same car heading where it drives (as a vehicle does: its wheels then run beside
// the centre's path), and as a disk of 1 mean edge length. Counters: tests per update and, for
// the disk, the triangles it covers.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "terrain/body.h"
#include "terrain/core_locators.h"
#include "terrain/grid_surface.h"
#include "terrain/height_grid.h"
#include "terrain/mesh_builder.h"
#include "terrain/tools/random_waypoint.h"

namespace {

using terrain::Body;
using terrain::Footprint;
using terrain::Terrain;
using terrain::Vec2;

struct World {
    std::unique_ptr<Terrain> mesh, grid;
};

const World& Bundled() {
    static const World world = [] {
        terrain::GridReadResult read = terrain::ReadAsciiGrid(TERRAIN_DEFAULT_GRID);
        if (!read.ok()) {
            std::fprintf(stderr, "body-bench: %s\n", read.error.c_str());
            std::exit(1);
        }
        terrain::BuildResult built = terrain::BuildMesh(terrain::TriangulateGrid(read.grid));
        World w;
        w.mesh = std::make_unique<Terrain>(Terrain::Make(std::move(built.mesh)));
        w.grid = std::make_unique<Terrain>(Terrain::FromGrid(
            std::make_shared<const terrain::GridSurface>(terrain::GridSurface::Build(read.grid))));
        return w;
    }();
    return world;
}

enum Shape { kPoint, kCar, kDisk, kDrivingCar };

void Follow(benchmark::State& state) {
    const auto shape = static_cast<Shape>(state.range(0));
    const bool grid = state.range(1) != 0;
    const Terrain& terrain = grid ? *Bundled().grid : *Bundled().mesh;
    const auto locator = terrain::MakeCoreLocator(grid ? "nas-grid" : "nas", terrain);
    const double edge = terrain.mean_edge_length();
    Footprint footprint;
    if (shape == kPoint) footprint.contacts = {{0, 0}};
    if (shape == kCar || shape == kDrivingCar) {
        footprint.contacts = {
            {edge, edge / 2}, {edge, -edge / 2}, {-edge, edge / 2}, {-edge, -edge / 2}};
    }
    if (shape == kDisk) footprint.radius = edge;
    const terrain::Bounds b = terrain.bounds();
    const terrain::Bounds inside{b.min_x + 2 * edge, b.min_y + 2 * edge, b.max_x - 2 * edge,
                                 b.max_y - 2 * edge};
    const std::vector<Vec2> walk = terrain::tools::RandomWaypointWalk(inside, 0.1 * edge, 4096, 9);
    Body body(footprint);
    terrain::BodyAnswer answer;
    uint64_t tests = 0, covered = 0, updates = 0;
    size_t i = 0;
    double heading = 0;
    for (auto _ : state) {
        if (shape == kDrivingCar) {
            const Vec2 to = walk[(i + 1) % walk.size()];
            if (to.x != walk[i].x || to.y != walk[i].y) {
                heading = std::atan2(to.y - walk[i].y, to.x - walk[i].x);
            }
        } else {
            heading += 0.05;
        }
        body.Follow(*locator, walk[i], heading, answer);
        tests += answer.tests;
        if (answer.disk) covered += answer.disk->triangles;
        ++updates;
        i = (i + 1) % walk.size();
        benchmark::DoNotOptimize(answer.contacts.data());
    }
    state.counters["tests_per_update"] = double(tests) / double(updates);
    if (shape == kDisk) state.counters["disk_triangles"] = double(covered) / double(updates);
}

BENCHMARK(Follow)
    ->ArgsProduct({{kPoint, kCar, kDrivingCar, kDisk}, {0, 1}})
    ->ArgNames({"shape", "grid"});

}  // namespace

BENCHMARK_MAIN();
