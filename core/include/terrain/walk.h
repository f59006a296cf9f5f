// The directed walk: from a triangle toward a point, across the edge the point lies beyond.
#pragma once

#include <cstdint>

#include "terrain/locate_cost.h"
#include "terrain/mesh.h"
#include "terrain/predicates.h"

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
// Inline: it is the hot path of every query, and most calls end in the first triangle.
[[nodiscard]] inline WalkOutcome WalkToward(const TriangleMesh& mesh, TriangleId start,
                                            LatticePoint from, LatticePoint to,
                                            bool stop_at_blocked, uint32_t max_steps,
                                            LocateCost& cost, int entry = -1);

// One step of the walk in a triangle with corners v (counter-clockwise) and neighbours nb: -1
// if `to` lies in it, else the edge by which the path from -> to leaves it. `entry` is the edge
// the walk came in by (its test is skipped: `to` lies on its inner side), or -1.
[[nodiscard]] inline int ExitEdge(const LatticePoint v[3], const TriangleId nb[3], int entry,
                                  LatticePoint from, LatticePoint to, LocateCost& cost) {
    int beyond[2];
    int count = 0;
    for (int i = 0; i < 3; ++i) {
        if (i == entry) continue;
        if (!EdgeAdmits(v[i], v[(i + 1) % 3], to, nb[i] == kNoTriangle)) beyond[count++] = i;
    }
    if (count == 0) return -1;
    if (count == 1) return beyond[0];
    // The two edges share one vertex: edge `first` ends at it and edge `second` starts there.
    // The path passes that vertex on one side, which picks the edge it crosses.
    const bool consecutive = (beyond[0] + 1) % 3 == beyond[1];
    const int first = consecutive ? beyond[0] : beyond[1];
    const int second = consecutive ? beyond[1] : beyond[0];
    const LatticePoint apex = v[(first + 1) % 3];
    ++cost.turn_tests;
    const int side = Orient(from, to, apex);
    const int exit = side > 0 ? first : second;
    // Exactly through the vertex: either edge is on the path; prefer one with a neighbour.
    return side == 0 && nb[exit] == kNoTriangle ? first : exit;
}

// Where the path from -> to leaves triangle t across edge `edge`, in world coordinates: the
// last point of the path that, snapped, lies in t (the closed triangle), so that a session can
// stand there. Falls back to t's centroid when the path only grazes t.
[[nodiscard]] Vec2 PathExitPoint(const TriangleMesh& mesh, TriangleId t, int edge, Vec2 from,
                                 Vec2 to);
// The same for a triangle given by its corners (counter-clockwise) on the lattice `frame`.
[[nodiscard]] Vec2 PathExitPoint(const LatticeFrame& frame, const LatticePoint corner[3], int edge,
                                 Vec2 from, Vec2 to);

inline WalkOutcome WalkToward(const TriangleMesh& mesh, TriangleId start, LatticePoint from,
                              LatticePoint to, bool stop_at_blocked, uint32_t max_steps,
                              LocateCost& cost, int entry) {
    TriangleId t = start;
    for (uint32_t step = 0;; ++step) {
        ++cost.triangle_tests;
        const auto& tri = mesh.triangle(t);
        const auto& nb = mesh.neighbors(t);
        const LatticePoint v[3] = {mesh.vertex(tri[0]).xy, mesh.vertex(tri[1]).xy,
                                   mesh.vertex(tri[2]).xy};
        const int exit = ExitEdge(v, nb.data(), entry, from, to, cost);
        if (exit < 0) return {WalkEnd::kFound, t, kNoTriangle, -1};
        const TriangleId next = nb[static_cast<size_t>(exit)];
        if (next == kNoTriangle) return {WalkEnd::kLeftMesh, t, kNoTriangle, exit};
        if (stop_at_blocked && mesh.blocked(next)) return {WalkEnd::kBlocked, t, next, exit};
        if (step >= max_steps) return {WalkEnd::kStepLimit, t, kNoTriangle, -1};
        entry = mesh.EdgeTowards(next, t);
        t = next;
        ++cost.walk_triangles;
    }
}

}  // namespace terrain
