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
#include <optional>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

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

struct Options {
    bool quick = false;
    bool json = false;
    int walkers = 256;
    int reps = 5;
    uint64_t queries = 100'000;  // per terrain, locator and step ratio
    uint64_t seed = 1;
    uint64_t max_triangles = 16'000'000;
    std::vector<double> ratios{0.05, 0.1, 0.25, 0.5, 1, 2, 4, 16};
    std::vector<std::string> locators = terrain::AllLocatorNames();
    std::vector<std::string> kinds{"dem", "tin"};
    std::vector<uint64_t> sizes{972, 3996, 13346, 1'000'000, 16'000'000};
    std::string real = TERRAIN_DEFAULT_GRID;  // a real DEM (ESRI ASCII grid); "" for none
    std::string dem;                          // terrains from this raster instead of synthetic
    std::string dem_label;                    // its name in terrain names (default: file stem)
    bool resample = true;                     // DEM sizes beyond the raster: resample (or skip)
    std::string write_grids;                  // folder for the DEM terrains' grids as GeoTIFF
};

// The walk model, as the table's header and --describe print it.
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

void Usage(FILE* out) {
    std::fprintf(
        out,
        "usage: tf-bench [--quick] [--json] [--walkers W] [--reps N] [--queries N]\n"
        "                [--max-triangles N] [--locators a,b,...] [--kinds dem,tin]\n"
        "                [--ratios r1,r2,...] [--sizes n1,n2,...] [--seed N] [--real ASC|none]\n"
        "                [--dem RASTER [--dem-label NAME] [--no-resample] [--write-grids DIR]]\n"
        "                [--describe]\n"
        "Random-waypoint walkers (default 256), each stepping R mean edge lengths towards\n"
        "a random target in the footprint, interleaved round-robin, one session each.\n"
        "Terrains: DEM grids and irregular meshes of 972, 3,996, 13,346, ~1M and ~16M\n"
        "triangles (synthetic), then the bundled real DEM (--real). --quick: terrains up to\n"
        "13,346 triangles (unless --max-triangles) and few queries (a smoke test, < 30 s).\n"
        "--dem RASTER: the terrains of --sizes come from this raster (any GDAL reads)\n"
        "instead: DEM grids are a centred window of about N triangles, or the whole raster\n"
        "resampled bilinearly (\"-x<factor>\" in the name) when it holds fewer; TINs are the\n"
        "whole raster simplified by greedy insertion to N triangles, resampled first when it\n"
        "has fewer than N samples. Geographic rasters are scaled to metres at their centre.\n"
        "--no-resample skips the sizes that would need resampling. --write-grids DIR writes\n"
        "each DEM grid (and each resampled TIN source) as DIR/<terrain>.tif in the raster's\n"
        "CRS. --describe prints the walk model and exits.\n");
}

std::vector<std::string> Split(const std::string& s) {
    std::vector<std::string> out;
    size_t start = 0;
    while (start <= s.size()) {
        const size_t end = std::min(s.find(',', start), s.size());
        if (end > start) out.push_back(s.substr(start, end - start));
        start = end + 1;
    }
    return out;
}

bool ParseUnsigned(const char* text, uint64_t& out) {
    char* end = nullptr;
    const unsigned long long v = std::strtoull(text, &end, 10);
    if (end == text || *end != '\0' || text[0] == '-') return false;
    out = v;
    return true;
}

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

// printf into a std::string.
template <typename... Args>
std::string Format(const char* format, Args... args) {
    const int n = std::snprintf(nullptr, 0, format, args...);
    std::string out(static_cast<size_t>(std::max(n, 0)), '\0');
    std::snprintf(out.data(), out.size() + 1, format, args...);
    return out;
}

// A JSON string literal.
std::string Json(const std::string& text) {
    std::string out = "\"";
    for (const char ch : text) {
        const auto c = static_cast<unsigned char>(ch);
        if (c == '"' || c == '\\') {
            out += '\\';
            out += ch;
        } else if (c < 0x20) {
            out += Format("\\u%04x", unsigned{c});
        } else {
            out += ch;
        }
    }
    return out + "\"";
}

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
    bool walkers_set = false, real_set = false, max_set = false, describe = false;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        auto next = [&]() -> const char* {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "tf-bench: %s needs a value\n", arg.c_str());
                std::exit(2);
            }
            return argv[++i];
        };
        auto number = [&](uint64_t lo, uint64_t hi) {
            uint64_t v = 0;
            const char* text = next();
            if (!ParseUnsigned(text, v) || v < lo || v > hi) {
                std::fprintf(stderr,
                             "tf-bench: %s takes a whole number from %llu to %llu, not '%s'\n",
                             arg.c_str(), static_cast<unsigned long long>(lo),
                             static_cast<unsigned long long>(hi), text);
                std::exit(2);
            }
            return v;
        };
        if (arg == "--help" || arg == "-h") {
            Usage(stdout);
            return 0;
        } else if (arg == "--quick") {
            o.quick = true;
        } else if (arg == "--json") {
            o.json = true;
        } else if (arg == "--walkers") {
            o.walkers = static_cast<int>(number(1, 100000));
            walkers_set = true;
        } else if (arg == "--reps") {
            o.reps = static_cast<int>(number(1, 1000));
        } else if (arg == "--queries") {
            o.queries = number(1, 100'000'000);
        } else if (arg == "--seed") {
            o.seed = number(0, UINT64_MAX);
        } else if (arg == "--max-triangles") {
            o.max_triangles = number(2, 100'000'000);
            max_set = true;
        } else if (arg == "--locators") {
            o.locators = Split(next());
        } else if (arg == "--sizes") {
            o.sizes.clear();
            for (const std::string& t : Split(next())) {
                uint64_t v = 0;
                if (!ParseUnsigned(t.c_str(), v) || v < 2 || v > 100'000'000) {
                    std::fprintf(
                        stderr,
                        "tf-bench: --sizes takes triangle counts from 2 to 10^8, not '%s'\n",
                        t.c_str());
                    return 2;
                }
                o.sizes.push_back(v);
            }
        } else if (arg == "--real") {
            o.real = next();
            real_set = true;
            if (o.real == "none") o.real.clear();
        } else if (arg == "--dem") {
            o.dem = next();
        } else if (arg == "--dem-label") {
            o.dem_label = next();
        } else if (arg == "--no-resample") {
            o.resample = false;
        } else if (arg == "--write-grids") {
            o.write_grids = next();
        } else if (arg == "--describe") {
            describe = true;
        } else if (arg == "--kinds") {
            o.kinds = Split(next());
        } else if (arg == "--ratios") {
            o.ratios.clear();
            for (const std::string& r : Split(next())) {
                char* end = nullptr;
                const double v = std::strtod(r.c_str(), &end);
                if (*end != '\0' || !(v > 0) || !std::isfinite(v)) {
                    std::fprintf(stderr, "tf-bench: --ratios takes positive numbers, not '%s'\n",
                                 r.c_str());
                    return 2;
                }
                o.ratios.push_back(v);
            }
        } else {
            std::fprintf(stderr, "tf-bench: unknown argument '%s'\n", arg.c_str());
            Usage(stderr);
            return 2;
        }
    }
    for (const std::string& k : o.kinds)
        if (k != "dem" && k != "tin") {
            std::fprintf(stderr, "tf-bench: unknown kind '%s' (dem, tin)\n", k.c_str());
            return 2;
        }
    if (o.quick) {
        o.queries = std::min<uint64_t>(o.queries, 20'000);
        o.reps = std::min(o.reps, 3);
        if (!max_set) o.max_triangles = std::min<uint64_t>(o.max_triangles, 13'346);
        o.real.clear();
        if (!walkers_set) o.walkers = 64;
    }
    if (!o.dem.empty() && !real_set) o.real.clear();  // --dem: its terrains only
    if (describe) {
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
                        const std::string line =
                            Format(
                                "{\"terrain\":%s,\"kind\":\"%s\",\"source\":%s,\"resample\":%.4g,"
                                "\"triangles\":%u,\"mean_edge_length\":%.6g,\"locator\":\"%s\","
                                "\"step_ratio\":%g,\"walkers\":%d,\"queries\":%zu,\"reps\":%d,"
                                "\"seed\":%llu,",
                                Json(name).c_str(), kind.c_str(), Json(prepared.source).c_str(),
                                prepared.resample, mesh.triangle_count(), mesh.mean_edge_length(),
                                e.name.c_str(), ratio, o.walkers, used.queries.size(), o.reps,
                                static_cast<unsigned long long>(o.seed)) +
                            Format(
                                "\"tests_per_query\":%.4f,\"node_tests_per_query\":%.4f,"
                                "\"crossings_per_query\":%.4f,\"floor_tests_per_query\":%.4f,"
                                "\"ns_per_query\":%.2f,\"mismatches\":%llu,"
                                "\"float_tolerated\":%llu,"
                                "\"mismatch_sample\":%zu,\"not_ok\":%llu,",
                                run.tests, run.nodes, floor - 1, floor, median,
                                static_cast<unsigned long long>(bad),
                                static_cast<unsigned long long>(agreement.tolerated),
                                std::min(answers.size(), used.queries.size()),
                                static_cast<unsigned long long>(run.not_ok)) +
                            Format(
                                "\"bytes_per_triangle\":%.2f,"
                                "\"structure_bytes_per_triangle\":%.2f,"
                                "\"peak_structure_bytes_per_triangle\":%.2f,"
                                "\"prepare_ms\":%.1f,\"mesh_build_ms\":%.1f,"
                                "\"build_ms\":%.1f,\"tin_max_error\":%.4g,"
                                "\"tin_rms_error\":%.4g,\"grid_file\":%s}",
                                bytes, structure, peak, prepared.prepare_ms, mesh_ms, e.build_ms,
                                prepared.tin_max_error, prepared.tin_rms_error,
                                Json(prepared.grid_file).c_str());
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
