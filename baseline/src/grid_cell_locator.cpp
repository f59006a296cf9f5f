#include "terrain/grid_cell_locator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "terrain/grid_surface.h"

namespace terrain {

GridCellLocator::GridCellLocator(const Terrain& terrain) : Locator(terrain) {
    if (!terrain.grid || !terrain.grid->complete()) {
        throw std::invalid_argument("grid-cell needs a raster's grid layout without nodata");
    }
    GridSurface::Tables t = terrain.grid->tables();
    columns_ = t.columns;
    rows_ = t.rows;
    x0_ = t.x0 + t.first_column * t.dx;
    y0_ = t.y0 + t.first_row * t.dy;
    inverse_dx_ = 1 / t.dx;
    inverse_dy_ = 1 / t.dy;
    heights_ = std::move(t.heights);
}

LocateResult GridCellLocator::Follow(Session&, Vec2 p) const {
    LocateResult result;
    result.position = p;
    result.height = NAN;
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
        result.status = LocateStatus::kInvalidPosition;
        return result;
    }
    const double u = (p.x - x0_) * inverse_dx_, v = (p.y - y0_) * inverse_dy_;
    if (!(u >= 0 && v >= 0 && u <= columns_ - 1 && v <= rows_ - 1)) {
        result.status = LocateStatus::kOutside;
        return result;
    }
    const uint32_t c = std::min(static_cast<uint32_t>(u), columns_ - 2);
    const uint32_t r = std::min(static_cast<uint32_t>(v), rows_ - 2);
    const double fu = u - c, fv = v - r;
    const float* h = heights_.data() + size_t{r} * columns_ + c;
    const double ha = h[0], hb = h[1], hd = h[columns_], he = h[columns_ + 1];
    // The cell is split from a = (c, r) to e = (c + 1, r + 1): slot 0 (a, b, e) holds b.
    const uint32_t slot = fu >= fv ? 0 : 1;
    result.height =
        slot == 0 ? ha + fu * (hb - ha) + fv * (he - hb) : ha + fu * (he - hd) + fv * (hd - ha);
    result.triangle = 2 * (r * (columns_ - 1) + c) + slot;
    result.status = LocateStatus::kOk;
    result.cost.triangle_tests = 1;
    result.cost.node_tests = 1;
    result.cost.zone = Zone::kIndex;
    return result;
}

Locator::Found GridCellLocator::Find(const Session&, LatticePoint, LocateCost&) const { return {}; }

}  // namespace terrain
