// A uniform grid over the lattice whose cells list the triangles whose bounding box meets them.
// Internal: the global index and the builder's overlap check are built on it.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "terrain/mesh.h"

namespace terrain::detail {

struct BucketGrid {
    int64_t min_x = 0, min_y = 0;  // lattice position of cell (0, 0)'s lower-left corner
    int64_t cell = 1;              // cell side in lattice units
    uint32_t nx = 1, ny = 1;
    std::vector<uint32_t> offsets;  // nx * ny + 1
    std::vector<TriangleId> items;

    [[nodiscard]] uint32_t CellX(int64_t x) const {
        return static_cast<uint32_t>(std::clamp<int64_t>((x - min_x) / cell, 0, nx - 1));
    }
    [[nodiscard]] uint32_t CellY(int64_t y) const {
        return static_cast<uint32_t>(std::clamp<int64_t>((y - min_y) / cell, 0, ny - 1));
    }
    [[nodiscard]] uint32_t CellOf(LatticePoint p) const { return CellY(p.y) * nx + CellX(p.x); }

    // Cells sized for about `triangles_per_cell` triangles each.
    static BucketGrid Build(const TriangleMesh& mesh, double triangles_per_cell) {
        BucketGrid g;
        int64_t max_x = INT64_MIN, max_y = INT64_MIN;
        g.min_x = INT64_MAX;
        g.min_y = INT64_MAX;
        for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
            const LatticePoint p = mesh.vertex(v).xy;
            g.min_x = std::min<int64_t>(g.min_x, p.x);
            g.min_y = std::min<int64_t>(g.min_y, p.y);
            max_x = std::max<int64_t>(max_x, p.x);
            max_y = std::max<int64_t>(max_y, p.y);
        }
        const double w = double(max_x - g.min_x) + 1, h = double(max_y - g.min_y) + 1;
        const double cells = std::max(1.0, mesh.triangle_count() / triangles_per_cell);
        g.cell = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(std::sqrt(w * h / cells))));
        g.nx = static_cast<uint32_t>((max_x - g.min_x) / g.cell + 1);
        g.ny = static_cast<uint32_t>((max_y - g.min_y) / g.cell + 1);
        g.offsets.assign(size_t{g.nx} * g.ny + 1, 0);
        auto for_cells = [&](TriangleId t, auto&& fn) {
            const LatticePoint a = mesh.corner(t, 0), b = mesh.corner(t, 1), c = mesh.corner(t, 2);
            const uint32_t x0 = g.CellX(std::min({a.x, b.x, c.x})),
                           x1 = g.CellX(std::max({a.x, b.x, c.x}));
            const uint32_t y0 = g.CellY(std::min({a.y, b.y, c.y})),
                           y1 = g.CellY(std::max({a.y, b.y, c.y}));
            for (uint32_t y = y0; y <= y1; ++y)
                for (uint32_t x = x0; x <= x1; ++x) fn(y * g.nx + x);
        };
        for (TriangleId t = 0; t < mesh.triangle_count(); ++t)
            for_cells(t, [&](uint32_t c) { ++g.offsets[c + 1]; });
        for (size_t c = 1; c < g.offsets.size(); ++c) g.offsets[c] += g.offsets[c - 1];
        g.items.resize(g.offsets.back());
        std::vector<uint32_t> fill(g.offsets.begin(), g.offsets.end() - 1);
        for (TriangleId t = 0; t < mesh.triangle_count(); ++t)
            for_cells(t, [&](uint32_t c) { g.items[fill[c]++] = t; });
        return g;
    }
};

}  // namespace terrain::detail
