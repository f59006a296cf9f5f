#include "terrain/walk.h"

#include <algorithm>
#include <cmath>

#include "terrain/predicates.h"

namespace terrain {

Vec2 PathExitPoint(const TriangleMesh& mesh, TriangleId t, int edge, Vec2 from, Vec2 to) {
    const LatticePoint corner[3] = {mesh.corner(t, 0), mesh.corner(t, 1), mesh.corner(t, 2)};
    return PathExitPoint(mesh.frame(), corner, edge, from, to);
}

Vec2 PathExitPoint(const LatticeFrame& f, const LatticePoint corner[3], int edge, Vec2 from,
                   Vec2 to) {
    const LatticePoint a = corner[edge], b = corner[(edge + 1) % 3];
    const double fx = f.ToLatticeX(from.x), fy = f.ToLatticeY(from.y);
    const double dx = f.ToLatticeX(to.x) - fx, dy = f.ToLatticeY(to.y) - fy;
    const double ex = double(b.x) - a.x, ey = double(b.y) - a.y;
    // from + s * d = a + u * e; s by Cramer's rule, clamped to the segment.
    const double den = dx * ey - dy * ex;
    double s = 0;
    if (den != 0) s = ((double(a.x) - fx) * ey - (double(a.y) - fy) * ex) / den;
    s = std::clamp(s, 0.0, 1.0);
    // Rounding may put the point a hair beyond the edge (inside the blocked triangle) or, near
    // a corner, beyond a neighbouring edge; step back along the path a lattice unit at a time
    // until the snapped point lies in the closed triangle t, which the session then stands on.
    const LatticePoint c = corner[(edge + 2) % 3];
    auto inside = [&](LatticePoint x) {
        return Orient(a, b, x) >= 0 && Orient(b, c, x) >= 0 && Orient(c, a, x) >= 0;
    };
    const double unit = 1 / std::max(1.0, std::hypot(dx, dy));
    for (int i = 0; i <= 16; ++i) {
        const Vec2 w = f.ToWorld(fx + s * dx, fy + s * dy);
        if (inside(f.Snap(w))) return w;
        s = std::max(0.0, s - unit);
    }
    // The path only grazes a corner of t: stand on t's centroid instead.
    return f.ToWorld((double(a.x) + b.x + c.x) / 3, (double(a.y) + b.y + c.y) / 3);
}

}  // namespace terrain
