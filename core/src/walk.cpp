#include "terrain/walk.h"

#include <algorithm>
#include <cmath>

#include "terrain/predicates.h"

namespace terrain {

WalkOutcome WalkToward(const TriangleMesh& mesh, TriangleId start, LatticePoint from,
                       LatticePoint to, bool stop_at_blocked, uint32_t max_steps,
                       LocateCost& cost) {
    TriangleId t = start;
    int entry = -1;  // the edge of t the walk came in by: `to` is known to lie on its inner side
    for (uint32_t step = 0;; ++step) {
        ++cost.triangle_tests;
        const auto& tri = mesh.triangle(t);
        const auto& nb = mesh.neighbors(t);
        const LatticePoint v[3] = {mesh.vertex(tri[0]).xy, mesh.vertex(tri[1]).xy,
                                   mesh.vertex(tri[2]).xy};
        int beyond[2];
        int count = 0;
        for (int i = 0; i < 3; ++i) {
            if (i == entry) continue;
            if (!EdgeAdmits(v[i], v[(i + 1) % 3], to, nb[static_cast<size_t>(i)] == kNoTriangle))
                beyond[count++] = i;
        }
        if (count == 0) return {WalkEnd::kFound, t, kNoTriangle, -1};
        int exit = beyond[0];
        if (count == 2) {
            // The two edges share one vertex: edge `first` ends at it and edge `second` starts
            // there. The path passes that vertex on one side, which picks the edge it crosses.
            const bool consecutive = (beyond[0] + 1) % 3 == beyond[1];
            const int first = consecutive ? beyond[0] : beyond[1];
            const int second = consecutive ? beyond[1] : beyond[0];
            const LatticePoint apex = v[(first + 1) % 3];
            ++cost.turn_tests;
            const int side = Orient(from, to, apex);
            exit = side > 0 ? first : second;
            // Exactly through the vertex: either edge is on the path; prefer one with a neighbour.
            if (side == 0 && nb[static_cast<size_t>(exit)] == kNoTriangle) exit = first;
        }
        const TriangleId next = nb[static_cast<size_t>(exit)];
        if (next == kNoTriangle) return {WalkEnd::kLeftMesh, t, kNoTriangle, exit};
        if (stop_at_blocked && mesh.blocked(next)) return {WalkEnd::kBlocked, t, next, exit};
        if (step >= max_steps) return {WalkEnd::kStepLimit, t, kNoTriangle, -1};
        entry = mesh.EdgeTowards(next, t);
        t = next;
        ++cost.walk_triangles;
    }
}

Vec2 PathExitPoint(const TriangleMesh& mesh, TriangleId t, int edge, Vec2 from, Vec2 to) {
    const LatticeFrame& f = mesh.frame();
    const LatticePoint a = mesh.corner(t, edge), b = mesh.corner(t, (edge + 1) % 3);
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
    const LatticePoint c = mesh.corner(t, (edge + 2) % 3);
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
