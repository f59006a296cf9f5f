#include "terrain/locator.h"

#include <cmath>

#include "terrain/grid_surface.h"
#include "terrain/surface.h"
#include "terrain/walk.h"

namespace terrain {

const char* ToString(Zone zone) {
    switch (zone) {
        case Zone::kNone:
            return "none";
        case Zone::kLastTriangle:
            return "last";
        case Zone::kEdgeNeighbor:
            return "edge";
        case Zone::kVertexNeighbor:
            return "vertex";
        case Zone::kPath:
            return "path";
        case Zone::kIndex:
            return "index";
        case Zone::kScan:
            return "scan";
    }
    return "unknown";
}

const char* ToString(LocateStatus status) {
    switch (status) {
        case LocateStatus::kOk:
            return "ok";
        case LocateStatus::kOutside:
            return "outside";
        case LocateStatus::kBlocked:
            return "blocked";
        case LocateStatus::kInvalidPosition:
            return "invalid position";
    }
    return "unknown";
}

Terrain Terrain::Make(TriangleMesh mesh, double triangles_per_cell) {
    Terrain terrain{std::move(mesh), {}, nullptr};
    terrain.index = GridIndex::Build(terrain.mesh, triangles_per_cell);
    return terrain;
}

Terrain Terrain::FromGrid(std::shared_ptr<const GridSurface> grid) {
    return Terrain{{}, {}, std::move(grid)};
}

double Terrain::BytesPerTriangle() const {
    if (grid_only()) return double(grid->MemoryBytes()) / grid->surface_triangle_count();
    return double(mesh.MemoryBytes() + index.MemoryBytes()) / mesh.triangle_count();
}

const TerrainSummary& Terrain::summary() const {
    return grid_only() ? grid->summary() : mesh.tables().summary();
}

bool Terrain::IsTriangle(TriangleId t) const {
    if (grid_only()) return grid->Exists(t);
    // A padding triangle's corners are one vertex: it has no area, so nothing stands on it.
    if (t >= mesh.triangle_count()) return false;
    const auto& v = mesh.triangle(t);
    return v[0] != v[1] || v[1] != v[2];
}

Terrain::Corners Terrain::CornersOf(TriangleId t) const {
    Corners out;
    if (grid_only()) {
        const GridSurface::Triangle tri = grid->Get(t);
        for (int i = 0; i < 3; ++i) out.xy[i] = tri.corner[i], out.z[i] = tri.z[i];
        return out;
    }
    for (int i = 0; i < 3; ++i) {
        const MeshVertex& v = mesh.vertex(mesh.triangle(t)[static_cast<size_t>(i)]);
        out.xy[i] = v.xy, out.z[i] = v.z;
    }
    return out;
}

std::array<TriangleId, 3> Terrain::NeighborsOf(TriangleId t) const {
    if (grid_only()) {
        const GridSurface::Triangle tri = grid->Get(t);
        return {tri.neighbor[0], tri.neighbor[1], tri.neighbor[2]};
    }
    return mesh.neighbors(t);
}

namespace {

// Points the session at triangle t, standing at q: copies t's geometry into it.
void StandOn(const TriangleMesh& mesh, Session& session, TriangleId t, LatticePoint q) {
    session.lattice = q;
    if (session.triangle == t) return;
    session.triangle = t;
    const auto& tri = mesh.triangle(t);
    const auto& nb = mesh.neighbors(t);
    session.border_edges = 0;
    for (size_t i = 0; i < 3; ++i) {
        const MeshVertex& v = mesh.vertex(tri[i]);
        session.corner[i] = v.xy;
        session.z[i] = v.z;
        session.neighbor[i] = nb[i];
        if (nb[i] == kNoTriangle) session.border_edges |= static_cast<uint8_t>(1u << i);
    }
}

}  // namespace

bool Locator::Admit(Vec2 p, LatticePoint& q, LocateResult& result) const {
    return AdmitWithin(terrain_.mesh.bounds(), terrain_.mesh.frame(), p, q, result);
}

LocateResult Locator::Follow(Session& session, Vec2 p) const {
    LocateResult result;
    LatticePoint q;
    if (!Admit(p, q, result)) return result;
    LocateCost cost;
    const Found found = Find(session, q, cost);
    return Complete(session, p, q, found, cost);
}

void Locator::FollowBatch(std::span<Session* const> sessions, std::span<const Vec2> points,
                          std::span<LocateResult> results) const {
    for (size_t i = 0; i < points.size(); ++i) results[i] = Follow(*sessions[i], points[i]);
}

LocateResult Locator::Complete(Session& session, Vec2 p, LatticePoint q, Found found,
                               const LocateCost& cost) const {
    const TriangleMesh& mesh = terrain_.mesh;
    LocateResult result;
    result.position = p;
    result.height = NAN;
    result.cost = cost;
    // A walk stopped by a blocked triangle has not reached the target: one without ground
    // (beyond the border, in a hole) is OUTSIDE whatever lies on the way, as for a locator
    // that jumps there.
    if (found.blocked && found.path_checked &&
        terrain_.index.Find(mesh, q, result.cost) == kNoTriangle) {
        found = {};
    }
    if (found.triangle != kNoTriangle && !found.path_checked && mesh.has_blocked()) {
        if (session.triangle != kNoTriangle && found.triangle != session.triangle) {
            // A locator that jumped straight to the target: check the path it did not walk.
            LocateCost path_cost;
            const WalkOutcome walk = WalkToward(mesh, session.triangle, session.lattice, q, true,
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
        const Vec2 from = mesh.frame().ToWorld(session.lattice.x, session.lattice.y);
        result.position = found.exit_edge >= 0
                              ? PathExitPoint(mesh, found.last_allowed, found.exit_edge, from, p)
                              : from;
        const LatticePoint stop = mesh.frame().Snap(result.position);
        result.height = HeightAt(mesh, found.last_allowed, stop);
        StandOn(mesh, session, found.last_allowed, stop);
        return result;
    }
    if (found.triangle == kNoTriangle) {
        result.status = LocateStatus::kOutside;
        return result;
    }
    result.status = LocateStatus::kOk;
    result.triangle = found.triangle;
    // Still on the session's triangle: the height from its copy, bit for bit the same.
    result.height = found.triangle == session.triangle ? PlaneHeight(session.corner, session.z, q)
                                                       : HeightAt(mesh, found.triangle, q);
    StandOn(mesh, session, found.triangle, q);
    return result;
}

}  // namespace terrain
