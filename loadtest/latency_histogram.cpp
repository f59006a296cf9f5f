#include "latency_histogram.h"

#include <algorithm>
#include <bit>
#include <cmath>

namespace terrain::load {

int LatencyHistogram::Bucket(uint64_t ns) {
    if (ns < (uint64_t{1} << kSubBits)) return static_cast<int>(ns);  // exact below 64 ns
    const int exponent = 63 - std::countl_zero(ns);                   // >= kSubBits
    const int shift = exponent - kSubBits;
    const auto sub = static_cast<int>((ns >> shift) & ((uint64_t{1} << kSubBits) - 1));
    return ((shift + 1) << kSubBits) + sub;
}

uint64_t LatencyHistogram::UpperEdge(int bucket) {
    const int group = bucket >> kSubBits;
    const auto sub = static_cast<uint64_t>(bucket & ((1 << kSubBits) - 1));
    if (group == 0) return sub;
    const int shift = group - 1;
    return (((uint64_t{1} << kSubBits) + sub + 1) << shift) - 1;
}

void LatencyHistogram::Record(std::chrono::nanoseconds latency) {
    const auto ns = static_cast<uint64_t>(std::max<int64_t>(latency.count(), 0));
    ++buckets_[static_cast<size_t>(Bucket(ns))];
    ++count_;
    max_ = std::max(max_, ns);
}

void LatencyHistogram::Merge(const LatencyHistogram& other) {
    for (size_t i = 0; i < buckets_.size(); ++i) buckets_[i] += other.buckets_[i];
    count_ += other.count_;
    max_ = std::max(max_, other.max_);
}

std::chrono::nanoseconds LatencyHistogram::Quantile(double q) const {
    if (count_ == 0) return std::chrono::nanoseconds(0);
    const auto rank = std::max<uint64_t>(
        1, static_cast<uint64_t>(std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(count_))));
    uint64_t seen = 0;
    for (size_t i = 0; i < buckets_.size(); ++i) {
        seen += buckets_[i];
        if (seen >= rank) {
            return std::chrono::nanoseconds(std::min(UpperEdge(static_cast<int>(i)), max_));
        }
    }
    return std::chrono::nanoseconds(max_);
}

std::vector<std::pair<std::chrono::nanoseconds, double>> LatencyHistogram::Cdf() const {
    std::vector<std::pair<std::chrono::nanoseconds, double>> points;
    uint64_t seen = 0;
    for (size_t i = 0; i < buckets_.size(); ++i) {
        if (buckets_[i] == 0) continue;
        seen += buckets_[i];
        points.emplace_back(std::min(UpperEdge(static_cast<int>(i)), max_),
                            static_cast<double>(seen) / static_cast<double>(count_));
    }
    return points;
}

}  // namespace terrain::load
