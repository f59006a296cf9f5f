#include "terrain/quadtree.h"

#include <algorithm>
#include <utility>

namespace terrain {

// Builds depth first; a node's four children are appended together, so they are consecutive.
class Quadtree::Builder {
  public:
    Builder(Quadtree& tree, std::vector<Box> boxes, QuadtreeOptions options)
        : tree_(tree), boxes_(std::move(boxes)), options_(options) {}

    void Split(uint32_t node, int64_t x0, int64_t y0, int64_t side, uint32_t depth,
               const std::vector<TriangleId>& triangles) {
        if (triangles.size() <= options_.max_leaf_triangles || depth >= options_.max_depth ||
            side == 1) {
            tree_.nodes_[node] = {static_cast<uint32_t>(tree_.items_.size()),
                                  static_cast<uint32_t>(triangles.size())};
            tree_.items_.insert(tree_.items_.end(), triangles.begin(), triangles.end());
            ++tree_.leaf_count_;
            tree_.depth_ = std::max(tree_.depth_, depth);
            return;
        }
        const auto first = static_cast<uint32_t>(tree_.nodes_.size());
        tree_.nodes_[node] = {first, kInner};
        tree_.nodes_.resize(tree_.nodes_.size() + 4);
        const int64_t half = side / 2;
        std::vector<TriangleId> inside;
        for (uint32_t k = 0; k < 4; ++k) {
            // Child k: bit 0 picks the upper half in x, bit 1 in y (as Find descends).
            const int64_t cx = x0 + ((k & 1) ? half : 0), cy = y0 + ((k & 2) ? half : 0);
            inside.clear();
            for (TriangleId t : triangles) {
                const Box& b = boxes_[t];
                if (b.min_x < cx + half && b.max_x >= cx && b.min_y < cy + half && b.max_y >= cy)
                    inside.push_back(t);
            }
            Split(first + k, cx, cy, half, depth + 1, inside);
        }
    }

  private:
    Quadtree& tree_;
    std::vector<Box> boxes_;
    QuadtreeOptions options_;
};

Quadtree Quadtree::Build(const TriangleMesh& mesh, QuadtreeOptions options) {
    Quadtree tree;
    tree.nodes_.resize(1);
    if (mesh.vertex_count() == 0 || mesh.triangle_count() == 0) {
        tree.leaf_count_ = 1;  // an empty leaf: every query is outside
        return tree;
    }
    int64_t min_x = mesh.vertex(0).xy.x, max_x = min_x;
    int64_t min_y = mesh.vertex(0).xy.y, max_y = min_y;
    for (uint32_t v = 1; v < mesh.vertex_count(); ++v) {
        const LatticePoint p = mesh.vertex(v).xy;
        min_x = std::min<int64_t>(min_x, p.x);
        max_x = std::max<int64_t>(max_x, p.x);
        min_y = std::min<int64_t>(min_y, p.y);
        max_y = std::max<int64_t>(max_y, p.y);
    }
    tree.min_x_ = min_x;
    tree.min_y_ = min_y;
    // The half-open root must hold max as well: side > extent.
    while (tree.side_ <= std::max(max_x - min_x, max_y - min_y)) tree.side_ *= 2;

    std::vector<Box> boxes(mesh.triangle_count());
    std::vector<TriangleId> all(mesh.triangle_count());
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t) {
        const LatticePoint a = mesh.corner(t, 0), b = mesh.corner(t, 1), c = mesh.corner(t, 2);
        boxes[t] = {std::min({a.x, b.x, c.x}), std::min({a.y, b.y, c.y}), std::max({a.x, b.x, c.x}),
                    std::max({a.y, b.y, c.y})};
        all[t] = t;
    }
    Builder(tree, std::move(boxes), options).Split(0, min_x, min_y, tree.side_, 0, all);
    tree.nodes_.shrink_to_fit();
    tree.items_.shrink_to_fit();
    return tree;
}

TriangleId Quadtree::Find(const TriangleMesh& mesh, LatticePoint q, LocateCost& cost) const {
    int64_t x0 = min_x_, y0 = min_y_, side = side_;
    ++cost.node_tests;  // the root
    if (q.x < x0 || q.x >= x0 + side || q.y < y0 || q.y >= y0 + side) return kNoTriangle;
    const Node* node = &nodes_[0];
    while (node->count == kInner) {
        side /= 2;
        uint32_t k = 0;
        if (q.x >= x0 + side) {
            k |= 1;
            x0 += side;
        }
        if (q.y >= y0 + side) {
            k |= 2;
            y0 += side;
        }
        node = &nodes_[node->first + k];
        ++cost.node_tests;
    }
    for (uint32_t i = node->first; i < node->first + node->count; ++i) {
        ++cost.triangle_tests;
        if (mesh.Contains(items_[i], q)) return items_[i];
    }
    return kNoTriangle;
}

size_t Quadtree::MemoryBytes() const {
    return sizeof(*this) + nodes_.capacity() * sizeof(Node) +
           items_.capacity() * sizeof(TriangleId);
}

}  // namespace terrain
