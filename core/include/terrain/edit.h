// Live terrain edits: heights set, raised or lowered over a polygon or a disk (with a falloff),
// and triangles blocked or unblocked. An edit makes a new Terrain beside the old one (which
// streams may still be reading): the tables it changes are copied, the rest shared, and the
// triangles whose ground or blocking changed are listed so that sessions on them start afresh.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "terrain/locator.h"
#include "terrain/types.h"

namespace terrain {

struct TerrainEdit {
    enum class Operation : uint8_t { kSet, kRaise, kLower, kBlock, kUnblock };
    Operation operation = Operation::kRaise;
    // The region, in the terrain's plan units: a polygon (3 or more vertices, closed
    // implicitly, even-odd rule), or else a disk about `centre`.
    std::vector<Vec2> polygon;
    Vec2 centre;
    double radius = 0;
    // Disk only: the change fades linearly to nothing from `radius` out to radius + falloff.
    double falloff = 0;
    // kSet: the new height; kRaise and kLower: by how much (>= 0). Vertical units.
    double amount = 0;

    // Why the edit cannot be applied, or "".
    [[nodiscard]] std::string Problem() const;
    // How much of the change applies at p: 1 inside the region, fading to 0 across a disk's
    // falloff, 0 beyond.
    [[nodiscard]] double Weight(Vec2 p) const;
    // The rectangle outside which Weight is 0.
    [[nodiscard]] Bounds Reach() const;
};

struct EditedTerrain {
    Terrain terrain;
    std::vector<TriangleId> touched;  // sorted: the triangles whose corners or blocking changed
    uint64_t changed_heights = 0;     // vertices or samples whose height changed
};

// `base` with `edit` applied (both layouts when it holds both). Heights change at vertices
// (samples) by the edit's weight at them, as floats; voids stay voids. Blocking changes on the
// triangles whose centroid lies in the region. `base` is untouched. Throws
// std::invalid_argument for an edit with a Problem.
[[nodiscard]] EditedTerrain ApplyEdit(const Terrain& base, const TerrainEdit& edit);

}  // namespace terrain
