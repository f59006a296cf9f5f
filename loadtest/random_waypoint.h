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
    RandomWaypointWalker(const PlanBox& box, uint64_t seed) : box_(box), random_(seed) {
        x_ = Draw(box_.min_x, box_.max_x);
        y_ = Draw(box_.min_y, box_.max_y);
        NewTarget();
    }

    // Moves `step` towards the target (drawing a new one on arrival); returns the position.
    void Step(double step) {
        const double dx = target_x_ - x_, dy = target_y_ - y_;
        const double distance = std::hypot(dx, dy);
        if (distance <= step) {
            x_ = target_x_;
            y_ = target_y_;
            NewTarget();
            return;
        }
        x_ += dx * (step / distance);
        y_ += dy * (step / distance);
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
    }

    PlanBox box_;
    std::mt19937_64 random_;
    double x_ = 0, y_ = 0, target_x_ = 0, target_y_ = 0;
};

}  // namespace terrain::load
