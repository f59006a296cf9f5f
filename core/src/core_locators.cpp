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
    // A long move goes straight to the index: testing the last triangle first would only add a
    // test (and a mispredicted branch) to what the index does anyway.
    if (LongJump(session.lattice, q)) return FromIndex(terrain_, q, cost);
    // Zone 1, on the session's copy of its triangle: most queries end here without reading the
    // mesh.
    ++cost.triangle_tests;
    if (session.TriangleContains(q)) {
        cost.zone = Zone::kLastTriangle;
        return {session.triangle, true};
    }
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

std::unique_ptr<Locator> MakeCoreLocator(std::string_view name, const Terrain& terrain) {
    if (name == "brute") return std::make_unique<BruteForceLocator>(terrain);
    if (name == "grid-index") return std::make_unique<GridIndexLocator>(terrain);
    if (name == "nas-zones") return std::make_unique<NasZonesLocator>(terrain);
    if (name == "nas") return std::make_unique<NasLocator>(terrain);
    return nullptr;
}

std::vector<std::string> CoreLocatorNames() { return {"nas", "nas-zones", "grid-index", "brute"}; }

}  // namespace terrain
