// GridIndex: the global index for an entity's first query and for paths that leave the footprint.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "terrain/locate_cost.h"
#include "terrain/mesh.h"

namespace terrain {

// A uniform grid over the footprint, about `triangles_per_cell` triangles to a cell. A cell that
// no border edge touches lies wholly inside the footprint or wholly outside it, so it stores one
// seed triangle (the one holding its centre) or "empty": a query there walks from the centre,
// and the walk stays inside the cell, so it cannot meet the border. Only cells that a border
// edge touches keep the list of triangles whose bounding box meets them. That keeps the index at
// about 4 / triangles_per_cell bytes per triangle on terrains with simple borders.
// The index's tables, for storing it in a pack and loading it back.
struct GridIndexTables {
    int64_t min_x = 0, min_y = 0, cell = 1;
    uint32_t nx = 0, ny = 0;
    std::vector<uint32_t> cells;
    std::vector<uint32_t> border_offsets;
    std::vector<TriangleId> border_items;
};

class GridIndex {
  public:
    GridIndex() = default;
    [[nodiscard]] static GridIndex Build(const TriangleMesh& mesh, double triangles_per_cell = 4);
    // From stored tables, or "" and an empty index with the reason why they are not an index for
    // a mesh of `triangle_count` triangle ids.
    [[nodiscard]] static GridIndex FromTables(GridIndexTables tables, uint32_t triangle_count,
                                              std::string& error);
    [[nodiscard]] GridIndexTables Tables() const;

    // The triangle that contains lattice point q (by TriangleMesh::Contains), or kNoTriangle.
    [[nodiscard]] TriangleId Find(const TriangleMesh& mesh, LatticePoint q, LocateCost& cost) const;

    // Find in steps, for a caller that interleaves many queries' memory reads: Prefetch starts
    // loading q's cell; Begin reads it and says where the walk starts (or, when `walk` is false,
    // gives the answer itself); the caller walks WalkToward(mesh, triangle, from, q, false,
    // mesh.triangle_count(), cost) and, if that does not find q, asks AfterWalk. The same
    // answer and cost as Find.
    struct Start {
        TriangleId triangle = kNoTriangle;
        LatticePoint from;
        bool walk = false;
    };
    void Prefetch(LatticePoint q) const;
    [[nodiscard]] Start Begin(const TriangleMesh& mesh, LatticePoint q, LocateCost& cost) const;
    [[nodiscard]] static TriangleId AfterWalk(const TriangleMesh& mesh, LatticePoint q,
                                              LocateCost& cost);

    [[nodiscard]] size_t MemoryBytes() const;
    [[nodiscard]] uint32_t cell_count() const { return nx_ * ny_; }
    [[nodiscard]] uint32_t border_cell_count() const {
        return static_cast<uint32_t>(border_offsets_.empty() ? 0 : border_offsets_.size() - 1);
    }

  private:
    static constexpr uint32_t kBorderBit = 0x80000000u;
    static constexpr uint32_t kEmpty = 0x7fffffffu;

    [[nodiscard]] LatticePoint CellCentre(uint32_t cx, uint32_t cy) const;
    [[nodiscard]] size_t CellIndex(LatticePoint q) const;

    int64_t min_x_ = 0, min_y_ = 0, cell_ = 1;
    double inverse_cell_ = 1;
    uint32_t nx_ = 0, ny_ = 0;
    HugeVector<uint32_t> cells_;  // seed triangle, kEmpty, or kBorderBit | border list index
    std::vector<uint32_t> border_offsets_;
    std::vector<TriangleId> border_items_;
};

}  // namespace terrain
