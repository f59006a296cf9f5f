#include "terrain/qota_locators.h"

namespace terrain {

QotaLocator::QotaLocator(const Terrain& terrain, QuadtreeOptions options)
    : Locator(terrain), tree_(Quadtree::Build(terrain.mesh, options)) {}

Locator::Found QotaLocator::Find(const Session&, LatticePoint q, LocateCost& cost) const {
    cost.zone = Zone::kIndex;
    return {tree_.Find(terrain_.mesh, q, cost)};
}

QotaLocalLocator::QotaLocalLocator(const Terrain& terrain, QuadtreeOptions options)
    : Locator(terrain), tree_(Quadtree::Build(terrain.mesh, options)) {}

Locator::Found QotaLocalLocator::Find(const Session& session, LatticePoint q,
                                      LocateCost& cost) const {
    if (session.triangle != kNoTriangle) {
        ++cost.triangle_tests;
        if (session.TriangleContains(q)) {  // the session's copy, as nas reads it
            cost.zone = Zone::kLastTriangle;
            // The path from the session's position to q stays in one (convex) triangle, so it
            // meets no other: nothing for Follow to check.
            return {session.triangle, true};
        }
    }
    cost.zone = Zone::kIndex;
    return {tree_.Find(terrain_.mesh, q, cost)};
}

}  // namespace terrain
