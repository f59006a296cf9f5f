#include "terrain/grid_locator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "terrain/surface.h"

namespace terrain {

namespace {

const GridSurface& GridOf(const Terrain& terrain) {
    if (!terrain.grid) {
        throw std::invalid_argument(
            "nas-grid answers from a raster's grid layout, and this terrain has none (a TIN, or "
            "a mesh not triangulated from a grid)");
    }
    if (terrain.mesh.has_blocked()) {
        throw std::invalid_argument("nas-grid does not hold blocked triangles yet");
    }
    return *terrain.grid;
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

void NasGridLocator::FromCell(Session& session, LatticePoint q, LocateResult& result) const {
    LocateCost& cost = result.cost;
    ++cost.node_tests;
    cost.zone = Zone::kIndex;
    GridSurface::Triangle tri;
    const TriangleId t = grid_.Find(q, cost.triangle_tests, tri);
    if (t == kNoTriangle) {
        result.status = LocateStatus::kOutside;
        return;
    }
    session.triangle = t;
    session.lattice = q;
    session.border_edges = 0;
    for (int i = 0; i < 3; ++i) {
        session.corner[i] = tri.corner[i];
        session.z[i] = tri.z[i];
        session.neighbor[i] = tri.neighbor[i];
        if (tri.neighbor[i] == kNoTriangle) session.border_edges |= uint8_t(1u << i);
    }
    result.status = LocateStatus::kOk;
    result.triangle = t;
    result.height = PlaneHeight(session.corner, session.z, q);
}

LocateResult NasGridLocator::Follow(Session& session, Vec2 p) const {
    LocateResult result;
    LatticePoint q;
    if (AdmitWithin(grid_.bounds(), grid_.frame(), p, q, result) &&
        !OnSessionTriangle(session, q, result)) {
        FromCell(session, q, result);
    }
    return result;
}

void NasGridLocator::FollowBatch(std::span<Session* const> sessions, std::span<const Vec2> points,
                                 std::span<LocateResult> results) const {
    if (!prefetch_) {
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
