#include "terrain/core_locators.h"

#include <algorithm>

#include "terrain/grid_locator.h"
#include "terrain/surface.h"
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

NasLocator::NasLocator(const Terrain& terrain, NasOptions options)
    : Locator(terrain),
      batch_prefetch_(options.batch_prefetch_above_bytes >= 0 &&
                      double(terrain.mesh.MemoryBytes()) > options.batch_prefetch_above_bytes) {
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
    return StepOff(session, q, ExitFromSession(session, q, cost), cost);
}

int NasLocator::ExitFromSession(const Session& session, LatticePoint q, LocateCost& cost) const {
    // The walk's first step, on the session's copy (the test just made counts as its test).
    return ExitEdge(session.corner, session.neighbor, -1, session.lattice, q, cost);
}

Locator::Found NasLocator::StepOff(const Session& session, LatticePoint q, int exit,
                                   LocateCost& cost) const {
    const TriangleMesh& mesh = terrain_.mesh;
    if (exit < 0) {  // the copy's edges are the mesh's: TriangleContains said no
        cost.zone = Zone::kLastTriangle;
        return {session.triangle, true};
    }
    const TriangleId next = session.neighbor[exit];
    if (next == kNoTriangle) return FromIndex(terrain_, q, cost);  // the path leaves the mesh
    cost.zone = Zone::kPath;
    if (mesh.has_blocked() && mesh.blocked(next)) {
        return {next, true, true, session.triangle, exit};
    }
    ++cost.walk_triangles;
    return Walk(session, q, next, mesh.EdgeTowards(next, session.triangle), cost);
}

void NasLocator::FollowBatch(std::span<Session* const> sessions, std::span<const Vec2> points,
                             std::span<LocateResult> results) const {
    // Three passes over each chunk of entities, so that their cache misses overlap instead of
    // following one another: answer those still on their triangle (no mesh read) and start
    // loading the triangle the others step into; then start loading its corners; then walk.
    if (!batch_prefetch_) {
        Locator::FollowBatch(sessions, points, results);
        return;
    }
    const TriangleMesh& mesh = terrain_.mesh;
    constexpr size_t kChunk = 64;
    struct Pending {
        uint32_t index;
        int exit;  // the edge the walk leaves the session's triangle by; -2: the grid index
        LatticePoint q;
        LocateCost cost;
    };
    Pending pending[kChunk];
    for (size_t begin = 0; begin < points.size(); begin += kChunk) {
        const size_t end = std::min(points.size(), begin + kChunk);
        size_t count = 0;
        for (size_t i = begin; i < end; ++i) {
            Session& session = *sessions[i];
            LatticePoint q;
            if (!Admit(points[i], q, results[i])) continue;
            if (session.triangle == kNoTriangle || LongJump(session.lattice, q)) {
                pending[count++] = {static_cast<uint32_t>(i), -2, q, {}};
                continue;
            }
            LocateCost cost;
            ++cost.triangle_tests;
            if (session.TriangleContains(q)) {
                // What Complete does for a query on the session's triangle, inline.
                cost.zone = Zone::kLastTriangle;
                LocateResult& r = results[i];
                r.status = LocateStatus::kOk;
                r.triangle = session.triangle;
                r.position = points[i];
                r.height = PlaneHeight(session.corner, session.z, q);
                r.cost = cost;
                session.lattice = q;
                continue;
            }
            const int exit = ExitFromSession(session, q, cost);
            if (exit >= 0 && session.neighbor[exit] != kNoTriangle) {
                __builtin_prefetch(&mesh.record(session.neighbor[exit]));
            }
            pending[count++] = {static_cast<uint32_t>(i), exit, q, cost};
        }
        for (size_t k = 0; k < count; ++k) {
            const Pending& p = pending[k];
            if (p.exit < 0) continue;
            const TriangleId next = sessions[p.index]->neighbor[p.exit];
            if (next == kNoTriangle) continue;
            for (const uint32_t v : mesh.triangle(next)) __builtin_prefetch(&mesh.vertex(v));
        }
        for (size_t k = 0; k < count; ++k) {
            Pending& p = pending[k];
            Session& session = *sessions[p.index];
            const Found found = p.exit == -2 ? FromIndex(terrain_, p.q, p.cost)
                                             : StepOff(session, p.q, p.exit, p.cost);
            results[p.index] = Complete(session, points[p.index], p.q, found, p.cost);
        }
    }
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
    if (name == "nas-grid") return std::make_unique<NasGridLocator>(terrain);
    return nullptr;
}

std::vector<std::string> CoreLocatorNames() { return {"nas", "nas-zones", "grid-index", "brute"}; }

}  // namespace terrain
