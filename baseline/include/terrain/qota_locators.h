// The paper's quadtree baselines: QOTA (every query from the root) and its "improved QOTA"
// (the entity's last triangle first).
#pragma once

#include <cstddef>
#include <string_view>

#include "terrain/locator.h"
#include "terrain/quadtree.h"

namespace terrain {

// QOTA: every query descends the quadtree from the root, ignoring the session, and tests the
// leaf's triangles (the paper's table: 19.2 comparisons per query). Blocked paths are checked
// by Locator::Follow.
class QotaLocator final : public Locator {
  public:
    explicit QotaLocator(const Terrain& terrain, QuadtreeOptions options = {});
    [[nodiscard]] std::string_view name() const override { return "qota"; }
    [[nodiscard]] size_t MemoryBytes() const override { return tree_.MemoryBytes(); }
    [[nodiscard]] const Quadtree& tree() const { return tree_; }

  protected:
    [[nodiscard]] Found Find(const Session& session, LatticePoint q,
                             LocateCost& cost) const override;

  private:
    Quadtree tree_;
};

// QOTA with locality: the session's last triangle first (one test), the quadtree from the root
// when the point has left it (the paper's table: 4.87 comparisons per query).
class QotaLocalLocator final : public Locator {
  public:
    explicit QotaLocalLocator(const Terrain& terrain, QuadtreeOptions options = {});
    [[nodiscard]] std::string_view name() const override { return "qota-local"; }
    [[nodiscard]] size_t MemoryBytes() const override { return tree_.MemoryBytes(); }
    [[nodiscard]] const Quadtree& tree() const { return tree_; }

  protected:
    [[nodiscard]] Found Find(const Session& session, LatticePoint q,
                             LocateCost& cost) const override;

  private:
    Quadtree tree_;
};

}  // namespace terrain
