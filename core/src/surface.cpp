#include "terrain/surface.h"

#include <cmath>

namespace terrain {

double HeightAt(const TriangleMesh& mesh, TriangleId t, Vec2 p) {
    return HeightAt(mesh, t, mesh.frame().Snap(p));
}

double HeightAt(const TriangleMesh& mesh, TriangleId t, LatticePoint q) {
    const auto& tri = mesh.triangle(t);
    const MeshVertex &v0 = mesh.vertex(tri[0]), &v1 = mesh.vertex(tri[1]),
                     &v2 = mesh.vertex(tri[2]);
    const LatticePoint corner[3] = {v0.xy, v1.xy, v2.xy};
    const float z[3] = {v0.z, v1.z, v2.z};
    return PlaneHeight(corner, z, q);
}

double PlaneHeight(const LatticePoint corner[3], const float z[3], LatticePoint q) {
    // Barycentric weights of corners 1 and 2 from lattice differences to corner 0. q is snapped
    // like the vertices were, so a query at a vertex's source position gets that vertex's
    // height exactly (the raster's own value at a grid point), whichever corner it is: the
    // differences are exact integers and the weights come out exactly 0 or 1. Snapping moves
    // a position by at most half a lattice unit, as it moved the vertices.
    const LatticePoint v0 = corner[0], v1 = corner[1], v2 = corner[2];
    const double dx1 = double(v1.x) - v0.x, dy1 = double(v1.y) - v0.y;
    const double dx2 = double(v2.x) - v0.x, dy2 = double(v2.y) - v0.y;
    const double px = double(q.x) - v0.x, py = double(q.y) - v0.y;
    const double det = dx1 * dy2 - dx2 * dy1;
    const double w1 = (px * dy2 - py * dx2) / det;
    const double w2 = (dx1 * py - dy1 * px) / det;
    const double z0 = z[0];
    return z0 + w1 * (double(z[1]) - z0) + w2 * (double(z[2]) - z0);
}

Vec3 SurfaceNormal(const TriangleMesh& mesh, TriangleId t) {
    const auto& tri = mesh.triangle(t);
    const MeshVertex &v0 = mesh.vertex(tri[0]), &v1 = mesh.vertex(tri[1]),
                     &v2 = mesh.vertex(tri[2]);
    const LatticePoint corner[3] = {v0.xy, v1.xy, v2.xy};
    const float z[3] = {v0.z, v1.z, v2.z};
    return PlaneNormal(corner, z, mesh.frame().quantum);
}

Vec3 PlaneNormal(const LatticePoint corner[3], const float z[3], double quantum) {
    const LatticePoint v0 = corner[0], v1 = corner[1], v2 = corner[2];
    const double q = quantum;
    const double ax = (double(v1.x) - v0.x) * q, ay = (double(v1.y) - v0.y) * q;
    const double az = double(z[1]) - double(z[0]);
    const double bx = (double(v2.x) - v0.x) * q, by = (double(v2.y) - v0.y) * q;
    const double bz = double(z[2]) - double(z[0]);
    Vec3 n{ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx};  // z > 0: CCW in plan
    const double len = std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z);
    return {n.x / len, n.y / len, n.z / len};
}

double SlopeRadians(const TriangleMesh& mesh, TriangleId t) {
    return SlopeOfNormal(SurfaceNormal(mesh, t));
}

double SlopeOfNormal(Vec3 n) { return std::atan2(std::hypot(n.x, n.y), n.z); }

}  // namespace terrain
