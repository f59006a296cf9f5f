#include "metrics.h"

#include <absl/status/status.h>
#include <google/protobuf/descriptor.h>
#include <prometheus/exposer.h>
#include <prometheus/text_serializer.h>
#include <spdlog/fmt/fmt.h>

#include <algorithm>
#include <cctype>
#include <exception>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <utility>

#include "accept_guard.h"

namespace terrain::server {

const char* LimitName(Limit limit) {
    switch (limit) {
        case Limit::kStreams:
            return "max_streams";
        case Limit::kClientStreams:
            return "max_client_streams";
        case Limit::kSessions:
            return "max_session_bytes";
        case Limit::kClientSessions:
            return "max_client_session_bytes";
        case Limit::kEntitiesPerStream:
            return "max_entities_per_stream";
        case Limit::kUpdatesPerSecond:
            return "max_updates_per_second";
        case Limit::kClientUpdatesPerSecond:
            return "max_client_updates_per_second";
        case Limit::kUnaryCalls:
            return "max_unary_calls";
        case Limit::kClientUnaryCalls:
            return "max_client_unary_calls";
        case Limit::kPendingBytes:
            return "max_pending_bytes";
        case Limit::kClientPendingBytes:
            return "max_client_pending_bytes";
        case Limit::kAnswerBytes:
            return "max_answer_bytes";
        case Limit::kBatch:
            return "max_batch_updates";
        case Limit::kPathSamples:
            return "max_path_samples";
        case Limit::kIdleStream:
            return "idle_stream_seconds";
        case Limit::kWriteTimeout:
            return "write_timeout_seconds";
        case Limit::kDescriptors:
            return "max_descriptors";
    }
    return "unknown";
}

RpcName NameOf(Rpc rpc) {
    constexpr const char* kService = "terrain.v1.TerrainService";
    switch (rpc) {
        case Rpc::kGetTerrainInfo:
            return {kService, "GetTerrainInfo", "unary"};
        case Rpc::kQueryHeights:
            return {kService, "QueryHeights", "unary"};
        case Rpc::kSamplePath:
            return {kService, "SamplePath", "unary"};
        case Rpc::kFollow:
            return {kService, "Follow", "bidi_stream"};
        case Rpc::kReload:
            return {"terrain.v1.TerrainAdmin", "Reload", "unary"};
        case Rpc::kEditTerrain:
            return {"terrain.v1.TerrainAdmin", "EditTerrain", "unary"};
    }
    return {"unknown", "unknown", "unknown"};
}

int MethodIndex(Rpc rpc) {
    static const std::array<int, kRpcCount> indices = [] {
        std::array<int, kRpcCount> found{};
        for (size_t r = 0; r < kRpcCount; ++r) {
            const RpcName name = NameOf(static_cast<Rpc>(r));
            found[r] = google::protobuf::DescriptorPool::generated_pool()
                           ->FindServiceByName(name.service)
                           ->FindMethodByName(name.method)
                           ->index();
        }
        return found;
    }();
    return indices[static_cast<size_t>(rpc)];
}

std::string StatusCodeName(grpc::StatusCode code) {
    // gRPC's codes are absl's (both follow doc/statuscodes.md), and absl names them.
    std::string name = absl::StatusCodeToString(static_cast<absl::StatusCode>(code));
    return name.empty() ? "UNKNOWN" : name;
}

std::string StatusLabel(v1::LocateStatus status) {
    constexpr std::string_view kPrefix = "LOCATE_STATUS_";
    std::string name = v1::LocateStatus_Name(status);
    if (name.starts_with(kPrefix)) name.erase(0, kPrefix.size());
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return name.empty() ? "unknown" : name;
}

void Metrics::Handled(Rpc rpc, grpc::StatusCode code) {
    auto i = static_cast<size_t>(code);
    if (i >= kStatusCodes) i = static_cast<size_t>(grpc::StatusCode::UNKNOWN);
    rpcs_[Index(rpc)].handled[i].fetch_add(1, kRelaxed);
}

uint64_t Metrics::HandledCount(Rpc rpc, grpc::StatusCode code) const {
    const auto i = static_cast<size_t>(code);
    return i < kStatusCodes ? rpcs_[Index(rpc)].handled[i].load(kRelaxed) : 0;
}

void Metrics::AddResults(Rpc rpc, const ResultCounts& results) {
    for (size_t i = 0; i < ResultCounts::kStatuses; ++i) {
        if (results.by_status[i] != 0) {
            rpcs_[Index(rpc)].results[i].fetch_add(results.by_status[i], kRelaxed);
        }
    }
}

void Metrics::AddFollowMessage(const MessageCounts& counts) {
    messages_.fetch_add(1, kRelaxed);
    updates_.fetch_add(counts.updates, kRelaxed);
    tests_.fetch_add(counts.tests, kRelaxed);
    AddResults(Rpc::kFollow, counts.results);
}

void LatencyHistogram::Observe(std::chrono::nanoseconds latency, uint64_t weight) {
    if (weight == 0) return;
    const double seconds = std::chrono::duration<double>(latency).count();
    const auto bucket = static_cast<size_t>(
        std::lower_bound(kBounds.begin(), kBounds.end(), seconds) - kBounds.begin());
    buckets_[bucket].fetch_add(weight, kRelaxed);
    sum_ns_.fetch_add(static_cast<uint64_t>(std::max<int64_t>(latency.count(), 0)) * weight,
                      kRelaxed);
}

prometheus::MetricFamily LatencyHistogram::Family(const char* name, const char* help) const {
    prometheus::MetricFamily family{name, help, prometheus::MetricType::Histogram, {}};
    family.metric.push_back(Metric());
    return family;
}

prometheus::ClientMetric LatencyHistogram::Metric(
    std::vector<prometheus::ClientMetric::Label> labels) const {
    prometheus::ClientMetric metric;
    metric.label = std::move(labels);
    prometheus::ClientMetric::Histogram h;
    uint64_t cumulative = 0;
    for (size_t i = 0; i < kBounds.size(); ++i) {
        cumulative += buckets_[i].load(kRelaxed);
        h.bucket.push_back({cumulative, kBounds[i]});
    }
    // +Inf (added by the serializer from sample_count) and _count from the same sum, so that
    // they agree within one scrape.
    cumulative += buckets_.back().load(kRelaxed);
    h.bucket.push_back({cumulative, std::numeric_limits<double>::infinity()});
    h.sample_count = cumulative;
    h.sample_sum = static_cast<double>(sum_ns_.load(kRelaxed)) * 1e-9;
    metric.histogram = std::move(h);
    return metric;
}

void Metrics::ObserveMessageLatency(std::chrono::nanoseconds latency, uint64_t updates) {
    message_latency_.Observe(latency);
    update_latency_.Observe(latency, updates);
}

bool Metrics::TryOpenStream(uint32_t limit) {
    if (streams_.fetch_add(1, kRelaxed) >= limit) {
        streams_.fetch_sub(1, kRelaxed);
        return false;
    }
    return true;
}

namespace {

prometheus::MetricFamily Scalar(const char* name, prometheus::MetricType type, const char* help,
                                double value) {
    prometheus::MetricFamily family{name, help, type, {}};
    prometheus::ClientMetric& m = family.metric.emplace_back();
    if (type == prometheus::MetricType::Counter) {
        m.counter.value = value;
    } else {
        m.gauge.value = value;
    }
    return family;
}

template <typename T>
double Value(const std::atomic<T>& v) {
    return static_cast<double>(v.load(std::memory_order_relaxed));
}

}  // namespace

void Metrics::CollectRpcs(std::vector<prometheus::MetricFamily>& out) const {
    using prometheus::MetricType;
    using Labels = std::vector<prometheus::ClientMetric::Label>;
    prometheus::MetricFamily started{"grpc_server_started_total",
                                     "RPCs started on the server (refused ones included).",
                                     MetricType::Counter,
                                     {}};
    prometheus::MetricFamily handled{
        "grpc_server_handled_total",
        "RPCs completed on the server, by gRPC status code (as gRPC's spec names them).",
        MetricType::Counter,
        {}};
    prometheus::MetricFamily handling{
        "grpc_server_handling_seconds",
        "Unary RPCs: time from the call's arrival to its status sent, refusals included.",
        MetricType::Histogram,
        {}};
    prometheus::MetricFamily results{
        "terrain_results_total",
        "Answers by the status their client sees: Follow updates, QueryHeights points, "
        "SamplePath samples.",
        MetricType::Counter,
        {}};
    for (size_t r = 0; r < kRpcCount; ++r) {
        const auto rpc = static_cast<Rpc>(r);
        const RpcName name = NameOf(rpc);
        const Labels labels = {
            {"grpc_service", name.service}, {"grpc_method", name.method}, {"grpc_type", name.type}};
        const RpcCounters& c = rpcs_[r];
        started.metric.emplace_back().label = labels;
        started.metric.back().counter.value = Value(c.started);
        for (size_t code = 0; code < kStatusCodes; ++code) {
            prometheus::ClientMetric& m = handled.metric.emplace_back();
            m.label = labels;
            m.label.push_back({"grpc_code", StatusCodeName(static_cast<grpc::StatusCode>(code))});
            m.counter.value = Value(c.handled[code]);
        }
        if (rpc != Rpc::kFollow) handling.metric.push_back(c.handling.Metric(labels));
        if (rpc == Rpc::kGetTerrainInfo || rpc == Rpc::kReload || rpc == Rpc::kEditTerrain) {
            continue;  // no positions
        }
        for (size_t s = 1; s < ResultCounts::kStatuses; ++s) {  // UNSPECIFIED is never sent
            prometheus::ClientMetric& m = results.metric.emplace_back();
            m.label = {{"grpc_method", name.method},
                       {"status", StatusLabel(static_cast<v1::LocateStatus>(s))}};
            m.counter.value = Value(c.results[s]);
        }
    }
    out.push_back(std::move(started));
    out.push_back(std::move(handled));
    out.push_back(std::move(handling));
    out.push_back(std::move(results));
}

std::vector<prometheus::MetricFamily> Metrics::Collect() const {
    using prometheus::MetricType;
    std::vector<prometheus::MetricFamily> out;
    out.push_back(Scalar("terrain_messages_total", MetricType::Counter,
                         "Follow request messages answered.", Value(messages_)));
    out.push_back(Scalar("terrain_updates_total", MetricType::Counter,
                         "Follow entity updates answered.", Value(updates_)));
    CollectRpcs(out);
    out.push_back(Scalar("terrain_point_tests_total", MetricType::Counter,
                         "Point-in-triangle tests spent on Follow updates (tests per update = "
                         "terrain_point_tests_total / terrain_updates_total).",
                         Value(tests_)));
    out.push_back(Scalar("terrain_query_points_total", MetricType::Counter,
                         "Points asked by QueryHeights.", Value(query_points_)));
    out.push_back(message_latency_.Family(
        "terrain_message_latency_seconds",
        "Follow messages: time from a message read to its response written."));
    out.push_back(update_latency_.Family(
        "terrain_update_latency_seconds",
        "Follow updates: time each update spent in the server, from its message read to the "
        "response written (one observation per update)."));
    out.push_back(
        Scalar("terrain_streams", MetricType::Gauge, "Open Follow streams.", Value(streams_)));
    out.push_back(Scalar("terrain_sessions", MetricType::Gauge,
                         "Live entity sessions across all Follow streams.", Value(sessions_)));
    out.push_back(Scalar("terrain_session_bytes", MetricType::Gauge,
                         "Memory of the live entity sessions, as the session budgets "
                         "(--max-session-bytes) count it.",
                         Value(sessions_) * static_cast<double>(session_bytes_)));
    out.push_back(Scalar("terrain_pending_answer_bytes", MetricType::Gauge,
                         "Answer bytes written and not yet taken by their peers.",
                         Value(pending_bytes_)));
    out.push_back(Scalar("terrain_clients", MetricType::Gauge,
                         "Clients (token names, certificate subjects or addresses) with a call "
                         "or stream open.",
                         Value(clients_)));
    prometheus::MetricFamily refusals{
        "terrain_limit_refusals_total",
        "Requests, streams and connections refused or ended by a limit, by the limit's option.",
        MetricType::Counter,
        {}};
    for (size_t i = 0; i < kLimitCount; ++i) {
        prometheus::ClientMetric& m = refusals.metric.emplace_back();
        m.label.push_back({"limit", LimitName(static_cast<Limit>(i))});
        m.counter.value = Value(refusals_[i]);
        // Connections closed at accept are counted by the accept guard, process-wide.
        if (static_cast<Limit>(i) == Limit::kDescriptors) {
            m.counter.value += static_cast<double>(AcceptRefusals());
        }
    }
    out.push_back(std::move(refusals));
    prometheus::MetricFamily auth{"terrain_auth_failures_total",
                                  "Calls refused for their credentials, by gRPC status.",
                                  MetricType::Counter,
                                  {}};
    auth.metric.emplace_back().label.push_back({"code", "UNAUTHENTICATED"});
    auth.metric.back().counter.value = Value(unauthenticated_);
    auth.metric.emplace_back().label.push_back({"code", "PERMISSION_DENIED"});
    auth.metric.back().counter.value = Value(denied_);
    out.push_back(std::move(auth));
    out.push_back(Scalar("terrain_unparsable_messages_total", MetricType::Counter,
                         "Request messages that did not parse as their proto type.",
                         Value(unparsable_)));
    return out;
}

std::string Metrics::Render() const { return prometheus::TextSerializer().Serialize(Collect()); }

MetricsEndpoint::MetricsEndpoint(const std::string& address,
                                 std::vector<std::shared_ptr<prometheus::Collectable>> collectables)
    : collectables_(std::move(collectables)) {
    if (address.find(':') == std::string::npos) {
        throw std::runtime_error("metrics address '" + address + "' is not host:port");
    }
    // civetweb takes "host:port" and "[v6]:port" as they are.
    std::vector<std::string> options = {
        "listening_ports",    address,
        "num_threads",        std::to_string(kThreads),
        "request_timeout_ms", std::to_string(kRequestTimeout.count()),
        "enable_keep_alive",  "no",
    };
    try {
        exposer_ = std::make_unique<prometheus::Exposer>(std::move(options));
    } catch (const std::exception& e) {
        throw std::runtime_error("cannot listen for metrics on " + address + ": " + e.what());
    }
    for (const std::shared_ptr<prometheus::Collectable>& c : collectables_) {
        exposer_->RegisterCollectable(c);  // a weak reference: collectables_ keeps them
    }
    const std::vector<int> ports = exposer_->GetListeningPorts();
    if (ports.empty() || ports.front() <= 0) {
        throw std::runtime_error("cannot listen for metrics on " + address);
    }
    port_ = ports.front();
}

MetricsEndpoint::~MetricsEndpoint() = default;

}  // namespace terrain::server
