// tf-demo: random-waypoint walkers over a terrain, each with its own session, printing the
// ground height under each step and what finding it cost.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "terrain/core_locators.h"
#include "terrain/height_grid.h"
#include "terrain/mesh_builder.h"
#include "terrain/surface.h"

namespace {

void Usage(FILE* out) {
    std::fprintf(
        out,
        "usage: tf-demo [--terrain FILE.asc] [--entities N] [--steps N] [--step-edges R]\n"
        "               [--locator nas|nas-zones|grid-index|brute] [--seed N] [--quiet]\n"
        "Walks N entities over the terrain (default: the bundled DEM), each towards random\n"
        "targets with a step of R mean edge lengths, and prints the height under each.\n");
}

bool ParseNumber(const char* text, double& out) {
    char* end = nullptr;
    out = std::strtod(text, &end);
    return end != text && *end == '\0' && std::isfinite(out);
}

}  // namespace

int main(int argc, char** argv) {
    std::string path = TERRAIN_DEFAULT_GRID;
    std::string locator_name = "nas";
    double entities = 4, steps = 8, step_edges = 0.5, seed = 1;
    bool quiet = false;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        auto value = [&](double& out) {
            if (i + 1 >= argc || !ParseNumber(argv[i + 1], out)) {
                std::fprintf(stderr, "tf-demo: %s needs a number\n", arg.c_str());
                std::exit(2);
            }
            ++i;
        };
        if (arg == "--help" || arg == "-h") {
            Usage(stdout);
            return 0;
        } else if (arg == "--terrain" && i + 1 < argc) {
            path = argv[++i];
        } else if (arg == "--locator" && i + 1 < argc) {
            locator_name = argv[++i];
        } else if (arg == "--entities") {
            value(entities);
        } else if (arg == "--steps") {
            value(steps);
        } else if (arg == "--step-edges") {
            value(step_edges);
        } else if (arg == "--seed") {
            value(seed);
        } else if (arg == "--quiet") {
            quiet = true;
        } else {
            std::fprintf(stderr, "tf-demo: unknown argument '%s'\n", arg.c_str());
            Usage(stderr);
            return 2;
        }
    }
    if (entities < 1 || entities > 1e6 || steps < 1 || steps > 1e9 || !(step_edges > 0)) {
        std::fprintf(stderr, "tf-demo: need 1 <= entities <= 10^6, steps >= 1, step-edges > 0\n");
        return 2;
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
        "walk: %g entities, random waypoints, step %g mean edge lengths (%.2f), seed %g, "
        "locator %s\n",
        entities, step_edges, step_edges * mesh.mean_edge_length(), seed, locator_name.c_str());

    std::mt19937_64 rng(static_cast<uint64_t>(seed));
    std::uniform_real_distribution<double> ux(b.min_x, b.max_x), uy(b.min_y, b.max_y);
    struct Walker {
        terrain::Session session;
        terrain::Vec2 at, target;
    };
    std::vector<Walker> walkers(static_cast<size_t>(entities));
    for (auto& w : walkers) w = {{}, {ux(rng), uy(rng)}, {ux(rng), uy(rng)}};
    const double stride = step_edges * mesh.mean_edge_length();
    uint64_t queries = 0, tests = 0, outside = 0;
    for (int64_t s = 0; s < static_cast<int64_t>(steps); ++s) {
        for (size_t e = 0; e < walkers.size(); ++e) {
            Walker& w = walkers[e];
            const double dx = w.target.x - w.at.x, dy = w.target.y - w.at.y;
            const double dist = std::hypot(dx, dy);
            if (dist <= stride) {
                w.at = w.target;
                w.target = {ux(rng), uy(rng)};
            } else {
                w.at = {w.at.x + dx / dist * stride, w.at.y + dy / dist * stride};
            }
            const terrain::LocateResult r = locator->Follow(w.session, w.at);
            ++queries;
            tests += r.cost.triangle_tests;
            if (r.status != terrain::LocateStatus::kOk) ++outside;
            if (quiet) continue;
            if (r.status == terrain::LocateStatus::kOk) {
                std::printf(
                    "step %3lld entity %2zu  x %.2f  y %.2f  z %.3f  triangle %u  "
                    "slope %.1f deg  tests %u (%s)\n",
                    static_cast<long long>(s), e, w.at.x, w.at.y, r.height, r.triangle,
                    terrain::SlopeRadians(mesh, r.triangle) * 180 / M_PI, r.cost.triangle_tests,
                    terrain::ToString(r.cost.zone));
            } else {
                std::printf("step %3lld entity %2zu  x %.2f  y %.2f  %s\n",
                            static_cast<long long>(s), e, w.at.x, w.at.y,
                            terrain::ToString(r.status));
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
