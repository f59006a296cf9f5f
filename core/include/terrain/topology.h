// Walking the mesh's topology: the triangles around a vertex, found through the edge-neighbours
// (no stored vertex-neighbour lists: they would cost about 40 bytes per triangle).
#pragma once

#include <cstdint>

#include "terrain/mesh.h"

namespace terrain {

// The corner index (0..2) of vertex v in triangle t, or -1.
[[nodiscard]] inline int CornerOf(const TriangleMesh& mesh, TriangleId t, uint32_t v) {
    const auto& tri = mesh.triangle(t);
    return tri[0] == v ? 0 : tri[1] == v ? 1 : tri[2] == v ? 2 : -1;
}

// Whether triangles a and b have a corner vertex in common (a ray caster's answer on a shared
// edge or vertex is such a neighbour of the exact one).
[[nodiscard]] inline bool ShareVertex(const TriangleMesh& mesh, TriangleId a, TriangleId b) {
    for (uint32_t v : mesh.triangle(a))
        if (CornerOf(mesh, b, v) >= 0) return true;
    return false;
}

// Calls fn(triangle, corner) for every triangle of the fan around corner `k` of triangle `t`,
// `t` included, in counter-clockwise order. An open fan (a border vertex) starts at its most
// clockwise triangle; a closed one at `t`. Returns true if the fan is closed.
//
// In triangle t with the vertex at corner k, edge k leaves the vertex and edge (k+2)%3 enters
// it, so the counter-clockwise neighbour around the vertex is across edge (k+2)%3:
//
//        b = v[k+2]
//        |\    <- across edge (k+2)%3: the next triangle counter-clockwise
//        | \ .
//        |  \ .
//   v[k] +---+ a = v[k+1]
//          ^ across edge k: the next triangle clockwise
template <class Fn>
bool ForEachAroundVertex(const TriangleMesh& mesh, TriangleId t, int k, Fn&& fn) {
    const uint32_t v = mesh.triangle(t)[static_cast<size_t>(k)];
    const uint32_t cap = mesh.triangle_count();
    TriangleId start = t;
    int start_k = k;
    bool closed = false;
    for (uint32_t guard = 0; guard < cap; ++guard) {
        const TriangleId n = mesh.neighbors(start)[static_cast<size_t>(start_k)];
        if (n == kNoTriangle) break;
        start = n;
        start_k = CornerOf(mesh, n, v);
        if (n == t) {
            closed = true;
            break;
        }
    }
    TriangleId cur = start;
    int cur_k = start_k;
    for (uint32_t guard = 0; guard < cap; ++guard) {
        fn(cur, cur_k);
        const TriangleId n = mesh.neighbors(cur)[static_cast<size_t>((cur_k + 2) % 3)];
        if (n == kNoTriangle || n == start) break;
        cur = n;
        cur_k = CornerOf(mesh, n, v);
    }
    return closed;
}

}  // namespace terrain
