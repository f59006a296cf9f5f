// tf-bench: every locator on the same random-waypoint walks over DEM grids and irregular
// meshes of the paper's sizes and larger; prints tests per query (the paper's comparisons),
// ns per query (median of repetitions), mismatches against the brute-force oracle and bytes
// per triangle, as a table or as JSON lines.
#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "bench_options.h"
#include "dem_terrain.h"
#include "synthetic_terrain.h"
#include "terrain/core_locators.h"
#include "terrain/embree_locator.h"
#include "terrain/grid_locator.h"
#include "terrain/height_grid.h"
#include "terrain/load_error.h"
#include "terrain/locators.h"
#include "terrain/surface.h"
#include "terrain/tin_simplifier.h"
#include "terrain/topology.h"

namespace {

using Clock = std::chrono::steady_clock;
using terrain::LocateResult;
using terrain::Locator;
using terrain::Session;
using terrain::Vec2;

using terrain::bench::Options;
using terrain::bench::WalkModel;

// The walk: queries[i] is walker (i % W)'s (i / W)-th position; starts[w] seeds walker w.
struct Walk {
    std::vector<Vec2> starts;
    std::vector<Vec2> queries;
};

Walk RandomWaypoints(const terrain::Bounds& box, double step, int walkers, uint64_t count,
                     uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> ux(box.min_x, box.max_x), uy(box.min_y, box.max_y);
    struct State {
        Vec2 at, target;
    };
    std::vector<State> state(static_cast<size_t>(walkers));
    Walk walk;
    for (auto& s : state) {
        s = {{ux(rng), uy(rng)}, {ux(rng), uy(rng)}};
        walk.starts.push_back(s.at);
    }
    walk.queries.reserve(count);
    for (uint64_t i = 0; i < count; ++i) {
        State& s = state[i % state.size()];
        const double dx = s.target.x - s.at.x, dy = s.target.y - s.at.y, d = std::hypot(dx, dy);
        if (d <= step) {
            s.at = s.target;
            s.target = {ux(rng), uy(rng)};
        } else {
            s.at = {s.at.x + dx / d * step, s.at.y + dy / d * step};
        }
        walk.queries.push_back(s.at);
    }
    return walk;
}

double Millis(Clock::time_point since) {
    return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

struct Run {
    double ns_per_query = 0;
    double tests = 0, nodes = 0, walked = 0;
    uint64_t not_ok = 0;
};

// One pass over the walk with fresh sessions seeded at the starts (not timed). Each round of
// the walkers (one position each) goes to the locator as one batch, as a simulation host sends
// one message per tick; locators without a batch path answer it one by one.
Run Pass(const Locator& locator, const Walk& walk, std::vector<Session>& sessions) {
    for (size_t w = 0; w < sessions.size(); ++w) {
        sessions[w] = {};
        (void)locator.Follow(sessions[w], walk.starts[w]);
    }
    std::vector<Session*> pointers;
    for (Session& s : sessions) pointers.push_back(&s);
    std::vector<LocateResult> results(sessions.size());
    uint64_t tests = 0, nodes = 0, walked = 0, not_ok = 0;
    const size_t w_count = sessions.size();
    const auto t0 = Clock::now();
    for (size_t begin = 0; begin < walk.queries.size(); begin += w_count) {
        const size_t n = std::min(w_count, walk.queries.size() - begin);
        locator.FollowBatch(std::span(pointers).first(n), std::span(walk.queries).subspan(begin, n),
                            std::span(results).first(n));
        for (size_t i = 0; i < n; ++i) {
            const LocateResult& r = results[i];
            tests += r.cost.triangle_tests;
            nodes += r.cost.node_tests;
            walked += r.cost.walk_triangles;
            not_ok += r.status != terrain::LocateStatus::kOk;
        }
    }
    const double ns = std::chrono::duration<double, std::nano>(Clock::now() - t0).count();
    const double count = double(walk.queries.size());
    Run run;
    run.ns_per_query = ns / count;
    run.tests = double(tests) / count;
    run.nodes = double(nodes) / count;
    run.walked = double(walked) / count;
    run.not_ok = not_ok;
    return run;
}

// The brute-force oracle's answer to each of the first `sample` queries: the first triangle
// (in index order) that contains it, or kNoTriangle. The benchmark's terrains have no blocked
// triangles, so the answer does not depend on the path, and one oracle run serves every locator.
std::vector<terrain::TriangleId> OracleAnswers(const terrain::TriangleMesh& mesh, const Walk& walk,
                                               uint64_t sample) {
    std::vector<terrain::TriangleId> answers;
    const terrain::Bounds& b = mesh.bounds();
    for (uint64_t i = 0; i < std::min<uint64_t>(sample, walk.queries.size()); ++i) {
        const Vec2 p = walk.queries[i];
        terrain::TriangleId found = terrain::kNoTriangle;
        if (p.x >= b.min_x && p.x <= b.max_x && p.y >= b.min_y && p.y <= b.max_y) {
            const terrain::LatticePoint q = mesh.frame().Snap(p);
            for (terrain::TriangleId t = 0;
                 t < mesh.triangle_count() && found == terrain::kNoTriangle; ++t)
                if (mesh.Contains(t, q)) found = t;
        }
        answers.push_back(found);
    }
    return answers;
}

// Whether a locator casts float32 rays (Embree, Bullet): on a shared edge it may answer the
// neighbouring triangle, a float rounding away (the tolerance tests/baseline states).
bool IsRayCaster(std::string_view name) { return name == "embree" || name.starts_with("bullet-"); }

struct Agreement {
    uint64_t mismatches = 0;
    uint64_t tolerated = 0;  // ray casters: a neighbour sharing a vertex, height within 1 mm
};

// nas-grid's triangle ids are the grid layout's: its answer agrees when its triangle has the
// oracle's corners (or, at a border vertex that two triangles hold, has q as a corner) and its
// height is the mesh's bit for bit.
bool GridAgrees(const terrain::GridSurface& grid, const LocateResult& r,
                const terrain::TriangleMesh& mesh, terrain::TriangleId truth,
                terrain::LatticePoint q, double z) {
    if (r.status != terrain::LocateStatus::kOk ||
        std::bit_cast<uint64_t>(r.height) != std::bit_cast<uint64_t>(z)) {
        return false;
    }
    const terrain::GridSurface::Triangle t = grid.Get(r.triangle);
    bool same = true, at_corner = false;
    for (int i = 0; i < 3; ++i) {
        same = same && t.corner[i] == mesh.corner(truth, i);
        at_corner = at_corner || t.corner[i] == q;
    }
    return same || at_corner;
}

// Disagreements with the oracle on the sampled queries, run with the walk's own sessions.
Agreement Mismatches(const Locator& locator, const Walk& walk,
                     const std::vector<terrain::TriangleId>& answers, size_t walkers) {
    const terrain::TriangleMesh& mesh = locator.terrain().mesh;
    const bool caster = IsRayCaster(locator.name());
    const auto* on_grid = dynamic_cast<const terrain::NasGridLocator*>(&locator);
    const terrain::GridSurface* grid = on_grid ? &on_grid->grid() : nullptr;
    std::vector<Session> sessions(walkers);
    for (size_t w = 0; w < walkers; ++w) (void)locator.Follow(sessions[w], walk.starts[w]);
    Agreement agreement;
    for (size_t i = 0; i < answers.size(); ++i) {
        const LocateResult r = locator.Follow(sessions[i % walkers], walk.queries[i]);
        const terrain::TriangleId truth = answers[i];
        if (truth == terrain::kNoTriangle) {
            agreement.mismatches += r.status != terrain::LocateStatus::kOutside;
            continue;
        }
        const terrain::LatticePoint q = mesh.frame().Snap(walk.queries[i]);
        const double z = terrain::HeightAt(mesh, truth, q);
        if (grid != nullptr) {
            agreement.mismatches += !GridAgrees(*grid, r, mesh, truth, q, z);
            continue;
        }
        // grid-cell computes on world positions, not the lattice: its heights agree within
        // rounding, and on a cell's line it may answer the triangle beside.
        if (locator.name() == "grid-cell") {
            agreement.mismatches += r.status != terrain::LocateStatus::kOk ||
                                    std::abs(r.height - z) > 1e-6 * (1 + std::abs(z));
            continue;
        }
        // Ties: a border vertex may lie in two triangles, both with the same height there.
        const bool ok = r.status == terrain::LocateStatus::kOk &&
                        (r.triangle == truth || mesh.Contains(r.triangle, q)) &&
                        std::abs(r.height - z) <= 1e-9 * (1 + std::abs(z));
        if (ok) continue;
        if (caster && r.status == terrain::LocateStatus::kOk && std::abs(r.height - z) <= 1e-3 &&
            terrain::ShareVertex(mesh, r.triangle, truth)) {
            ++agreement.tolerated;
        } else {
            ++agreement.mismatches;
        }
    }
    return agreement;
}

struct Spec {
    std::string kind;
    uint64_t size;  // 0: the real DEM at o.real
};

// A terrain's input before its tables, and where it came from.
struct Prepared {
    terrain::MeshInput input;
    std::optional<terrain::HeightGrid> grid;  // DEMs: the raster, for its grid layout
    bool skip = false;
    std::string name;                  // without the triangle count
    std::string source = "synthetic";  // "synthetic", else the DEM's file name
    double resample = 1;               // > 1: the DEM resampled bilinearly by this factor
    double tin_max_error = 0, tin_rms_error = 0;  // TINs from a DEM: against their grid
    double prepare_ms = 0;  // window, resampling, simplification, triangulation (not reading)
    std::string grid_file;  // the grid written by --write-grids, or ""
};

std::string Factor(double f) {
    char text[32];
    std::snprintf(text, sizeof text, "x%.3g", f);
    return text;
}

Prepared Prepare(const Spec& spec, const Options& o, const terrain::bench::DemSource* dem) {
    namespace tb = terrain::bench;
    const auto t0 = Clock::now();
    Prepared p;
    if (spec.size == 0) {
        const terrain::GridReadResult grid = terrain::ReadAsciiGrid(o.real);
        if (!grid.ok()) throw terrain::LoadError(grid.error);
        p.input = terrain::TriangulateGrid(grid.grid);
        p.grid = grid.grid;
        p.name = "real";
        p.source = std::filesystem::path(o.real).filename().string();
    } else if (dem == nullptr) {
        if (spec.kind == "dem") {
            p.grid = tb::SyntheticDem(spec.size);
            p.input = terrain::TriangulateGrid(*p.grid);
        } else {
            p.input = tb::IrregularTerrain(spec.size, o.seed);
        }
        p.name = spec.kind;
    } else {
        bool resampled = false;
        tb::DemGrid grid = spec.kind == "dem"
                               ? tb::DemWindow(*dem, spec.size, o.resample, resampled)
                               : tb::TinSource(*dem, spec.size, o.resample, resampled);
        if (resampled && !o.resample) {
            std::fprintf(stderr,
                         "tf-bench: %s: %s of %llu triangles would need resampling "
                         "(--no-resample): skipped\n",
                         dem->label.c_str(), spec.kind.c_str(),
                         static_cast<unsigned long long>(spec.size));
            p.skip = true;
            return p;
        }
        p.resample = grid.resample;
        p.source = std::filesystem::path(dem->raster.source).filename().string();
        p.name = spec.kind + "-" + dem->label + (resampled ? "-" + Factor(grid.resample) : "");
        const terrain::HeightGrid metric = tb::InMetres(*dem, grid.grid);
        if (spec.kind == "dem") {
            p.input = terrain::TriangulateGrid(metric);
            p.grid = metric;
        } else {
            terrain::SimplifyResult tin =
                terrain::SimplifyGrid(metric, {.target_triangles = spec.size});
            if (!tin.ok()) throw terrain::LoadError(dem->raster.source + ": " + tin.error);
            p.input = std::move(tin.mesh);
            p.tin_max_error = tin.max_error;
            p.tin_rms_error = tin.rms_error;
        }
        p.prepare_ms = Millis(t0);
        if (!o.write_grids.empty() && (spec.kind == "dem" || resampled)) {
            // In the raster's own CRS (the metric scale is the benchmark's, not the data's).
            const std::string count = std::to_string(spec.size);
            p.grid_file = (std::filesystem::path(o.write_grids) /
                           (p.name + "-" + count + (spec.kind == "dem" ? ".tif" : ".source.tif")))
                              .string();
            tb::WriteGeoTiff(grid.grid, dem->raster.crs, p.grid_file);
        }
        return p;
    }
    p.prepare_ms = Millis(t0);
    return p;
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    if (const std::optional<int> exit =
            terrain::bench::ParseOptions(argc, argv, TERRAIN_DEFAULT_GRID, o)) {
        return *exit;
    }
    if (o.describe) {
        std::printf("%s\n", WalkModel(o).c_str());
        return 0;
    }
    std::vector<uint64_t> sizes;
    for (uint64_t s : o.sizes)
        if (s <= o.max_triangles) sizes.push_back(s);

    if (!o.json) {
        std::printf("walk model: %s\n", WalkModel(o).c_str());
        std::printf("%-28s %-4s %10s %-18s %6s %9s %8s %8s %8s %9s %5s %7s %7s %9s\n", "terrain",
                    "kind", "triangles", "locator", "R", "queries", "tests/q", "nodes/q", "floor/q",
                    "ns/q", "bad", "B/tri", "own B/t", "build ms");
    }
    // Terrains: the synthetic sizes (or those of --dem), then (for DEMs) the real one.
    std::vector<Spec> specs;
    for (const std::string& kind : o.kinds) {
        for (uint64_t size : sizes) specs.push_back({kind, size});
        if (kind == "dem" && !o.real.empty()) specs.push_back({kind, 0});
    }
    std::optional<terrain::bench::DemSource> dem;
    if (!o.dem.empty()) {
        try {
            dem = terrain::bench::ReadDem(o.dem, o.dem_label);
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
        const std::string& kind = spec.kind;
        {
            Prepared prepared;
            try {
                prepared = Prepare(spec, o, dem ? &*dem : nullptr);
            } catch (const terrain::LoadError& e) {
                std::fprintf(stderr, "tf-bench: %s\n", e.what());
                return 1;
            }
            if (prepared.skip) continue;
            auto t0 = Clock::now();
            terrain::BuildResult built = terrain::BuildMesh(prepared.input);
            prepared.input = {};
            if (!built.ok()) {
                std::fprintf(stderr, "tf-bench: %s\n", built.message.c_str());
                return 1;
            }
            terrain::Terrain world = terrain::Terrain::Make(std::move(built.mesh));
            const double mesh_ms = Millis(t0);
            double grid_ms = 0;
            if (prepared.grid) {
                t0 = Clock::now();
                world.grid = std::make_shared<const terrain::GridSurface>(
                    terrain::GridSurface::Build(*prepared.grid));
                prepared.grid.reset();
                grid_ms = Millis(t0);
            }
            const terrain::TriangleMesh& mesh = world.mesh;
            const std::string name = prepared.name + "-" + std::to_string(mesh.triangle_count());

            // Each locator is built once per terrain (its build time is its own structure's,
            // on top of the mesh's); the repetitions interleave them, so that the machine's
            // slow phases (it is shared and noisy) fall on all of them alike.
            struct Entry {
                std::string name;
                std::unique_ptr<Locator> locator;
                double build_ms = 0;
                std::vector<double> ns;
                Run run;
            };
            std::vector<Entry> entries;
            for (const std::string& loc_name : o.locators) {
                // Brute force is quadratic in a benchmark: small meshes only.
                if (loc_name == "brute" && mesh.triangle_count() > 20'000) continue;
                t0 = Clock::now();
                std::unique_ptr<Locator> locator;
                try {
                    locator = terrain::MakeLocator(loc_name, world);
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
                    std::fprintf(stderr, "tf-bench: %s: %s\n", loc_name.c_str(), e.what());
                    return 1;
                }
                if (!locator) {
                    std::fprintf(stderr, "tf-bench: unknown locator '%s'\n", loc_name.c_str());
                    return 2;
                }
                // The grid layout's build is the raster's copy, made with the terrain.
                const double build_ms = loc_name == "nas-grid"
                                            ? grid_ms
                                            : Millis(t0) + (loc_name == "grid-cell" ? grid_ms : 0);
                entries.push_back({loc_name, std::move(locator), build_ms, {}, {}});
            }
            terrain::NasLocator pure_walk(world, {.index_jump_edges = 0});  // floor: 1 + crossings

            for (double ratio : o.ratios) {
                const Walk walk = RandomWaypoints(mesh.bounds(), ratio * mesh.mean_edge_length(),
                                                  o.walkers, o.queries, o.seed + 17);
                Walk short_walk = walk;
                short_walk.queries.resize(std::min<size_t>(walk.queries.size(), 2'000));
                std::vector<Session> sessions(static_cast<size_t>(o.walkers));
                const double floor = 1 + Pass(pure_walk, walk, sessions).walked;
                const uint64_t sample =
                    std::clamp<uint64_t>(400'000'000 / mesh.triangle_count(), 25, 2'000);
                const std::vector<terrain::TriangleId> answers = OracleAnswers(mesh, walk, sample);
                for (Entry& e : entries) e.ns.clear();
                for (int rep = 0; rep < o.reps; ++rep) {
                    for (Entry& e : entries) {
                        e.run = Pass(*e.locator, e.name == "brute" ? short_walk : walk, sessions);
                        e.ns.push_back(e.run.ns_per_query);
                    }
                }
                for (Entry& e : entries) {
                    const Walk& used = e.name == "brute" ? short_walk : walk;
                    std::sort(e.ns.begin(), e.ns.end());
                    const double median = e.ns[e.ns.size() / 2];
                    const Agreement agreement =
                        Mismatches(*e.locator, used, answers, sessions.size());
                    const uint64_t bad = agreement.mismatches;
                    const double structure =
                        double(e.locator->MemoryBytes()) / mesh.triangle_count();
                    // nas-grid and grid-cell read the grid layout only: their bytes are theirs.
                    const bool own_layout = e.name == "nas-grid" || e.name == "grid-cell";
                    const double bytes =
                        (own_layout ? 0 : double(mesh.MemoryBytes()) / mesh.triangle_count()) +
                        structure;
                    const auto* embree =
                        dynamic_cast<const terrain::EmbreeLocator*>(e.locator.get());
                    const double peak =
                        embree ? double(embree->peak_bytes()) / mesh.triangle_count() : structure;
                    const Run& run = e.run;
                    if (o.json) {
                        // nlohmann's writer: strings escaped, a NaN written as null.
                        const nlohmann::ordered_json row = {
                            {"terrain", name},
                            {"kind", kind},
                            {"source", prepared.source},
                            {"resample", prepared.resample},
                            {"triangles", mesh.triangle_count()},
                            {"mean_edge_length", mesh.mean_edge_length()},
                            {"locator", e.name},
                            {"step_ratio", ratio},
                            {"walkers", o.walkers},
                            {"queries", used.queries.size()},
                            {"reps", o.reps},
                            {"seed", o.seed},
                            {"tests_per_query", run.tests},
                            {"node_tests_per_query", run.nodes},
                            {"crossings_per_query", floor - 1},
                            {"floor_tests_per_query", floor},
                            {"ns_per_query", median},
                            {"mismatches", bad},
                            {"float_tolerated", agreement.tolerated},
                            {"mismatch_sample", std::min(answers.size(), used.queries.size())},
                            {"not_ok", run.not_ok},
                            {"bytes_per_triangle", bytes},
                            {"structure_bytes_per_triangle", structure},
                            {"peak_structure_bytes_per_triangle", peak},
                            {"prepare_ms", prepared.prepare_ms},
                            {"mesh_build_ms", mesh_ms},
                            {"build_ms", e.build_ms},
                            {"tin_max_error", prepared.tin_max_error},
                            {"tin_rms_error", prepared.tin_rms_error},
                            {"grid_file", prepared.grid_file}};
                        const std::string line = row.dump();
                        std::printf("%s\n", line.c_str());
                    } else {
                        std::printf(
                            "%-28s %-4s %10u %-18s %6g %9zu %8.3f %8.3f %8.3f %9.1f %5llu %7.1f "
                            "%7.1f %9.0f\n",
                            name.c_str(), kind.c_str(), mesh.triangle_count(), e.name.c_str(),
                            ratio, used.queries.size(), run.tests, run.nodes, floor, median,
                            static_cast<unsigned long long>(bad), bytes, structure,
                            e.build_ms + (own_layout ? 0 : mesh_ms));
                    }
                    std::fflush(stdout);
                }
            }
        }
    }
    return 0;
}
