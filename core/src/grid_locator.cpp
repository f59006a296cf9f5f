#include "terrain/grid_locator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "terrain/surface.h"
#include "terrain/walk.h"

namespace terrain {

namespace {

const GridSurface& GridOf(const Terrain& terrain) {
    if (!terrain.grid) {
        throw std::invalid_argument(
            "nas-grid answers from a raster's grid layout, and this terrain has none (a TIN, or "
            "a mesh not triangulated from a grid)");
    }
    if (terrain.mesh.has_blocked() && !terrain.grid->has_blocked()) {
        throw std::invalid_argument(
            "this terrain's mesh has blocked triangles and its grid layout has none");
    }
    return *terrain.grid;
}

// Points the session at triangle t, standing at q.
void StandOn(Session& session, TriangleId t, const GridSurface::Triangle& tri, LatticePoint q) {
    session.triangle = t;
    session.lattice = q;
    session.border_edges = 0;
    for (int i = 0; i < 3; ++i) {
        session.corner[i] = tri.corner[i];
        session.z[i] = tri.z[i];
        session.neighbor[i] = tri.neighbor[i];
        if (tri.neighbor[i] == kNoTriangle) session.border_edges |= uint8_t(1u << i);
    }
}

struct GridWalk {
    WalkEnd end = WalkEnd::kFound;
    TriangleId triangle = kNoTriangle;  // where it stopped
    int exit_edge = -1;                 // kLeftMesh and kBlocked: the edge it leaves by
};

// WalkToward (walk.h) with stop_at_blocked on the grid layout: the same triangles in the same
// order, since a grid triangle has its mesh triangle's corners in the same order.
GridWalk WalkCells(const GridSurface& grid, TriangleId start, LatticePoint from, LatticePoint to,
                   LocateCost& cost) {
    TriangleId t = start;
    GridSurface::Triangle tri = grid.Get(t);
    int entry = -1;
    for (uint32_t step = 0; step <= grid.triangle_count(); ++step) {
        ++cost.triangle_tests;
        const int exit = ExitEdge(tri.corner, tri.neighbor, entry, from, to, cost);
        if (exit < 0) return {WalkEnd::kFound, t, -1};
        const TriangleId next = tri.neighbor[exit];
        if (next == kNoTriangle) return {WalkEnd::kLeftMesh, t, exit};
        if (grid.blocked(next)) return {WalkEnd::kBlocked, t, exit};
        const GridSurface::Triangle n = grid.Get(next);
        entry = n.neighbor[0] == t ? 0 : n.neighbor[1] == t ? 1 : 2;
        t = next;
        tri = n;
        ++cost.walk_triangles;
    }
    return {WalkEnd::kStepLimit, t, -1};
}

}  // namespace

NasGridLocator::NasGridLocator(const Terrain& terrain, NasGridOptions options)
    : Locator(terrain),
      grid_(GridOf(terrain)),
      prefetch_(options.prefetch_above_bytes >= 0 &&
                double(grid_.MemoryBytes()) > options.prefetch_above_bytes) {}

bool NasGridLocator::OnSessionTriangle(Session& session, LatticePoint q,
                                       LocateResult& result) const {
    if (session.triangle == kNoTriangle) return false;
    ++result.cost.triangle_tests;
    if (!session.TriangleContains(q)) return false;
    result.cost.zone = Zone::kLastTriangle;
    AnswerOnSessionTriangle(session, result.position, q, result);
    return true;
}

TriangleId NasGridLocator::CellTriangle(LatticePoint q, GridSurface::Triangle& tri,
                                        LocateResult& result) const {
    LocateCost& cost = result.cost;
    ++cost.node_tests;
    cost.zone = Zone::kIndex;
    const TriangleId t = grid_.Find(q, cost.triangle_tests, tri);
    if (t == kNoTriangle) result.status = LocateStatus::kOutside;
    return t;
}

void NasGridLocator::StandAndAnswer(Session& session, TriangleId t,
                                    const GridSurface::Triangle& tri, LatticePoint q,
                                    LocateResult& result) {
    StandOn(session, t, tri, q);
    result.status = LocateStatus::kOk;
    result.triangle = t;
    result.height = PlaneHeight(session.corner, session.z, q);
}

void NasGridLocator::FromCell(Session& session, LatticePoint q, LocateResult& result) const {
    GridSurface::Triangle tri;
    const TriangleId t = CellTriangle(q, tri, result);
    if (t != kNoTriangle) StandAndAnswer(session, t, tri, q, result);
}

void NasGridLocator::FromCellChecked(Session& session, Vec2 p, LatticePoint q,
                                     LocateResult& result) const {
    GridSurface::Triangle tri;
    const TriangleId t = CellTriangle(q, tri, result);
    if (t == kNoTriangle) return;
    // Locator::Complete's rule: the path from the session's position must not enter a blocked
    // triangle, nor may the target be one.
    TriangleId last_allowed = kNoTriangle;
    int exit_edge = -1;
    bool blocked = false;
    if (session.triangle != kNoTriangle && t != session.triangle) {
        const GridWalk walk = WalkCells(grid_, session.triangle, session.lattice, q, result.cost);
        if (walk.end == WalkEnd::kBlocked) {
            blocked = true;
            last_allowed = walk.triangle;
            exit_edge = walk.exit_edge;
        }
    }
    if (!blocked && grid_.blocked(t)) {
        blocked = true;
        last_allowed = session.triangle;
    }
    if (!blocked) {
        StandAndAnswer(session, t, tri, q, result);
        return;
    }
    result.status = LocateStatus::kBlocked;
    result.triangle = last_allowed;
    if (last_allowed == kNoTriangle) return;
    const LatticeFrame& frame = grid_.frame();
    const GridSurface::Triangle stop_on = grid_.Get(last_allowed);
    const Vec2 from = frame.ToWorld(session.lattice.x, session.lattice.y);
    result.position =
        exit_edge >= 0 ? PathExitPoint(frame, stop_on.corner, exit_edge, from, p) : from;
    const LatticePoint stop = frame.Snap(result.position);
    result.height = PlaneHeight(stop_on.corner, stop_on.z, stop);
    StandOn(session, last_allowed, stop_on, stop);
}

LocateResult NasGridLocator::Follow(Session& session, Vec2 p) const {
    LocateResult result;
    LatticePoint q;
    if (AdmitWithin(grid_.bounds(), grid_.frame(), p, q, result) &&
        !OnSessionTriangle(session, q, result)) {
        if (grid_.has_blocked()) {
            FromCellChecked(session, p, q, result);
        } else {
            FromCell(session, q, result);
        }
    }
    return result;
}

void NasGridLocator::FollowBatch(std::span<Session* const> sessions, std::span<const Vec2> points,
                                 std::span<LocateResult> results) const {
    if (!prefetch_ || grid_.has_blocked()) {
        for (size_t i = 0; i < points.size(); ++i) {
            results[i] = NasGridLocator::Follow(*sessions[i], points[i]);
        }
        return;
    }
    // The entities still on their triangle are answered at once; the others' cells are loaded
    // for all of them before any is answered, so that their cache misses overlap.
    constexpr size_t kChunk = 64;  // 128 cache lines in flight at most: they stay in L1 and L2
    LatticePoint pending_q[kChunk];
    uint32_t pending[kChunk];
    for (size_t begin = 0; begin < points.size(); begin += kChunk) {
        const size_t end = std::min(points.size(), begin + kChunk);
        size_t count = 0;
        for (size_t i = begin; i < end; ++i) {
            LocateResult& result = results[i];
            result = {};
            LatticePoint q;
            if (!AdmitWithin(grid_.bounds(), grid_.frame(), points[i], q, result) ||
                OnSessionTriangle(*sessions[i], q, result)) {
                continue;
            }
            grid_.Prefetch(q);
            pending_q[count] = q;
            pending[count++] = static_cast<uint32_t>(i);
        }
        for (size_t k = 0; k < count; ++k) {
            FromCell(*sessions[pending[k]], pending_q[k], results[pending[k]]);
        }
    }
}

Locator::Found NasGridLocator::Find(const Session&, LatticePoint, LocateCost&) const { return {}; }

}  // namespace terrain
