// The grid layout of a raster terrain: the samples themselves, with no vertex, triangle or
// neighbour tables. Its triangles are TriangulateGrid's, found from the cell a point falls in.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "terrain/height_grid.h"
#include "terrain/huge_page_allocator.h"
#include "terrain/mesh.h"
#include "terrain/types.h"

namespace terrain {

// The samples sit on the lattice of the mesh that BuildMesh makes of TriangulateGrid(grid), so
// both layouts snap a position alike and a triangle has the same corners, in the same order,
// with the same heights: answers equal the mesh layout's bit for bit.
//
// Triangle ids come from cells: id = 2 * (r * (columns - 1) + c) + slot for cell (c, r), whose
// corners are a = (c, r), b = (c + 1, r), d = (c, r + 1), e = (c + 1, r + 1). Slot 0 is the
// triangle with edge a-b ((a, b, e), or (a, b, d) when the cell is split on b-d), slot 1 the one
// with edge d-e ((a, e, d) or (b, e, d)). An id whose triangle a void removed names none
// (Exists). Immutable after Build: any number of threads may query it.
class GridSurface {
  public:
    // A triangle as a session copies it: corners counter-clockwise, their heights, and the
    // triangle across each edge (corner i to corner i + 1), kNoTriangle at a border or a void.
    struct Triangle {
        LatticePoint corner[3];
        float z[3];
        TriangleId neighbor[3];
    };

    // What a grid layout is rebuilt from, bit for bit (what a pack stores): the rectangle of
    // samples that carry triangles, cut from the raster at (first_column, first_row), with the
    // raster's placement. Sample (c, r) of the cut stands at x0 + (first_column + c) * dx,
    // y0 + (first_row + r) * dy, computed as TriangulateGrid computes it.
    struct Tables {
        uint32_t columns = 0, rows = 0;
        uint32_t first_column = 0, first_row = 0;
        double x0 = 0, y0 = 0, dx = 1, dy = -1;
        std::vector<float> heights;  // row-major, NaN for nodata
        // Bit t % 64 of word t / 64: triangle t is blocked. Empty: none is; else one bit per
        // triangle id (of the cut), set only on triangles.
        std::vector<uint64_t> blocked;
    };

    // Throws std::invalid_argument when the grid makes no triangle, has more than 2^31 cells,
    // or is too fine for the lattice (two columns or rows snap to one lattice line).
    [[nodiscard]] static GridSurface Build(const HeightGrid& grid);
    // The same with TriangulateGrid(grid)'s triangles' attributes (one each, in its order, or
    // none): their blocked bits are kept, by grid id.
    [[nodiscard]] static GridSurface Build(const HeightGrid& grid,
                                           std::span<const TriangleAttributes> attributes);
    // The same from stored tables (which need not come from Build: they are checked alike, and
    // heights must be finite or NaN). Throws std::invalid_argument.
    [[nodiscard]] static GridSurface FromTables(Tables tables);
    [[nodiscard]] Tables tables() const;

    [[nodiscard]] uint32_t columns() const { return columns_; }
    [[nodiscard]] uint32_t rows() const { return rows_; }
    // Ids run from 0 to triangle_count() - 1; those a void removed are not triangles.
    // Its numbers, as the mesh layout of the same raster has them: vertices are the samples on a
    // triangle, bounds theirs; the mean edge averages a column step, a row step and a diagonal
    // (the mesh layout's figure, up to rounding).
    [[nodiscard]] const TerrainSummary& summary() const { return summary_; }
    [[nodiscard]] uint32_t triangle_count() const { return summary_.triangle_count; }
    [[nodiscard]] uint32_t surface_triangle_count() const {
        return summary_.surface_triangle_count;
    }
    [[nodiscard]] uint32_t vertex_count() const { return summary_.vertex_count; }
    [[nodiscard]] double mean_edge_length() const { return summary_.mean_edge_length; }
    [[nodiscard]] const LatticeFrame& frame() const { return summary_.frame; }
    [[nodiscard]] const Bounds& bounds() const { return summary_.bounds; }
    // No nodata sample: every cell holds both its triangles.
    [[nodiscard]] bool complete() const { return complete_; }

    [[nodiscard]] bool Exists(TriangleId t) const;
    [[nodiscard]] bool has_blocked() const { return summary_.has_blocked; }
    // t must be an id below triangle_count().
    [[nodiscard]] bool blocked(TriangleId t) const {
        return !blocked_.empty() && ((blocked_[t / 64] >> (t % 64)) & 1) != 0;
    }
    // t must exist.
    [[nodiscard]] Triangle Get(TriangleId t) const;
    // The triangle containing q under EdgeAdmits' tie-break (the footprint's border and the
    // edges along voids closed), or kNoTriangle; `out` is set to it (Get) when found. Adds the
    // triangles it tested to `tests`: one inside a cell of a complete grid (the side of the
    // cell's diagonal), else one or two, up to eight for a point on a cell corner.
    [[nodiscard]] TriangleId Find(LatticePoint q, uint32_t& tests, Triangle& out) const;

    // The bilinear interpolation of the four samples of the cell under q (OpenTopoData's and
    // GDAL's "bilinear"), or none beyond the samples or when one of the four is nodata. Not the
    // triangle surface: the heights' API is Find's; this serves users who ask for bilinear.
    [[nodiscard]] std::optional<double> Bilinear(LatticePoint q) const;

    // Starts loading the samples of the cell under q, so that a batch overlaps the cache misses
    // of its entities instead of waiting for each in turn. No effect beyond the grid.
    void Prefetch(LatticePoint q) const;

    // Bytes of the samples, the blocked bits and the lattice lines.
    [[nodiscard]] size_t MemoryBytes() const;

  private:
    // A corner of a cell: (column, row) offsets 0 or 1 from its cell's (c, r).
    struct Offset {
        uint8_t dc, dr;
    };

    // The cell (kc, kr) whose lines hold q, and q's keys on those lines; false beyond the grid.
    // Inline: every Find starts here.
    [[nodiscard]] [[gnu::always_inline]] bool CellUnder(LatticePoint q, int64_t& key_x,
                                                        int64_t& key_y, uint32_t& kc,
                                                        uint32_t& kr) const;
    [[nodiscard]] bool Valid(uint32_t c, uint32_t r) const;
    // Whether cell (c, r) is split on a-e (else on b-d).
    [[nodiscard]] bool SplitAE(uint32_t c, uint32_t r) const;
    // The corners of cell (c, r)'s triangle `slot` in the mesh's order; false when none.
    [[nodiscard]] bool Corners(uint32_t c, uint32_t r, uint32_t slot, Offset out[3]) const;
    [[nodiscard]] TriangleId Id(uint32_t c, uint32_t r, uint32_t slot) const {
        return 2 * (r * cells_x_ + c) + slot;
    }
    // The triangle across the edge u-v of cell (c, r)'s triangle `slot`, or kNoTriangle.
    [[nodiscard]] TriangleId Across(uint32_t c, uint32_t r, uint32_t slot, Offset u,
                                    Offset v) const;
    [[nodiscard]] TriangleId IfExists(int64_t c, int64_t r, uint32_t slot) const;
    [[nodiscard]] LatticePoint At(uint32_t c, uint32_t r) const {
        return {column_x_[c], row_y_[r]};
    }
    void Fill(uint32_t c, uint32_t r, uint32_t slot, Triangle& out) const;
    void FillComplete(uint32_t c, uint32_t r, uint32_t slot, Triangle& out) const;
    [[nodiscard]] bool Contains(uint32_t c, uint32_t r, uint32_t slot, const Offset corner[3],
                                LatticePoint q) const;

    uint32_t columns_ = 0, rows_ = 0, cells_x_ = 0;
    uint32_t first_column_ = 0, first_row_ = 0;
    double x0_ = 0, y0_ = 0, dx_ = 1, dy_ = -1;
    bool complete_ = true;
    bool ccw_ = true;  // (p, q, s) as listed; else (p, s, q), as TriangulateGrid turns them
    TerrainSummary summary_;
    std::vector<int32_t> column_x_, row_y_;  // lattice line of each column and row
    // The lines as increasing keys (the lattice value times the direction), for the search.
    std::vector<int32_t> column_key_, row_key_;
    int32_t column_sign_ = 1, row_sign_ = 1;
    double columns_per_unit_ = 0, rows_per_unit_ = 0;  // first guess of the search
    HugeVector<float> heights_;                        // row-major, NaN for nodata
    std::vector<uint64_t> blocked_;                    // Tables::blocked
};

}  // namespace terrain
