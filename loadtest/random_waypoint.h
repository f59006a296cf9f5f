// The walk model of the load tests: random-waypoint walkers, each stepping a fixed distance
// towards a uniformly drawn target inside the terrain's bounds and drawing a new one on arrival
// (the same model as tf-bench's walks).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

namespace terrain::load {

struct PlanBox {
    double min_x = 0, min_y = 0, max_x = 0, max_y = 0;
};

class RandomWaypointWalker {
  public:
    RandomWaypointWalker(const PlanBox& box, uint64_t seed)
        : box_(box), random_(static_cast<uint32_t>(seed ^ (seed >> 32))) {
        x_ = Draw(box_.min_x, box_.max_x);
        y_ = Draw(box_.min_y, box_.max_y);
        NewTarget();
    }

    // Moves `step` towards the target (drawing a new one on arrival). The direction and the
    // distance left are kept from the draw: a step is two multiply-adds (a simulation host
    // moves 100,000 of these per tick, and the generator shares the server's cores).
    void Step(double step) {
        if (left_ <= step) {
            x_ = target_x_;
            y_ = target_y_;
            NewTarget();
            return;
        }
        x_ += unit_x_ * step;
        y_ += unit_y_ * step;
        left_ -= step;
    }
    [[nodiscard]] double x() const { return x_; }
    [[nodiscard]] double y() const { return y_; }

  private:
    double Draw(double lo, double hi) {
        return std::uniform_real_distribution<double>(lo, hi)(random_);
    }
    void NewTarget() {
        target_x_ = Draw(box_.min_x, box_.max_x);
        target_y_ = Draw(box_.min_y, box_.max_y);
        left_ = std::hypot(target_x_ - x_, target_y_ - y_);
        unit_x_ = left_ > 0 ? (target_x_ - x_) / left_ : 0;
        unit_y_ = left_ > 0 ? (target_y_ - y_) / left_ : 0;
    }

    PlanBox box_;
    // 8 bytes of state, not mt19937_64's 2.5 KB: 100,000 walkers stay in the caches.
    std::minstd_rand random_;
    double x_ = 0, y_ = 0, target_x_ = 0, target_y_ = 0;
    double unit_x_ = 0, unit_y_ = 0, left_ = 0;
};

}  // namespace terrain::load
