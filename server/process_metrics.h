// ProcessMetrics: the process_* metrics every Prometheus client library exports (CPU seconds,
// resident and virtual memory, open and allowed descriptors, start time, threads), read from
// /proc/self at each scrape. prometheus-cpp has no process collector, so this is ours.
#pragma once

#include <prometheus/collectable.h>
#include <prometheus/metric_family.h>

#include <optional>
#include <vector>

namespace terrain::server {

// One reading of /proc/self (Linux); a field that could not be read is empty.
struct ProcessSample {
    std::optional<double> cpu_seconds;         // user + system
    std::optional<double> resident_bytes;      // RSS
    std::optional<double> virtual_bytes;       // VSZ
    std::optional<double> start_time_seconds;  // since the Unix epoch
    std::optional<double> threads;
    std::optional<double> open_fds;
    std::optional<double> max_fds;  // the soft RLIMIT_NOFILE
};

[[nodiscard]] ProcessSample SampleProcess();

class ProcessMetrics final : public prometheus::Collectable {
  public:
    [[nodiscard]] std::vector<prometheus::MetricFamily> Collect() const override;
};

}  // namespace terrain::server
