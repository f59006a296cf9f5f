// Quadtree: QOTA's search structure (Barrus and Waters, "QOTA: a fast, multi-purpose algorithm
// for terrain following in virtual environments", VRML '97), the paper's global baseline.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "terrain/locate_cost.h"
#include "terrain/mesh.h"
#include "terrain/types.h"

namespace terrain {

struct QuadtreeOptions {
    uint32_t max_leaf_triangles = 8;  // a node holding more than this many is split...
    uint32_t max_depth = 20;          // ...unless it is this deep already (the root is depth 0)
};

// A region quadtree over the mesh's lattice bounds (a square of a power-of-two side, so that
// every split is exact in integers). Each leaf lists, in ascending id, the triangles whose
// bounding box meets it; a query descends from the root to the one leaf holding the point and
// tests that leaf's triangles. Cells are half-open ([x0, x0 + side) on each axis), triangle
// boxes closed, so a triangle that contains a point is always listed in the point's leaf.
//
// Stored flat: 8 bytes per node (children are 4 consecutive nodes) and 4 bytes per leaf entry.
// Immutable after Build, so any number of threads may query it.
class Quadtree {
  public:
    Quadtree() = default;
    [[nodiscard]] static Quadtree Build(const TriangleMesh& mesh, QuadtreeOptions options = {});

    // The triangle that contains lattice point q (by TriangleMesh::Contains), or kNoTriangle.
    // Adds every node visited, root to leaf, to cost.node_tests and every triangle tested to
    // cost.triangle_tests. `mesh` must be the one the tree was built for.
    [[nodiscard]] TriangleId Find(const TriangleMesh& mesh, LatticePoint q, LocateCost& cost) const;

    // Everything the tree holds: its heap arrays (by capacity) and the object itself.
    [[nodiscard]] size_t MemoryBytes() const;

    [[nodiscard]] uint32_t node_count() const { return static_cast<uint32_t>(nodes_.size()); }
    [[nodiscard]] uint32_t leaf_count() const { return leaf_count_; }
    [[nodiscard]] uint32_t item_count() const { return static_cast<uint32_t>(items_.size()); }
    [[nodiscard]] uint32_t depth() const { return depth_; }  // of the deepest leaf

  private:
    static constexpr uint32_t kInner = 0xffffffffu;  // Node::count of a node with children

    struct Node {
        uint32_t first = 0;  // inner: index of the first of 4 children; leaf: first item
        uint32_t count = 0;  // leaf: number of items; kInner for an inner node
    };
    struct Box {
        int32_t min_x, min_y, max_x, max_y;
    };
    class Builder;

    // The root square, in lattice units: [min_x_, min_x_ + side_) x [min_y_, min_y_ + side_).
    int64_t min_x_ = 0, min_y_ = 0, side_ = 1;
    std::vector<Node> nodes_;
    std::vector<TriangleId> items_;
    uint32_t leaf_count_ = 0;
    uint32_t depth_ = 0;
};

}  // namespace terrain
