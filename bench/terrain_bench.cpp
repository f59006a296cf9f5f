#include "terrain_bench.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "locator_pass.h"
#include "terrain/core_locators.h"
#include "terrain/embree_locator.h"
#include "terrain/grid_surface.h"
#include "terrain/locators.h"
#include "terrain/tools/random_waypoint.h"

namespace terrain::bench {
namespace {

using Clock = std::chrono::steady_clock;
using tools::RandomWaypoints;
using tools::Walk;

// Untimed queries before each timed pass (Pass): enough for a locator's working set on the
// in-cache sizes to be back in the caches after the locator before it.
constexpr size_t kWarmupQueries = 50'000;

double Millis(Clock::time_point since) {
    return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

// A locator on the terrain: built once per terrain (its build time is its own structure's, on
// top of the mesh's); the repetitions interleave them, so that the machine's slow phases (it
// is shared and noisy) fall on all of them alike.
struct Entry {
    std::string name;
    std::unique_ptr<Locator> locator;
    double build_ms = 0;
    std::vector<double> ns;
    Run run;
};

// Every locator of `o` that holds `world` (`grid_ms`: what its grid layout took to build).
std::vector<Entry> BuildLocators(const Terrain& world, double grid_ms, const Options& o,
                                 const std::string& name) {
    const TriangleMesh& mesh = world.mesh;
    std::vector<Entry> entries;
    for (const std::string& loc_name : o.locators) {
        // Brute force is quadratic in a benchmark: small meshes only.
        if (loc_name == "brute" && mesh.triangle_count() > 20'000) continue;
        const auto t0 = Clock::now();
        std::unique_ptr<Locator> locator;
        try {
            locator = MakeLocator(loc_name, world);
        } catch (const std::exception& e) {
            // Bullet's heightfield and grid-cell hold complete grids only, and nas-grid
            // rasters only: not TINs (stated limits of these layouts, not failures of
            // the run).
            if (loc_name == "bullet-heightfield" || loc_name == "nas-grid" ||
                loc_name == "grid-cell") {
                std::fprintf(stderr, "tf-bench: %s skipped on %s: %s\n", loc_name.c_str(),
                             name.c_str(), e.what());
                continue;
            }
            throw BenchError(loc_name + ": " + e.what(), 1);
        }
        if (!locator) throw BenchError("unknown locator '" + loc_name + "'", 2);
        // The grid layout's build is the raster's copy, made with the terrain.
        const double build_ms =
            loc_name == "nas-grid" ? grid_ms : Millis(t0) + (loc_name == "grid-cell" ? grid_ms : 0);
        entries.push_back({loc_name, std::move(locator), build_ms, {}, {}});
    }
    return entries;
}

// One row of the output: a locator at one step ratio on one terrain.
struct Row {
    const std::string& terrain;
    const std::string& kind;
    const Prepared& prepared;
    const TriangleMesh& mesh;
    const std::string& locator;
    double ratio;
    size_t queries;
    const Run& run;
    double floor, median_ns;
    Agreement agreement;
    size_t mismatch_sample;
    double bytes, structure, peak;  // per triangle
    double mesh_ms, build_ms;
    bool own_layout;  // reads the grid layout only: the mesh's bytes and build are not its own
};

void PrintRow(const Options& o, const Row& r) {
    if (!o.json) {
        std::printf(
            "%-28s %-4s %10u %-18s %6g %9zu %8.3f %8.3f %8.3f %9.1f %5llu %7.1f %7.1f %9.0f\n",
            r.terrain.c_str(), r.kind.c_str(), r.mesh.triangle_count(), r.locator.c_str(), r.ratio,
            r.queries, r.run.tests, r.run.nodes, r.floor, r.median_ns,
            static_cast<unsigned long long>(r.agreement.mismatches), r.bytes, r.structure,
            r.build_ms + (r.own_layout ? 0 : r.mesh_ms));
        std::fflush(stdout);
        return;
    }
    // nlohmann's writer: strings escaped, a NaN written as null.
    const nlohmann::ordered_json row = {{"terrain", r.terrain},
                                        {"kind", r.kind},
                                        {"source", r.prepared.source},
                                        {"resample", r.prepared.resample},
                                        {"triangles", r.mesh.triangle_count()},
                                        {"mean_edge_length", r.mesh.mean_edge_length()},
                                        {"locator", r.locator},
                                        {"step_ratio", r.ratio},
                                        {"walkers", o.walkers},
                                        {"queries", r.queries},
                                        {"reps", o.reps},
                                        {"seed", o.seed},
                                        {"tests_per_query", r.run.tests},
                                        {"node_tests_per_query", r.run.nodes},
                                        {"crossings_per_query", r.floor - 1},
                                        {"floor_tests_per_query", r.floor},
                                        {"ns_per_query", r.median_ns},
                                        {"mismatches", r.agreement.mismatches},
                                        {"float_tolerated", r.agreement.tolerated},
                                        {"mismatch_sample", r.mismatch_sample},
                                        {"not_ok", r.run.not_ok},
                                        {"bytes_per_triangle", r.bytes},
                                        {"structure_bytes_per_triangle", r.structure},
                                        {"peak_structure_bytes_per_triangle", r.peak},
                                        {"prepare_ms", r.prepared.prepare_ms},
                                        {"mesh_build_ms", r.mesh_ms},
                                        {"build_ms", r.build_ms},
                                        {"tin_max_error", r.prepared.tin_max_error},
                                        {"tin_rms_error", r.prepared.tin_rms_error},
                                        {"grid_file", r.prepared.grid_file}};
    std::printf("%s\n", row.dump().c_str());
    std::fflush(stdout);
}

}  // namespace

void PrintTableHeader(const Options& o) {
    std::printf("walk model: %s\n", WalkModel(o).c_str());
    std::printf("%-28s %-4s %10s %-18s %6s %9s %8s %8s %8s %9s %5s %7s %7s %9s\n", "terrain",
                "kind", "triangles", "locator", "R", "queries", "tests/q", "nodes/q", "floor/q",
                "ns/q", "bad", "B/tri", "own B/t", "build ms");
}

void MeasureTerrain(const Spec& spec, Prepared prepared, const Options& o) {
    const std::string& kind = spec.kind;
    auto t0 = Clock::now();
    BuildResult built = BuildMesh(prepared.input);
    prepared.input = {};
    if (!built.ok()) throw BenchError(built.message, 1);
    Terrain world = Terrain::Make(std::move(built.mesh));
    const double mesh_ms = Millis(t0);
    double grid_ms = 0;
    if (prepared.grid) {
        t0 = Clock::now();
        world.grid = std::make_shared<const GridSurface>(GridSurface::Build(*prepared.grid));
        prepared.grid.reset();
        grid_ms = Millis(t0);
    }
    const TriangleMesh& mesh = world.mesh;
    const std::string name = prepared.name + "-" + std::to_string(mesh.triangle_count());

    std::vector<Entry> entries = BuildLocators(world, grid_ms, o, name);
    NasLocator pure_walk(world, {.index_jump_edges = 0});  // floor: 1 + crossings

    for (double ratio : o.ratios) {
        const Walk walk = RandomWaypoints(mesh.bounds(), ratio * mesh.mean_edge_length(),
                                          static_cast<size_t>(o.walkers), o.queries, o.seed + 17);
        Walk short_walk = walk;
        short_walk.queries.resize(std::min<size_t>(walk.queries.size(), 2'000));
        std::vector<Session> sessions(static_cast<size_t>(o.walkers));
        const double floor = 1 + Pass(pure_walk, walk, sessions).walked;
        const uint64_t sample =
            std::clamp<uint64_t>(400'000'000 / mesh.triangle_count(), 25, 2'000);
        const std::vector<TriangleId> answers = OracleAnswers(mesh, walk, sample);
        for (Entry& e : entries) e.ns.clear();
        for (int rep = 0; rep < o.reps; ++rep) {
            for (Entry& e : entries) {
                // The oracle scans every triangle anyway: no warm-up for it.
                const bool brute = e.name == "brute";
                e.run = Pass(*e.locator, brute ? short_walk : walk, sessions,
                             brute ? 0 : kWarmupQueries);
                e.ns.push_back(e.run.ns_per_query);
            }
        }
        for (Entry& e : entries) {
            const Walk& used = e.name == "brute" ? short_walk : walk;
            std::sort(e.ns.begin(), e.ns.end());
            const double median = e.ns[e.ns.size() / 2];
            const Agreement agreement = Mismatches(*e.locator, used, answers, sessions.size());
            const double structure = double(e.locator->MemoryBytes()) / mesh.triangle_count();
            // nas-grid and grid-cell read the grid layout only: their bytes are theirs.
            const bool own_layout = e.name == "nas-grid" || e.name == "grid-cell";
            const double bytes =
                (own_layout ? 0 : double(mesh.MemoryBytes()) / mesh.triangle_count()) + structure;
            const auto* embree = dynamic_cast<const EmbreeLocator*>(e.locator.get());
            const double peak =
                embree ? double(embree->peak_bytes()) / mesh.triangle_count() : structure;
            PrintRow(o, {.terrain = name,
                         .kind = kind,
                         .prepared = prepared,
                         .mesh = mesh,
                         .locator = e.name,
                         .ratio = ratio,
                         .queries = used.queries.size(),
                         .run = e.run,
                         .floor = floor,
                         .median_ns = median,
                         .agreement = agreement,
                         .mismatch_sample = std::min(answers.size(), used.queries.size()),
                         .bytes = bytes,
                         .structure = structure,
                         .peak = peak,
                         .mesh_ms = mesh_ms,
                         .build_ms = e.build_ms,
                         .own_layout = own_layout});
        }
    }
}

}  // namespace terrain::bench
