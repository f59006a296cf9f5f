#include "locator_pass.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <span>

#include "terrain/grid_locator.h"
#include "terrain/grid_surface.h"
#include "terrain/surface.h"
#include "terrain/topology.h"

namespace terrain::bench {
namespace {

using Clock = std::chrono::steady_clock;

// nas-grid's triangle ids are the grid layout's: its answer agrees when its triangle has the
// oracle's corners (or, at a border vertex that two triangles hold, has q as a corner) and its
// height is the mesh's bit for bit.
bool GridAgrees(const GridSurface& grid, const LocateResult& r, const TriangleMesh& mesh,
                TriangleId truth, LatticePoint q, double z) {
    if (r.status != LocateStatus::kOk ||
        std::bit_cast<uint64_t>(r.height) != std::bit_cast<uint64_t>(z)) {
        return false;
    }
    const GridSurface::Triangle t = grid.Get(r.triangle);
    bool same = true, at_corner = false;
    for (int i = 0; i < 3; ++i) {
        same = same && t.corner[i] == mesh.corner(truth, i);
        at_corner = at_corner || t.corner[i] == q;
    }
    return same || at_corner;
}

}  // namespace

Run Pass(const Locator& locator, const tools::Walk& walk, std::vector<Session>& sessions,
         size_t warmup_queries) {
    const auto seed = [&] {
        for (size_t w = 0; w < sessions.size(); ++w) {
            sessions[w] = {};
            (void)locator.Follow(sessions[w], walk.starts[w]);
        }
    };
    std::vector<Session*> pointers;
    for (Session& s : sessions) pointers.push_back(&s);
    std::vector<LocateResult> results(sessions.size());
    const size_t w_count = sessions.size();
    const size_t warmup = std::min(warmup_queries, walk.queries.size() / 4);
    if (warmup > 0) {
        seed();
        for (size_t begin = 0; begin < warmup; begin += w_count) {
            const size_t n = std::min(w_count, warmup - begin);
            locator.FollowBatch(std::span(pointers).first(n),
                                std::span(walk.queries).subspan(begin, n),
                                std::span(results).first(n));
        }
    }
    seed();
    uint64_t tests = 0, nodes = 0, walked = 0, not_ok = 0;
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
            not_ok += r.status != LocateStatus::kOk;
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

std::vector<TriangleId> OracleAnswers(const TriangleMesh& mesh, const tools::Walk& walk,
                                      uint64_t sample) {
    std::vector<TriangleId> answers;
    const Bounds& b = mesh.bounds();
    for (uint64_t i = 0; i < std::min<uint64_t>(sample, walk.queries.size()); ++i) {
        const Vec2 p = walk.queries[i];
        TriangleId found = kNoTriangle;
        if (p.x >= b.min_x && p.x <= b.max_x && p.y >= b.min_y && p.y <= b.max_y) {
            const LatticePoint q = mesh.frame().Snap(p);
            for (TriangleId t = 0; t < mesh.triangle_count() && found == kNoTriangle; ++t)
                if (mesh.Contains(t, q)) found = t;
        }
        answers.push_back(found);
    }
    return answers;
}

Agreement Mismatches(const Locator& locator, const tools::Walk& walk,
                     const std::vector<TriangleId>& answers, size_t walkers) {
    const TriangleMesh& mesh = locator.terrain().mesh;
    const bool caster = IsRayCaster(locator.name());
    const auto* on_grid = dynamic_cast<const NasGridLocator*>(&locator);
    const GridSurface* grid = on_grid ? &on_grid->grid() : nullptr;
    std::vector<Session> sessions(walkers);
    for (size_t w = 0; w < walkers; ++w) (void)locator.Follow(sessions[w], walk.starts[w]);
    Agreement agreement;
    for (size_t i = 0; i < answers.size(); ++i) {
        const LocateResult r = locator.Follow(sessions[i % walkers], walk.queries[i]);
        const TriangleId truth = answers[i];
        if (truth == kNoTriangle) {
            agreement.mismatches += r.status != LocateStatus::kOutside;
            continue;
        }
        const LatticePoint q = mesh.frame().Snap(walk.queries[i]);
        const double z = HeightAt(mesh, truth, q);
        if (grid != nullptr) {
            agreement.mismatches += !GridAgrees(*grid, r, mesh, truth, q, z);
            continue;
        }
        // grid-cell computes on world positions, not the lattice: its heights agree within
        // rounding, and on a cell's line it may answer the triangle beside.
        if (locator.name() == "grid-cell") {
            agreement.mismatches +=
                r.status != LocateStatus::kOk || std::abs(r.height - z) > 1e-6 * (1 + std::abs(z));
            continue;
        }
        // Ties: a border vertex may lie in two triangles, both with the same height there.
        const bool ok = r.status == LocateStatus::kOk &&
                        (r.triangle == truth || mesh.Contains(r.triangle, q)) &&
                        std::abs(r.height - z) <= 1e-9 * (1 + std::abs(z));
        if (ok) continue;
        if (caster && r.status == LocateStatus::kOk && std::abs(r.height - z) <= 1e-3 &&
            ShareVertex(mesh, r.triangle, truth)) {
            ++agreement.tolerated;
        } else {
            ++agreement.mismatches;
        }
    }
    return agreement;
}

}  // namespace terrain::bench
