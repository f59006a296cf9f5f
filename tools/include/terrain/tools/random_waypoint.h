// The walk model every benchmark, load test, demo and property test uses: random-waypoint
// walkers, each stepping a fixed distance towards a target drawn uniformly inside a box and
// drawing a new one on arrival (where it stands exactly on the target).
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "terrain/types.h"

namespace terrain::tools {

class RandomWaypointWalker {
  public:
    // Starts at a uniformly drawn point of `box`, towards a first target. Walkers of different
    // seeds walk independently; the same seed walks the same walk.
    RandomWaypointWalker(const Bounds& box, uint64_t seed);

    // Moves `step` towards the target, or onto it (drawing the next) when it is that close. The
    // direction and the distance left are kept from the draw: a step is two multiply-adds (a
    // simulation host moves 100,000 of these per tick, on the server's cores).
    Vec2 Step(double step) {
        if (left_ <= step) {
            at_ = target_;
            NewTarget();
        } else {
            at_ = {at_.x + unit_.x * step, at_.y + unit_.y * step};
            left_ -= step;
        }
        return at_;
    }
    [[nodiscard]] Vec2 position() const { return at_; }

  private:
    Vec2 Draw();
    void NewTarget();

    Bounds box_;
    // 8 bytes of state, not mt19937_64's 2.5 KB: 100,000 walkers stay in the caches.
    std::minstd_rand random_;
    Vec2 at_{}, target_{}, unit_{};
    double left_ = 0;
};

// `walkers` walkers of `box`, walker w seeded from (seed, w).
[[nodiscard]] std::vector<RandomWaypointWalker> RandomWaypointWalkers(const Bounds& box,
                                                                      size_t walkers,
                                                                      uint64_t seed);

// A batch walk: queries[i] is walker (i % W)'s (i / W)-th position, starts[w] where walker w
// stood before its first step (what a session is seeded at).
struct Walk {
    std::vector<Vec2> starts;
    std::vector<Vec2> queries;
};
[[nodiscard]] Walk RandomWaypoints(const Bounds& box, double step, size_t walkers, size_t count,
                                   uint64_t seed);

// One walker's first `count` positions after its start.
[[nodiscard]] std::vector<Vec2> RandomWaypointWalk(const Bounds& box, double step, size_t count,
                                                   uint64_t seed);

}  // namespace terrain::tools
