// tf-demo: random-waypoint walkers over a terrain, each with its own session, printing the
// ground height under each step and what finding it cost.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "terrain/core_locators.h"
#include "terrain/height_grid.h"
#include "terrain/mesh_builder.h"
#include "terrain/surface.h"
#include "terrain/tools/random_waypoint.h"

int main(int argc, char** argv) {
    std::string path = TERRAIN_DEFAULT_GRID;
    std::string locator_name = "nas";
    uint32_t entities = 4;
    uint64_t steps = 8, seed = 1;
    double step_edges = 0.5;
    bool quiet = false;
    CLI::App app{
        "tf-demo: walks entities over a terrain (default: the bundled DEM), each towards random "
        "targets with a step of R mean edge lengths, and prints the height under each step and "
        "what finding it cost."};
    app.add_option("--terrain", path, "ESRI ASCII grid");
    app.add_option("--entities", entities, "Walkers, one session each")
        ->check(CLI::Range(1U, 1'000'000U));
    app.add_option("--steps", steps, "Steps per walker")
        ->check(CLI::Range(uint64_t{1}, uint64_t{1'000'000'000}));
    app.add_option("--step-edges", step_edges, "R: the step, in mean edge lengths")
        ->check(CLI::PositiveNumber);
    app.add_option("--locator", locator_name, "nas, nas-zones, grid-index or brute")
        ->check(CLI::IsMember({"nas", "nas-zones", "grid-index", "brute"}));
    app.add_option("--seed", seed, "Seed of the walk");
    app.add_flag("--quiet", quiet, "Only the summary");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 2;
    }

    const auto t0 = std::chrono::steady_clock::now();
    terrain::GridReadResult grid = terrain::ReadAsciiGrid(path);
    if (!grid.ok()) {
        std::fprintf(stderr, "tf-demo: %s\n", grid.error.c_str());
        return 1;
    }
    terrain::BuildResult built = terrain::BuildMesh(terrain::TriangulateGrid(grid.grid));
    if (!built.ok()) {
        std::fprintf(stderr, "tf-demo: %s: %s\n", path.c_str(), built.message.c_str());
        return 1;
    }
    const terrain::Terrain world = terrain::Terrain::Make(std::move(built.mesh));
    const auto locator = terrain::MakeCoreLocator(locator_name, world);
    if (!locator) {
        std::fprintf(stderr, "tf-demo: unknown locator '%s'\n", locator_name.c_str());
        return 2;
    }
    const double build_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const terrain::TriangleMesh& mesh = world.mesh;
    const terrain::Bounds& b = mesh.bounds();
    std::printf("terrain %s: %ux%u samples, %u triangles, %.1f bytes/triangle, built in %.0f ms\n",
                path.c_str(), grid.grid.columns, grid.grid.rows, mesh.triangle_count(),
                world.BytesPerTriangle(), build_ms);
    std::printf(
        "walk: %u entities, random waypoints, step %g mean edge lengths (%.2f), seed %llu, "
        "locator %s\n",
        entities, step_edges, step_edges * mesh.mean_edge_length(),
        static_cast<unsigned long long>(seed), locator_name.c_str());

    std::vector<terrain::tools::RandomWaypointWalker> walkers =
        terrain::tools::RandomWaypointWalkers(b, entities, seed);
    std::vector<terrain::Session> sessions(walkers.size());
    const double stride = step_edges * mesh.mean_edge_length();
    uint64_t queries = 0, tests = 0, outside = 0;
    for (uint64_t s = 0; s < steps; ++s) {
        for (size_t e = 0; e < walkers.size(); ++e) {
            const terrain::Vec2 at = walkers[e].Step(stride);
            const terrain::LocateResult r = locator->Follow(sessions[e], at);
            ++queries;
            tests += r.cost.triangle_tests;
            if (r.status != terrain::LocateStatus::kOk) ++outside;
            if (quiet) continue;
            if (r.status == terrain::LocateStatus::kOk) {
                std::printf(
                    "step %3lld entity %2zu  x %.2f  y %.2f  z %.3f  triangle %u  "
                    "slope %.1f deg  tests %u (%s)\n",
                    static_cast<long long>(s), e, at.x, at.y, r.height, r.triangle,
                    terrain::SlopeRadians(mesh, r.triangle) * 180 / M_PI, r.cost.triangle_tests,
                    terrain::ToString(r.cost.zone));
            } else {
                std::printf("step %3lld entity %2zu  x %.2f  y %.2f  %s\n",
                            static_cast<long long>(s), e, at.x, at.y, terrain::ToString(r.status));
            }
        }
    }
    std::printf(
        "summary: %llu queries, %.3f point-in-triangle tests per query, %llu not on the "
        "terrain\n",
        static_cast<unsigned long long>(queries), double(tests) / double(queries),
        static_cast<unsigned long long>(outside));
    return 0;
}
