// "grid-cell": the O(1) cell lookup, the floor a raster allows and the mark the grid layout's
// nas-grid is measured against. The cell under a point comes from arithmetic on its world
// position, the triangle from the side of the cell's diagonal, the height from the plane of
// its three samples. No session, no lattice, no blocked rule: a benchmark baseline, not a
// served locator.
#pragma once

#include <cstdint>
#include <vector>

#include "terrain/locator.h"

namespace terrain {

// Answers in the grid layout's triangle ids, heights within rounding of the mesh's (double
// arithmetic on world positions, not the lattice's). Refuses (std::invalid_argument) a terrain
// without a grid layout, or one with nodata: a void's cell needs nas-grid's rules.
class GridCellLocator final : public Locator {
  public:
    explicit GridCellLocator(const Terrain& terrain);
    [[nodiscard]] std::string_view name() const override { return "grid-cell"; }
    [[nodiscard]] size_t MemoryBytes() const override { return heights_.size() * sizeof(float); }
    [[nodiscard]] LocateResult Follow(Session& session, Vec2 p) const override;

  protected:
    // Unused: Follow is this locator's own.
    [[nodiscard]] Found Find(const Session& session, LatticePoint q,
                             LocateCost& cost) const override;

  private:
    uint32_t columns_ = 0, rows_ = 0;
    double x0_ = 0, y0_ = 0, inverse_dx_ = 1, inverse_dy_ = 1;
    std::vector<float> heights_;  // row-major, the grid layout's
};

}  // namespace terrain
