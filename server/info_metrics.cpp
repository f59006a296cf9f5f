#include "info_metrics.h"

#include <google/protobuf/stubs/common.h>
#include <grpcpp/grpcpp.h>
#include <spdlog/fmt/fmt.h>

#include <string>

#ifndef TERRAIN_VERSION
#define TERRAIN_VERSION "unknown"
#endif
#ifndef TERRAIN_BUILD_TYPE
#define TERRAIN_BUILD_TYPE "unknown"
#endif

namespace terrain::server {

std::vector<prometheus::MetricFamily> InfoMetrics::Collect() const {
    using prometheus::MetricType;
    std::vector<prometheus::MetricFamily> out;
    prometheus::MetricFamily build{"terrain_build_info",
                                   "The running tf-server's build, in labels (value 1).",
                                   MetricType::Gauge,
                                   {}};
    prometheus::ClientMetric& b = build.metric.emplace_back();
    b.label = {
        {"version", TERRAIN_VERSION},
        {"build_type", TERRAIN_BUILD_TYPE},
        {"compiler", __VERSION__},
        {"grpc_version", grpc::Version()},
        {"protobuf_version", google::protobuf::internal::VersionString(GOOGLE_PROTOBUF_VERSION)}};
    b.gauge.value = 1;
    out.push_back(std::move(build));

    const std::shared_ptr<const Catalogue> catalogue = catalogue_.Get();
    prometheus::MetricFamily info{
        "terrain_dataset_info",
        "Each dataset served now, in labels (value 1): its pack id (what hints name), layout, "
        "locator and whether it is the default.",
        MetricType::Gauge,
        {}};
    prometheus::MetricFamily triangles{"terrain_dataset_triangles",
                                       "Triangles of each dataset served now.",
                                       MetricType::Gauge,
                                       {}};
    prometheus::MetricFamily versions{
        "terrain_dataset_version",
        "The terrain version each dataset serves now (0: its pack as built; one more per edit): "
        "replicas on an edit feed agree on it once caught up.",
        MetricType::Gauge,
        {}};
    for (const auto& [name, served] : catalogue->datasets) {
        prometheus::ClientMetric& v = versions.metric.emplace_back();
        v.label = {{"dataset", name}};
        v.gauge.value = static_cast<double>(served->terrain_version);
        prometheus::ClientMetric& m = info.metric.emplace_back();
        m.label = {{"dataset", name},
                   {"pack_id", fmt::format("{:016x}", served->pack_id)},
                   {"layout", std::string(served->terrain.layout_name())},
                   {"locator", std::string(served->locator_name())},
                   {"default", name == catalogue->default_name ? "true" : "false"}};
        m.gauge.value = 1;
        prometheus::ClientMetric& t = triangles.metric.emplace_back();
        t.label = {{"dataset", name}};
        t.gauge.value = static_cast<double>(served->terrain.surface_triangle_count());
    }
    out.push_back(std::move(info));
    out.push_back(std::move(triangles));
    out.push_back(std::move(versions));
    out.push_back(prometheus::MetricFamily{
        "terrain_catalogue_generation",
        "The catalogue's generation: one more for every reload that changed something.",
        MetricType::Gauge,
        {}});
    out.back().metric.emplace_back().gauge.value = static_cast<double>(catalogue->generation);
    return out;
}

}  // namespace terrain::server
