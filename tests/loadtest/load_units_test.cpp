// tf-load's pieces: the latency histogram against exact quantiles of the same samples, and the
// random-waypoint walker's steps and box.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include "latency_histogram.h"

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

}  // namespace
}  // namespace terrain::load
