#include "terrain/tools/random_waypoint.h"

#include <cmath>

namespace terrain::tools {
namespace {

// SplitMix64's finaliser: neighbouring seeds (walker 0, 1, 2 ...) give unrelated streams.
uint64_t Mix(uint64_t x) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
}

}  // namespace

RandomWaypointWalker::RandomWaypointWalker(const Bounds& box, uint64_t seed)
    : box_(box), random_(static_cast<std::minstd_rand::result_type>(Mix(seed) % 2147483646 + 1)) {
    at_ = Draw();
    NewTarget();
}

Vec2 RandomWaypointWalker::Draw() {
    const double x = std::uniform_real_distribution<double>(box_.min_x, box_.max_x)(random_);
    const double y = std::uniform_real_distribution<double>(box_.min_y, box_.max_y)(random_);
    return {x, y};
}

void RandomWaypointWalker::NewTarget() {
    target_ = Draw();
    left_ = std::hypot(target_.x - at_.x, target_.y - at_.y);
    unit_ = left_ > 0 ? Vec2{(target_.x - at_.x) / left_, (target_.y - at_.y) / left_} : Vec2{};
}

std::vector<RandomWaypointWalker> RandomWaypointWalkers(const Bounds& box, size_t walkers,
                                                        uint64_t seed) {
    std::vector<RandomWaypointWalker> out;
    out.reserve(walkers);
    for (size_t w = 0; w < walkers; ++w) out.emplace_back(box, Mix(seed) + w);
    return out;
}

Walk RandomWaypoints(const Bounds& box, double step, size_t walkers, size_t count, uint64_t seed) {
    std::vector<RandomWaypointWalker> state = RandomWaypointWalkers(box, walkers, seed);
    Walk walk;
    walk.starts.reserve(walkers);
    for (const RandomWaypointWalker& w : state) walk.starts.push_back(w.position());
    walk.queries.reserve(count);
    for (size_t i = 0; i < count && !state.empty(); ++i) {
        walk.queries.push_back(state[i % state.size()].Step(step));
    }
    return walk;
}

std::vector<Vec2> RandomWaypointWalk(const Bounds& box, double step, size_t count, uint64_t seed) {
    return RandomWaypoints(box, step, 1, count, seed).queries;
}

}  // namespace terrain::tools
