// LatencyHistogram: round-trip times of many millions of updates in a fixed few KiB, log-linear
// buckets (64 per power of two, under 1.6% relative error), with quantiles and an exact maximum.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <utility>
#include <vector>

namespace terrain::load {

class LatencyHistogram {
  public:
    void Record(std::chrono::nanoseconds latency);
    void Merge(const LatencyHistogram& other);

    [[nodiscard]] uint64_t count() const { return count_; }
    [[nodiscard]] std::chrono::nanoseconds max() const { return std::chrono::nanoseconds(max_); }
    // The smallest recorded latency such that a fraction q of them are at most it (a bucket's
    // upper edge, capped by the maximum); 0 when empty.
    [[nodiscard]] std::chrono::nanoseconds Quantile(double q) const;
    // (latency, fraction at most it) at every non-empty bucket: the distribution, for plots.
    [[nodiscard]] std::vector<std::pair<std::chrono::nanoseconds, double>> Cdf() const;

  private:
    static constexpr int kSubBits = 6;  // 64 buckets per power of two
    static constexpr int kBuckets = (64 - kSubBits + 1) << kSubBits;
    [[nodiscard]] static int Bucket(uint64_t ns);
    [[nodiscard]] static uint64_t UpperEdge(int bucket);

    std::array<uint64_t, kBuckets> buckets_{};
    uint64_t count_ = 0;
    uint64_t max_ = 0;
};

}  // namespace terrain::load
