#include "terrain/core_locators.h"

#include <algorithm>

#include "terrain/topology.h"
#include "terrain/walk.h"

namespace terrain {
namespace {

// The index's answer as a Found (the path is left to Locator::Follow's check).
Locator::Found FromIndex(const Terrain& terrain, LatticePoint q, LocateCost& cost) {
    cost.zone = Zone::kIndex;
    return {terrain.index.Find(terrain.mesh, q, cost)};
}

}  // namespace

Locator::Found BruteForceLocator::Find(const Session&, LatticePoint q, LocateCost& cost) const {
    cost.zone = Zone::kScan;
    const TriangleMesh& mesh = terrain_.mesh;
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t) {
        ++cost.triangle_tests;
        if (mesh.Contains(t, q)) return {t};
    }
    return {};
}

Locator::Found GridIndexLocator::Find(const Session&, LatticePoint q, LocateCost& cost) const {
    return FromIndex(terrain_, q, cost);
}

Locator::Found NasZonesLocator::Find(const Session& session, LatticePoint q,
                                     LocateCost& cost) const {
    const TriangleMesh& mesh = terrain_.mesh;
    const TriangleId last = session.triangle;
    if (last == kNoTriangle) return FromIndex(terrain_, q, cost);

    cost.zone = Zone::kLastTriangle;
    ++cost.triangle_tests;
    if (session.TriangleContains(q)) return {last, true};

    cost.zone = Zone::kEdgeNeighbor;
    const auto& edge_neighbors = mesh.neighbors(last);
    for (TriangleId n : edge_neighbors) {
        if (n == kNoTriangle) continue;
        ++cost.triangle_tests;
        if (mesh.Contains(n, q)) return {n};
    }

    cost.zone = Zone::kVertexNeighbor;
    TriangleId hit = kNoTriangle;
    for (int k = 0; k < 3 && hit == kNoTriangle; ++k) {
        ForEachAroundVertex(mesh, last, k, [&](TriangleId u, int) {
            if (hit != kNoTriangle || u == last ||
                std::find(edge_neighbors.begin(), edge_neighbors.end(), u) != edge_neighbors.end())
                return;
            ++cost.triangle_tests;
            if (mesh.Contains(u, q)) hit = u;
        });
    }
    if (hit != kNoTriangle) return {hit};

    cost.zone = Zone::kPath;
    const WalkOutcome walk =
        WalkToward(mesh, last, session.lattice, q, mesh.has_blocked(), mesh.triangle_count(), cost);
    switch (walk.end) {
        case WalkEnd::kFound:
            return {walk.triangle, true};
        case WalkEnd::kBlocked:
            return {walk.blocked_triangle, true, true, walk.triangle, walk.exit_edge};
        case WalkEnd::kLeftMesh:
        case WalkEnd::kStepLimit:
            break;
    }
    return FromIndex(terrain_, q, cost);
}

NasLocator::NasLocator(const Terrain& terrain, NasOptions options) : Locator(terrain) {
    const double edges =
        options.index_jump_edges / terrain.mesh.frame().quantum * terrain.mesh.mean_edge_length();
    jump_lattice2_ = edges * edges;
}

bool NasLocator::LongJump(LatticePoint from, LatticePoint q) const {
    if (jump_lattice2_ <= 0 || terrain_.mesh.has_blocked()) return false;
    const double dx = double(q.x) - from.x, dy = double(q.y) - from.y;
    return dx * dx + dy * dy > jump_lattice2_;
}

Locator::Found NasLocator::Find(const Session& session, LatticePoint q, LocateCost& cost) const {
    if (session.triangle == kNoTriangle) return FromIndex(terrain_, q, cost);
    // Zone 1 first, on the session's copy of its triangle: most queries end here without
    // reading the mesh.
    ++cost.triangle_tests;
    if (session.TriangleContains(q)) {
        cost.zone = Zone::kLastTriangle;
        return {session.triangle, true};
    }
    if (LongJump(session.lattice, q)) return FromIndex(terrain_, q, cost);
    // The walk's first step is the test just made, on the same triangle: not counted again.
    --cost.triangle_tests;
    return Walk(session, q, session.triangle, -1, cost);
}

Locator::Found NasLocator::Walk(const Session& session, LatticePoint q, TriangleId start, int entry,
                                LocateCost& cost) const {
    const TriangleMesh& mesh = terrain_.mesh;
    const WalkOutcome walk = WalkToward(mesh, start, session.lattice, q, mesh.has_blocked(),
                                        mesh.triangle_count(), cost, entry);
    switch (walk.end) {
        case WalkEnd::kFound:
            cost.zone = walk.triangle == session.triangle ? Zone::kLastTriangle : Zone::kPath;
            return {walk.triangle, true};
        case WalkEnd::kBlocked:
            cost.zone = Zone::kPath;
            return {walk.blocked_triangle, true, true, walk.triangle, walk.exit_edge};
        case WalkEnd::kLeftMesh:
        case WalkEnd::kStepLimit:
            break;
    }
    return FromIndex(terrain_, q, cost);
}

void NasLocator::FollowBatch(std::span<Session* const> sessions, std::span<const Vec2> points,
                             std::span<LocateResult> results) const {
    // Three passes over a chunk of entities, so that the memory reads of one entity's walk
    // overlap the others' work instead of stalling one after another: (1) test every entity's
    // own triangle from its session copy, and for those that left it, pick the exit edge from
    // the copy too and prefetch the neighbour across it; (2) with the neighbours' records in
    // cache, prefetch their one vertex the session does not hold; (3) walk on from there. The
    // same steps as Follow in the same order, so the answers are Follow's, bit for bit.
    const TriangleMesh& mesh = terrain_.mesh;
    if (mesh.has_blocked()) {
        Locator::FollowBatch(sessions, points, results);
        return;
    }
    constexpr size_t kChunk = 64;
    struct Pending {
        uint32_t index;
        TriangleId next;
        LatticePoint q;
        LocateCost cost;
    };
    Pending pending[kChunk];
    for (size_t base = 0; base < points.size(); base += kChunk) {
        const size_t end = std::min(points.size(), base + kChunk);
        size_t waiting = 0;
        for (size_t i = base; i < end; ++i) {
            Session& s = *sessions[i];
            LocateResult& r = results[i];
            LatticePoint q;
            if (!Admit(points[i], q, r)) continue;
            if (s.triangle == kNoTriangle) {
                r = Follow(s, points[i]);
                continue;
            }
            LocateCost cost;
            ++cost.triangle_tests;
            if (s.TriangleContains(q)) {
                cost.zone = Zone::kLastTriangle;
                r = Complete(s, points[i], q, {s.triangle, true}, cost);
                continue;
            }
            const int exit = LongJump(s.lattice, q)
                                 ? -1
                                 : ExitEdge(s.corner, s.neighbor, -1, s.lattice, q, cost);
            const TriangleId next = exit < 0 ? kNoTriangle : s.neighbor[exit];
            if (next == kNoTriangle) {  // a long jump or the border: Follow's own way
                r = Follow(s, points[i]);
                continue;
            }
            __builtin_prefetch(&mesh.triangle(next));
            pending[waiting++] = {static_cast<uint32_t>(i), next, q, cost};
        }
        for (size_t k = 0; k < waiting; ++k) {
            const auto& tri = mesh.triangle(pending[k].next);
            for (uint32_t v : tri) __builtin_prefetch(&mesh.vertex(v));
        }
        for (size_t k = 0; k < waiting; ++k) {
            Pending& w = pending[k];
            Session& s = *sessions[w.index];
            ++w.cost.walk_triangles;
            const int entry = mesh.EdgeTowards(w.next, s.triangle);
            const Found found = Walk(s, w.q, w.next, entry, w.cost);
            results[w.index] = Complete(s, points[w.index], w.q, found, w.cost);
        }
    }
}

std::unique_ptr<Locator> MakeCoreLocator(std::string_view name, const Terrain& terrain) {
    if (name == "brute") return std::make_unique<BruteForceLocator>(terrain);
    if (name == "grid-index") return std::make_unique<GridIndexLocator>(terrain);
    if (name == "nas-zones") return std::make_unique<NasZonesLocator>(terrain);
    if (name == "nas") return std::make_unique<NasLocator>(terrain);
    return nullptr;
}

std::vector<std::string> CoreLocatorNames() { return {"nas", "nas-zones", "grid-index", "brute"}; }

}  // namespace terrain
