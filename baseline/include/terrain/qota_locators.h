// The paper's quadtree baselines: QOTA (every query from the root) and its "improved QOTA"
// (the entity's last triangle first), one class with a locality option.
#pragma once

#include <cstddef>
#include <string_view>

#include "terrain/locator.h"
#include "terrain/quadtree.h"

namespace terrain {

struct QotaOptions {
    QuadtreeOptions tree{};
    // The paper's improved QOTA ("qota-local"): the session's last triangle first (one test),
    // the quadtree from the root when the entity has left it (4.87 comparisons per query in
    // the paper). Off: every query descends the quadtree from the root, ignoring the session,
    // and tests the leaf's triangles ("qota", 19.2).
    bool locality = false;
};

// Blocked paths are checked by Locator::Follow.
class QotaLocator final : public Locator {
  public:
    explicit QotaLocator(const Terrain& terrain, QotaOptions options = {});
    [[nodiscard]] std::string_view name() const override {
        return locality_ ? "qota-local" : "qota";
    }
    [[nodiscard]] size_t MemoryBytes() const override { return tree_.MemoryBytes(); }
    [[nodiscard]] const Quadtree& tree() const { return tree_; }

  protected:
    [[nodiscard]] Found Find(const Session& session, LatticePoint q,
                             LocateCost& cost) const override;

  private:
    Quadtree tree_;
    bool locality_;
};

}  // namespace terrain
