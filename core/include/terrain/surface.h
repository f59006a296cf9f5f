// The ground of a triangle: height, normal and slope by the plane through its three vertices.
#pragma once

#include "terrain/mesh.h"
#include "terrain/types.h"

namespace terrain {

// Height at world position p by the plane of triangle t (p need not lie in t: the plane is
// extended). Exactly the vertex height when p is a vertex of t. p must be within the lattice's
// range (the terrain's bounds).
[[nodiscard]] double HeightAt(const TriangleMesh& mesh, TriangleId t, Vec2 p);
// The same for p already snapped to the lattice.
[[nodiscard]] double HeightAt(const TriangleMesh& mesh, TriangleId t, LatticePoint q);
// The same from a triangle's corners and heights (what HeightAt computes, bit for bit).
[[nodiscard]] double PlaneHeight(const LatticePoint corner[3], const float z[3], LatticePoint q);

// Unit normal of triangle t, pointing up (z > 0). Assumes horizontal and vertical units agree
// (metres and metres); for a geographic CRS the loader converts first.
[[nodiscard]] Vec3 SurfaceNormal(const TriangleMesh& mesh, TriangleId t);

// The same from a triangle's corners and heights and the lattice's quantum (what SurfaceNormal
// computes, bit for bit): a session's copy of its triangle gives the normal without touching
// the mesh.
[[nodiscard]] Vec3 PlaneNormal(const LatticePoint corner[3], const float z[3], double quantum);

// Slope of triangle t: the angle between its plane and the horizontal, in radians [0, pi/2).
[[nodiscard]] double SlopeRadians(const TriangleMesh& mesh, TriangleId t);
// The slope of a plane with unit normal n, radians.
[[nodiscard]] double SlopeOfNormal(Vec3 n);

}  // namespace terrain
