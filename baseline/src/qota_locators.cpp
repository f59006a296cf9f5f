#include "terrain/qota_locators.h"

namespace terrain {

QotaLocator::QotaLocator(const Terrain& terrain, QotaOptions options)
    : Locator(terrain),
      tree_(Quadtree::Build(terrain.mesh, options.tree)),
      locality_(options.locality) {}

Locator::Found QotaLocator::Find(const Session& session, LatticePoint q, LocateCost& cost) const {
    if (locality_ && session.triangle != kNoTriangle) {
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
