// The directed walk: from a triangle toward a point, across the edge the point lies beyond.
#pragma once

#include <cstdint>

#include "terrain/locate_cost.h"
#include "terrain/mesh.h"

namespace terrain {

enum class WalkEnd : uint8_t {
    kFound,      // `triangle` contains the target
    kLeftMesh,   // the path leaves the footprint across border edge `exit_edge` of `triangle`
    kBlocked,    // the next triangle on the path, `blocked_triangle`, is blocked
    kStepLimit,  // gave up after `max_steps` triangles (the caller falls back to the index)
};

struct WalkOutcome {
    WalkEnd end = WalkEnd::kFound;
    TriangleId triangle = kNoTriangle;  // where the walk stopped: always a triangle it tested
    TriangleId blocked_triangle = kNoTriangle;
    int exit_edge = -1;  // for kLeftMesh and kBlocked: the edge of `triangle` the path leaves by
};

// Walks the straight path from `from` (in or on triangle `start`) to `to` through the
// edge-neighbours, one point-in-triangle test per triangle entered: in each triangle it tests
// only the edges it did not come in by; when `to` lies beyond one of them, the path leaves by
// that one; when beyond both, one orientation test of their shared vertex against the path
// picks the edge the path really crosses. So the walk visits exactly the triangles the segment
// passes through and never skips one, which is what makes the blocked check sound.
//
// [Limit: max_steps] triangles entered; kStepLimit when exceeded. A straight walk on a valid
// mesh ends within the number of triangles the segment crosses, so the limit only bounds work.
[[nodiscard]] WalkOutcome WalkToward(const TriangleMesh& mesh, TriangleId start, LatticePoint from,
                                     LatticePoint to, bool stop_at_blocked, uint32_t max_steps,
                                     LocateCost& cost);

// Where the path from -> to leaves triangle t across edge `edge`, in world coordinates: the
// last point of the path that, snapped, lies in t (the closed triangle), so that a session can
// stand there. Falls back to t's centroid when the path only grazes t.
[[nodiscard]] Vec2 PathExitPoint(const TriangleMesh& mesh, TriangleId t, int edge, Vec2 from,
                                 Vec2 to);

}  // namespace terrain
