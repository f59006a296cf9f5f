// InfoMetrics: what is running, as info gauges (value 1, the facts in labels) that dashboards
// join on: terrain_build_info (version, compiler, gRPC and protobuf versions, build type) and,
// per dataset served now, terrain_dataset_info (pack id, layout, locator) with its triangle
// count. Read from the live catalogue at each scrape, so a reload shows at once.
#pragma once

#include <prometheus/collectable.h>
#include <prometheus/metric_family.h>

#include <vector>

#include "catalogue.h"

namespace terrain::server {

class InfoMetrics final : public prometheus::Collectable {
  public:
    // `catalogue` outlives this (the metrics endpoint stops before the service that owns it).
    explicit InfoMetrics(const LiveCatalogue& catalogue) : catalogue_(catalogue) {}
    [[nodiscard]] std::vector<prometheus::MetricFamily> Collect() const override;

  private:
    const LiveCatalogue& catalogue_;
};

}  // namespace terrain::server
