#include "terrain/locator.h"

#include <cmath>

#include "terrain/surface.h"
#include "terrain/walk.h"

namespace terrain {

const char* ToString(Zone zone) {
    switch (zone) {
        case Zone::kNone: return "none";
        case Zone::kLastTriangle: return "last";
        case Zone::kEdgeNeighbor: return "edge";
        case Zone::kVertexNeighbor: return "vertex";
        case Zone::kPath: return "path";
        case Zone::kIndex: return "index";
        case Zone::kScan: return "scan";
    }
    return "unknown";
}

const char* ToString(LocateStatus status) {
    switch (status) {
        case LocateStatus::kOk: return "ok";
        case LocateStatus::kOutside: return "outside";
        case LocateStatus::kBlocked: return "blocked";
        case LocateStatus::kInvalidPosition: return "invalid position";
    }
    return "unknown";
}

Terrain Terrain::Make(TriangleMesh mesh, double triangles_per_cell) {
    Terrain terrain{std::move(mesh), {}};
    terrain.index = GridIndex::Build(terrain.mesh, triangles_per_cell);
    return terrain;
}

double Terrain::BytesPerTriangle() const {
    return double(mesh.MemoryBytes() + index.MemoryBytes()) / mesh.triangle_count();
}

LocateResult Locator::Follow(Session& session, Vec2 p) const {
    const TriangleMesh& mesh = terrain_.mesh;
    LocateResult result;
    result.position = p;
    result.height = NAN;
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
        result.status = LocateStatus::kInvalidPosition;
        return result;
    }
    // Beyond the vertices' bounds (with half a lattice unit of slack for snapping): outside,
    // and never snapped, so any finite coordinate is safe.
    const Bounds& b = mesh.bounds();
    const double slack = mesh.frame().quantum;
    if (p.x < b.min_x - slack || p.x > b.max_x + slack || p.y < b.min_y - slack ||
        p.y > b.max_y + slack) {
        result.status = LocateStatus::kOutside;
        return result;
    }
    const LatticePoint q = mesh.frame().Snap(p);
    Found found = Find(session, q, result.cost);

    if (found.triangle != kNoTriangle && !found.path_checked && mesh.has_blocked()) {
        if (session.triangle != kNoTriangle && found.triangle != session.triangle) {
            // A locator that jumped straight to the target: check the path it did not walk.
            LocateCost path_cost;
            const WalkOutcome walk =
                WalkToward(mesh, session.triangle, mesh.frame().Snap(session.position), q, true,
                           mesh.triangle_count(), path_cost);
            result.cost.triangle_tests += path_cost.triangle_tests;
            result.cost.turn_tests += path_cost.turn_tests;
            if (walk.end == WalkEnd::kBlocked) {
                found.blocked = true;
                found.last_allowed = walk.triangle;
                found.exit_edge = walk.exit_edge;
            }
        }
        if (!found.blocked && mesh.blocked(found.triangle)) {
            found.blocked = true;
            found.last_allowed = session.triangle;
        }
    }

    if (found.blocked) {
        result.status = LocateStatus::kBlocked;
        result.triangle = found.last_allowed;
        if (found.last_allowed == kNoTriangle) return result;
        result.position = found.exit_edge >= 0
                              ? PathExitPoint(mesh, found.last_allowed, found.exit_edge,
                                              session.position, p)
                              : session.position;
        result.height = HeightAt(mesh, found.last_allowed, result.position);
        session.triangle = found.last_allowed;
        session.position = result.position;
        return result;
    }
    if (found.triangle == kNoTriangle) {
        result.status = LocateStatus::kOutside;
        return result;
    }
    result.status = LocateStatus::kOk;
    result.triangle = found.triangle;
    result.height = HeightAt(mesh, found.triangle, p);
    session.triangle = found.triangle;
    session.position = p;
    return result;
}

}  // namespace terrain
