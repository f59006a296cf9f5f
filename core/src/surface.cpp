#include "terrain/surface.h"

#include <cmath>

namespace terrain {

double HeightAt(const TriangleMesh& mesh, TriangleId t, Vec2 p) {
    const auto& tri = mesh.triangle(t);
    const MeshVertex &v0 = mesh.vertex(tri[0]), &v1 = mesh.vertex(tri[1]), &v2 = mesh.vertex(tri[2]);
    // Barycentric weights of v1 and v2 from lattice differences to v0. p is snapped like the
    // vertices were, so a query at a vertex's source position gets that vertex's height
    // exactly (the raster's own value at a grid point), whichever corner of t it is: the
    // differences are exact integers and the weights come out exactly 0 or 1. Snapping moves p
    // by at most half a lattice unit, as it moved the vertices.
    const LatticePoint q = mesh.frame().Snap(p);
    const double dx1 = double(v1.xy.x) - v0.xy.x, dy1 = double(v1.xy.y) - v0.xy.y;
    const double dx2 = double(v2.xy.x) - v0.xy.x, dy2 = double(v2.xy.y) - v0.xy.y;
    const double px = double(q.x) - v0.xy.x, py = double(q.y) - v0.xy.y;
    const double det = dx1 * dy2 - dx2 * dy1;
    const double w1 = (px * dy2 - py * dx2) / det;
    const double w2 = (dx1 * py - dy1 * px) / det;
    const double z0 = v0.z;
    return z0 + w1 * (double(v1.z) - z0) + w2 * (double(v2.z) - z0);
}

Vec3 SurfaceNormal(const TriangleMesh& mesh, TriangleId t) {
    const auto& tri = mesh.triangle(t);
    const MeshVertex &v0 = mesh.vertex(tri[0]), &v1 = mesh.vertex(tri[1]), &v2 = mesh.vertex(tri[2]);
    const double q = mesh.frame().quantum;
    const double ax = (double(v1.xy.x) - v0.xy.x) * q, ay = (double(v1.xy.y) - v0.xy.y) * q;
    const double az = double(v1.z) - double(v0.z);
    const double bx = (double(v2.xy.x) - v0.xy.x) * q, by = (double(v2.xy.y) - v0.xy.y) * q;
    const double bz = double(v2.z) - double(v0.z);
    Vec3 n{ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx};  // z > 0: CCW in plan
    const double len = std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z);
    return {n.x / len, n.y / len, n.z / len};
}

double SlopeRadians(const TriangleMesh& mesh, TriangleId t) {
    const Vec3 n = SurfaceNormal(mesh, t);
    return std::atan2(std::hypot(n.x, n.y), n.z);
}

}  // namespace terrain
