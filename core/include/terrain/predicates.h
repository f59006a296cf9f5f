// Exact geometric predicates on lattice points.
//
// Lattice coordinates lie in [-2^29, 2^29] (TriangleMesh::kLatticeLimit), so coordinate
// differences fit in 2^30, the products of the orientation determinant in 2^60 and their
// difference in 2^61: int64 arithmetic is exact, with no filter and no adaptive fallback.
#pragma once

#include <cstdint>

#include "terrain/types.h"

namespace terrain {

// Sign of the orientation of c against the directed line a->b: +1 if c is left of it
// (a, b, c counter-clockwise), -1 if right, 0 if collinear.
[[nodiscard]] inline int Orient(LatticePoint a, LatticePoint b, LatticePoint c) {
    const int64_t left = (int64_t{b.x} - a.x) * (int64_t{c.y} - a.y);
    const int64_t right = (int64_t{b.y} - a.y) * (int64_t{c.x} - a.x);
    return (left > right) - (left < right);
}

// Tie-break for a point exactly on the directed edge a->b of a counter-clockwise triangle (the
// triangle lies left of the edge). Exactly one of OwnsEdge(a, b) and OwnsEdge(b, a) holds, so a
// point on an edge shared by two triangles belongs to exactly one of them. The rule is the
// symbolic perturbation p + (eps, eps^2): a point on the edge counts as inside when the perturbed
// point is strictly left of the edge. Because it is one perturbation for every edge, a point on
// an interior vertex belongs to exactly one of the triangles around it, too.
[[nodiscard]] inline bool OwnsEdge(LatticePoint a, LatticePoint b) {
    return a.y > b.y || (a.y == b.y && a.x < b.x);
}

// Whether p is on the inner side of the directed edge a->b of a counter-clockwise triangle,
// under the tie-break above. Edges on the footprint's border (no neighbour) are closed, so that
// points on the border of the terrain get a height instead of "outside".
[[nodiscard]] inline bool EdgeAdmits(LatticePoint a, LatticePoint b, LatticePoint p, bool border) {
    const int o = Orient(a, b, p);
    return o > 0 || (o == 0 && (border || OwnsEdge(a, b)));
}

// Twice the signed area of (a, b, c), exact.
[[nodiscard]] inline int64_t DoubleArea(LatticePoint a, LatticePoint b, LatticePoint c) {
    return (int64_t{b.x} - a.x) * (int64_t{c.y} - a.y) -
           (int64_t{b.y} - a.y) * (int64_t{c.x} - a.x);
}

}  // namespace terrain
