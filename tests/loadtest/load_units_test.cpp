// tf-load's pieces: the latency histogram against exact quantiles of the same samples, and the
// random-waypoint walker's steps and box.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include "latency_histogram.h"
#include "terrain/tools/random_waypoint.h"

namespace terrain::load {
namespace {

using std::chrono::nanoseconds;

TEST(LatencyHistogramTest, QuantilesAreWithinTheBucketErrorOfTheExactOnes) {
    std::mt19937_64 random(5);
    // Log-normal round trips around 300 us with a long tail, as a loaded server gives.
    std::lognormal_distribution<double> latency(std::log(300e3), 1.2);
    std::vector<int64_t> samples;
    LatencyHistogram histogram;
    for (int i = 0; i < 200'000; ++i) {
        const auto ns = static_cast<int64_t>(latency(random));
        samples.push_back(ns);
        histogram.Record(nanoseconds(ns));
    }
    std::sort(samples.begin(), samples.end());
    EXPECT_EQ(histogram.count(), samples.size());
    EXPECT_EQ(histogram.max().count(), samples.back());
    for (const double q : {0.001, 0.1, 0.5, 0.9, 0.99, 0.999, 1.0}) {
        const auto rank = static_cast<size_t>(std::ceil(q * static_cast<double>(samples.size())));
        const double exact = static_cast<double>(samples[std::max<size_t>(rank, 1) - 1]);
        const double got = static_cast<double>(histogram.Quantile(q).count());
        // The answer is the upper edge of the exact sample's bucket: never below it, and at
        // most one bucket width (1/64 of a power of two) above.
        EXPECT_GE(got, exact) << q;
        EXPECT_LE(got, exact * (1 + 1.0 / 64) + 1) << q;
    }
}

TEST(LatencyHistogramTest, SmallValuesAreExactAndMergeAddsCounts) {
    LatencyHistogram a, b;
    for (int ns = 0; ns < 64; ++ns) a.Record(nanoseconds(ns));
    EXPECT_EQ(a.Quantile(0.5).count(), 31);
    b.Record(std::chrono::seconds(3));
    b.Record(nanoseconds(-5));  // a clock step backwards counts as 0
    a.Merge(b);
    EXPECT_EQ(a.count(), 66u);
    EXPECT_EQ(a.max(), std::chrono::seconds(3));
    EXPECT_EQ(a.Quantile(1.0), std::chrono::seconds(3));
    EXPECT_EQ(a.Quantile(0.0).count(), 0);
    const auto cdf = a.Cdf();
    ASSERT_FALSE(cdf.empty());
    EXPECT_DOUBLE_EQ(cdf.back().second, 1.0);
    EXPECT_TRUE(std::is_sorted(cdf.begin(), cdf.end()));
    EXPECT_EQ(LatencyHistogram().Quantile(0.5).count(), 0);
}

TEST(RandomWaypointWalkerTest, StepsAtMostTheStepAndStaysInTheBox) {
    const Bounds box{1000, 2000, 1100, 2050};
    tools::RandomWaypointWalker walker(box, 9);
    Vec2 was = walker.position();
    bool moved_full_steps = false, reached_a_target = false;
    for (int i = 0; i < 100'000; ++i) {
        const Vec2 at = walker.Step(0.7);
        EXPECT_EQ(at.x, walker.position().x);
        const double moved = std::hypot(at.x - was.x, at.y - was.y);
        EXPECT_LE(moved, 0.7 + 1e-9);
        moved_full_steps = moved_full_steps || std::abs(moved - 0.7) < 1e-9;
        reached_a_target = reached_a_target || moved < 0.7 - 1e-9;
        was = at;
        ASSERT_TRUE(at.x >= box.min_x && at.x <= box.max_x && at.y >= box.min_y &&
                    at.y <= box.max_y);
    }
    EXPECT_TRUE(moved_full_steps);
    EXPECT_TRUE(reached_a_target);
    // Same seed, same walk; another seed, another.
    tools::RandomWaypointWalker again(box, 9), other(box, 10);
    EXPECT_EQ(again.position().x, tools::RandomWaypointWalker(box, 9).position().x);
    EXPECT_NE(again.position().x, other.position().x);
}

TEST(RandomWaypointWalkerTest, ABatchWalkInterleavesItsWalkersFromTheirStarts) {
    const Bounds box{0, 0, 100, 100};
    const tools::Walk walk = tools::RandomWaypoints(box, 2.0, 4, 40, 7);
    ASSERT_EQ(walk.starts.size(), 4U);
    ASSERT_EQ(walk.queries.size(), 40U);
    std::vector<tools::RandomWaypointWalker> walkers = tools::RandomWaypointWalkers(box, 4, 7);
    for (size_t w = 0; w < 4; ++w) EXPECT_EQ(walk.starts[w].x, walkers[w].position().x);
    for (size_t i = 0; i < walk.queries.size(); ++i) {
        const Vec2 expected = walkers[i % 4].Step(2.0);
        EXPECT_EQ(walk.queries[i].x, expected.x) << i;
        EXPECT_EQ(walk.queries[i].y, expected.y) << i;
    }
    // Walkers of one seed are not copies of each other.
    EXPECT_NE(walk.starts[0].x, walk.starts[1].x);
}

}  // namespace
}  // namespace terrain::load
