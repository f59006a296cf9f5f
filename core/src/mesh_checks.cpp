#include "mesh_checks.h"

#include <algorithm>
#include <string>

#include "bucket_grid.h"
#include "terrain/predicates.h"
#include "terrain/topology.h"

namespace terrain::detail {
namespace {

std::string Where(const TriangleMesh& mesh, LatticePoint p) {
    const Vec2 w = mesh.frame().ToWorld(p.x, p.y);
    return "(" + std::to_string(w.x) + ", " + std::to_string(w.y) + ")";
}

// Whether direction u0, turned counter-clockwise by an infinitesimal angle, lies strictly inside
// the angle of triangle t at corner k.
bool SectorContains(const TriangleMesh& mesh, TriangleId t, int k, int64_t ux, int64_t uy) {
    const LatticePoint v = mesh.corner(t, k), a = mesh.corner(t, (k + 1) % 3),
                       b = mesh.corner(t, (k + 2) % 3);
    const int64_t ax = int64_t{a.x} - v.x, ay = int64_t{a.y} - v.y;
    const int64_t bx = int64_t{b.x} - v.x, by = int64_t{b.y} - v.y;
    const int64_t ca = ax * uy - ay * ux, da = ax * ux + ay * uy;
    const int64_t cb = bx * uy - by * ux, db = bx * ux + by * uy;
    const bool left_of_a = ca > 0 || (ca == 0 && da > 0);
    const bool right_of_b = cb < 0 || (cb == 0 && db < 0);
    return left_of_a && right_of_b;
}

// Whether border edges (a, b) and (c, d), which share no vertex, cross or overlap.
// Touching at a single point is allowed (two pieces of the footprint meeting at a point).
bool Cross(LatticePoint a, LatticePoint b, LatticePoint c, LatticePoint d) {
    const int o1 = Orient(a, b, c), o2 = Orient(a, b, d), o3 = Orient(c, d, a),
              o4 = Orient(c, d, b);
    if (o1 * o2 < 0 && o3 * o4 < 0) return true;
    if (o1 == 0 && o2 == 0) {  // collinear: overlap in more than a point?
        const bool horizontal = a.x == b.x;
        auto key = [&](LatticePoint p) { return horizontal ? p.y : p.x; };
        // The initializer-list overload returns values: the two-argument one would return
        // references to the temporaries key() makes.
        const auto [lo1, hi1] = std::minmax({key(a), key(b)});
        const auto [lo2, hi2] = std::minmax({key(c), key(d)});
        return std::max(lo1, lo2) < std::min(hi1, hi2);
    }
    return false;
}

}  // namespace

std::string BuildNeighbors(const std::vector<std::array<uint32_t, 3>>& triangles,
                           std::vector<std::array<TriangleId, 3>>& neighbors) {
    uint32_t vertex_count = 0;
    for (const auto& t : triangles)
        for (uint32_t v : t) vertex_count = std::max(vertex_count, v + 1);
    // corners[offsets[v] .. offsets[v+1]) = 3 * t + k for every corner k of t at vertex v
    std::vector<uint32_t> offsets(size_t{vertex_count} + 1, 0);
    for (const auto& t : triangles)
        for (uint32_t v : t) ++offsets[v + 1];
    for (size_t v = 1; v < offsets.size(); ++v) offsets[v] += offsets[v - 1];
    std::vector<uint32_t> corners(offsets.back());
    {
        std::vector<uint32_t> fill(offsets.begin(), offsets.end() - 1);
        for (uint32_t t = 0; t < triangles.size(); ++t)
            for (uint32_t k = 0; k < 3; ++k) corners[fill[triangles[t][k]]++] = 3 * t + k;
    }
    neighbors.assign(triangles.size(), {kNoTriangle, kNoTriangle, kNoTriangle});
    for (uint32_t t = 0; t < triangles.size(); ++t) {
        for (uint32_t k = 0; k < 3; ++k) {
            const uint32_t a = triangles[t][k], b = triangles[t][(k + 1) % 3];
            uint32_t same = 0, opposite = 0;
            TriangleId twin = kNoTriangle;
            for (uint32_t i = offsets[a]; i < offsets[a + 1]; ++i) {
                const uint32_t u = corners[i] / 3, j = corners[i] % 3;
                if (triangles[u][(j + 1) % 3] == b) ++same;  // u has edge a -> b too
            }
            for (uint32_t i = offsets[b]; i < offsets[b + 1]; ++i) {
                const uint32_t u = corners[i] / 3, j = corners[i] % 3;
                if (triangles[u][(j + 1) % 3] == a) {  // u has edge b -> a: the twin
                    ++opposite;
                    twin = u;
                }
            }
            if (same + opposite > 2) {
                return "non-manifold: the edge between vertices " + std::to_string(a) + " and " +
                       std::to_string(b) + " is shared by " + std::to_string(same + opposite) +
                       " triangles (at most 2 in a terrain), triangle " + std::to_string(t) +
                       " among them";
            }
            if (same > 1) {
                return "overlap: triangle " + std::to_string(t) +
                       " and another lie on the same side of their shared edge between vertices " +
                       std::to_string(a) + " and " + std::to_string(b);
            }
            neighbors[t][k] = twin;
        }
    }
    return "";
}

std::string CheckNoOverlap(const TriangleMesh& mesh, uint32_t& border_edges, uint32_t& components) {
    const uint32_t n = mesh.triangle_count();

    // 1. Every fan around a vertex winds at most once: the direction just counter-clockwise of
    // the fan's first edge lies in exactly one of its triangles.
    std::vector<uint8_t> seen(size_t{n} * 3, 0);
    for (TriangleId t = 0; t < n; ++t) {
        for (int k = 0; k < 3; ++k) {
            if (seen[3 * size_t{t} + static_cast<size_t>(k)]) continue;
            bool first = true;
            int64_t ux = 0, uy = 0;
            uint32_t covering = 0;
            ForEachAroundVertex(mesh, t, k, [&](TriangleId u, int j) {
                seen[3 * size_t{u} + static_cast<size_t>(j)] = 1;
                if (first) {
                    const LatticePoint v = mesh.corner(u, j), a = mesh.corner(u, (j + 1) % 3);
                    ux = int64_t{a.x} - v.x;
                    uy = int64_t{a.y} - v.y;
                    first = false;
                }
                covering += SectorContains(mesh, u, j, ux, uy) ? 1u : 0u;
            });
            if (covering != 1) {
                return "the triangles around the point " + Where(mesh, mesh.corner(t, k)) +
                       " wind around it " + std::to_string(covering) +
                       " times, so some of them overlap in plan view";
            }
        }
    }

    // 2. The border does not cross itself.
    struct Edge {
        LatticePoint a, b;
        uint32_t va, vb;
    };
    std::vector<Edge> border;
    for (TriangleId t = 0; t < n; ++t)
        for (int k = 0; k < 3; ++k)
            if (mesh.neighbors(t)[static_cast<size_t>(k)] == kNoTriangle)
                border.push_back({mesh.corner(t, k), mesh.corner(t, (k + 1) % 3),
                                  mesh.triangle(t)[static_cast<size_t>(k)],
                                  mesh.triangle(t)[static_cast<size_t>((k + 1) % 3)]});
    border_edges = static_cast<uint32_t>(border.size());
    if (!border.empty()) {
        int64_t min_x = INT64_MAX, min_y = INT64_MAX, max_x = INT64_MIN, max_y = INT64_MIN;
        for (const Edge& e : border) {
            min_x = std::min<int64_t>({min_x, e.a.x, e.b.x});
            max_x = std::max<int64_t>({max_x, e.a.x, e.b.x});
            min_y = std::min<int64_t>({min_y, e.a.y, e.b.y});
            max_y = std::max<int64_t>({max_y, e.a.y, e.b.y});
        }
        const auto side = static_cast<int64_t>(std::ceil(std::sqrt(double(border.size()))));
        const int64_t cell =
            std::max<int64_t>(1, (std::max(max_x - min_x, max_y - min_y) + 1) / side + 1);
        const auto gx = static_cast<uint32_t>((max_x - min_x) / cell + 1);
        const auto gy = static_cast<uint32_t>((max_y - min_y) / cell + 1);
        std::vector<std::vector<uint32_t>> cells(size_t{gx} * gy);
        for (uint32_t i = 0; i < border.size(); ++i) {
            const Edge& e = border[i];
            const auto x0 = static_cast<uint32_t>((std::min(e.a.x, e.b.x) - min_x) / cell);
            const auto x1 = static_cast<uint32_t>((std::max(e.a.x, e.b.x) - min_x) / cell);
            const auto y0 = static_cast<uint32_t>((std::min(e.a.y, e.b.y) - min_y) / cell);
            const auto y1 = static_cast<uint32_t>((std::max(e.a.y, e.b.y) - min_y) / cell);
            for (uint32_t y = y0; y <= y1; ++y)
                for (uint32_t x = x0; x <= x1; ++x) cells[size_t{y} * gx + x].push_back(i);
        }
        for (const auto& list : cells) {
            for (size_t i = 0; i < list.size(); ++i) {
                for (size_t j = i + 1; j < list.size(); ++j) {
                    const Edge &e = border[list[i]], &f = border[list[j]];
                    const bool share = e.va == f.va || e.va == f.vb || e.vb == f.va || e.vb == f.vb;
                    if (share) {
                        // Sharing a vertex, they overlap only if collinear and pointing the same
                        // way.
                        const LatticePoint s = (e.va == f.va || e.va == f.vb) ? e.a : e.b;
                        const LatticePoint p = s == e.a ? e.b : e.a, q = s == f.a ? f.b : f.a;
                        const int64_t dot = (int64_t{p.x} - s.x) * (int64_t{q.x} - s.x) +
                                            (int64_t{p.y} - s.y) * (int64_t{q.y} - s.y);
                        if (Orient(s, p, q) == 0 && dot > 0 && !(p == q)) {
                            return "the terrain's border folds back on itself at " + Where(mesh, s);
                        }
                        continue;
                    }
                    if (Cross(e.a, e.b, f.a, f.b)) {
                        return "the terrain's border crosses itself near " + Where(mesh, e.a) +
                               ", so triangles overlap in plan view";
                    }
                }
            }
        }
    }

    // 3. No piece of the mesh lies over another (their borders do not cross, so one would lie
    // wholly inside the other): a point inside each piece is covered by that piece alone.
    std::vector<uint32_t> piece(n, UINT32_MAX);
    std::vector<TriangleId> first_of_piece, stack;
    for (TriangleId t = 0; t < n; ++t) {
        if (piece[t] != UINT32_MAX) continue;
        const auto id = static_cast<uint32_t>(first_of_piece.size());
        first_of_piece.push_back(t);
        piece[t] = id;
        stack.push_back(t);
        while (!stack.empty()) {
            const TriangleId u = stack.back();
            stack.pop_back();
            for (TriangleId w : mesh.neighbors(u))
                if (w != kNoTriangle && piece[w] == UINT32_MAX) {
                    piece[w] = id;
                    stack.push_back(w);
                }
        }
    }
    components = static_cast<uint32_t>(first_of_piece.size());
    if (components > 1) {
        const BucketGrid grid = BucketGrid::Build(mesh, 4.0);
        for (uint32_t c = 0; c < components; ++c) {
            // The rounded centroid of the piece's first triangle with one strictly inside.
            for (TriangleId t = first_of_piece[c]; t < n; ++t) {
                if (piece[t] != c) continue;
                const LatticePoint a = mesh.corner(t, 0), b = mesh.corner(t, 1),
                                   d = mesh.corner(t, 2);
                const LatticePoint p{static_cast<int32_t>((int64_t{a.x} + b.x + d.x) / 3),
                                     static_cast<int32_t>((int64_t{a.y} + b.y + d.y) / 3)};
                if (Orient(a, b, p) <= 0 || Orient(b, d, p) <= 0 || Orient(d, a, p) <= 0) continue;
                const uint32_t cell = grid.CellOf(p);
                for (uint32_t i = grid.offsets[cell]; i < grid.offsets[cell + 1]; ++i) {
                    const TriangleId u = grid.items[i];
                    if (piece[u] == c) continue;
                    const LatticePoint e = mesh.corner(u, 0), f = mesh.corner(u, 1),
                                       g = mesh.corner(u, 2);
                    if (Orient(e, f, p) >= 0 && Orient(f, g, p) >= 0 && Orient(g, e, p) >= 0) {
                        return "two pieces of the mesh lie over each other at " + Where(mesh, p);
                    }
                }
                break;
            }
        }
    }
    return "";
}

}  // namespace terrain::detail
