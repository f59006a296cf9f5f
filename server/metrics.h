// Metrics: the service's counters and gauges, exposed for Prometheus through prometheus-cpp
// (Debian's prometheus-cpp-dev: its civetweb server has a thread pool and request timeouts, so
// one slow client cannot hold the endpoint).
//
// The hot path never takes a lock: a Follow reactor accumulates a message's counts locally and
// adds them here once per message, with relaxed atomics (a scrape may see one message's counts
// half added; Prometheus counters tolerate that). Metrics is a prometheus::Collectable that
// turns the atomics into metric families when scraped.
#pragma once

#include <grpcpp/support/status.h>
#include <prometheus/collectable.h>
#include <prometheus/metric_family.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "terrain/v1/terrain.pb.h"

namespace prometheus {
class Exposer;
}

namespace terrain::server {

// Every limit the server enforces, for refusal counts and messages (named as the options).
enum class Limit : uint8_t {
    kStreams,                 // max_streams
    kClientStreams,           // max_client_streams
    kSessions,                // max_session_bytes
    kClientSessions,          // max_client_session_bytes
    kEntitiesPerStream,       // max_entities_per_stream
    kUpdatesPerSecond,        // max_updates_per_second
    kClientUpdatesPerSecond,  // max_client_updates_per_second
    kUnaryCalls,              // max_unary_calls
    kClientUnaryCalls,        // max_client_unary_calls
    kPendingBytes,            // max_pending_bytes
    kClientPendingBytes,      // max_client_pending_bytes
    kAnswerBytes,             // max_answer_bytes
    kBatch,                   // max_batch_updates
    kPathSamples,             // max_path_samples
    kIdleStream,              // idle_stream_seconds
    kWriteTimeout,            // write_timeout_seconds
    kDescriptors,             // max_descriptors (connections closed at accept)
};
inline constexpr size_t kLimitCount = static_cast<size_t>(Limit::kDescriptors) + 1;

// The option's name in snake case, as messages and the metrics' labels say it.
[[nodiscard]] const char* LimitName(Limit limit);

// The RPCs the server serves, as the grpc_server_* metrics label them.
enum class Rpc : uint8_t {
    kGetTerrainInfo,
    kQueryHeights,
    kSamplePath,
    kFollow,
    kReload,
    kEditTerrain
};
inline constexpr size_t kRpcCount = static_cast<size_t>(Rpc::kEditTerrain) + 1;

struct RpcName {
    const char* service;  // "terrain.v1.TerrainService"
    const char* method;   // "QueryHeights"
    const char* type;     // "unary" or "bidi_stream", as go-grpc-prometheus says it
};
[[nodiscard]] RpcName NameOf(Rpc rpc);
// The method's index among its generated service's methods (registered in the proto's order),
// for gRPC's MarkMethod* and RequestAsync* calls.
[[nodiscard]] int MethodIndex(Rpc rpc);

// Results counted by the status their client sees (NODATA included), keyed by the proto's enum.
struct ResultCounts {
    static constexpr size_t kStatuses = v1::LocateStatus_ARRAYSIZE;
    std::array<uint64_t, kStatuses> by_status{};

    void Add(v1::LocateStatus status, uint64_t n = 1) { by_status[Index(status)] += n; }
    void Add(const ResultCounts& other) {
        for (size_t i = 0; i < kStatuses; ++i) by_status[i] += other.by_status[i];
    }
    [[nodiscard]] uint64_t operator[](v1::LocateStatus status) const {
        return by_status[Index(status)];
    }
    [[nodiscard]] static size_t Index(v1::LocateStatus status) {
        return static_cast<size_t>(status) < kStatuses ? static_cast<size_t>(status) : 0;
    }
};

// "ok", "outside", "blocked", "invalid_position", "nodata" ("unspecified" for 0): the proto
// name without its prefix, lower case, as metric labels and logs say it.
[[nodiscard]] std::string StatusLabel(v1::LocateStatus status);

// gRPC's name for `code` (its doc/statuscodes.md: "OK", "NOT_FOUND", ...), as grpc_code
// labels carry it; "UNKNOWN" for a code gRPC does not define.
[[nodiscard]] std::string StatusCodeName(grpc::StatusCode code);

// One Follow message's counts, gathered without any shared state.
struct MessageCounts {
    uint64_t updates = 0;
    uint64_t tests = 0;
    ResultCounts results;
};

// A Prometheus histogram of latencies, lock-free. Observe may carry a weight: a message's
// latency is every one of its updates' latency, counted once per update.
class LatencyHistogram {
  public:
    // Upper bounds (seconds) of the buckets: 1, 2.5, 5 per decade, 1e-6 .. 1e-1; one more
    // bucket counts the rest (+Inf).
    static constexpr std::array<double, 16> kBounds = {1e-6, 2.5e-6, 5e-6, 1e-5, 2.5e-5, 5e-5,
                                                       1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3, 5e-3,
                                                       1e-2, 2.5e-2, 5e-2, 1e-1};

    void Observe(std::chrono::nanoseconds latency, uint64_t weight = 1);
    [[nodiscard]] prometheus::MetricFamily Family(const char* name, const char* help) const;
    // One labelled series of a histogram family.
    [[nodiscard]] prometheus::ClientMetric Metric(
        std::vector<prometheus::ClientMetric::Label> labels = {}) const;

  private:
    static constexpr std::memory_order kRelaxed = std::memory_order_relaxed;
    std::array<std::atomic<uint64_t>, kBounds.size() + 1> buckets_{};  // not cumulative
    std::atomic<uint64_t> sum_ns_{0};
};

class Metrics final : public prometheus::Collectable {
  public:
    // `session_bytes`: what one entity session costs, for terrain_session_bytes.
    explicit Metrics(size_t session_bytes = 0) : session_bytes_(session_bytes) {}

    // A call of `rpc` arrived (before authentication: refused calls count too).
    void Started(Rpc rpc) { rpcs_[Index(rpc)].started.fetch_add(1, kRelaxed); }
    // It ended with `code`, `handling` after it started (unary calls only: a stream's lifetime
    // is not a latency; Follow's is terrain_message_latency_seconds).
    void Handled(Rpc rpc, grpc::StatusCode code);
    void ObserveHandling(Rpc rpc, std::chrono::nanoseconds handling) {
        rpcs_[Index(rpc)].handling.Observe(handling);
    }
    // Results a call of `rpc` answered.
    void AddResults(Rpc rpc, const ResultCounts& results);
    [[nodiscard]] uint64_t HandledCount(Rpc rpc, grpc::StatusCode code) const;

    // A Follow message answered (its response about to be written).
    void AddFollowMessage(const MessageCounts& counts);
    // The time from a Follow message read to its response written, which each of its
    // `updates` spent in the server too.
    void ObserveMessageLatency(std::chrono::nanoseconds latency, uint64_t updates);
    void AddQueryPoints(uint64_t points) { query_points_.fetch_add(points, kRelaxed); }
    void AddSessions(int64_t delta) { sessions_.fetch_add(delta, kRelaxed); }
    void CountRefusal(Limit limit) { refusals_[static_cast<size_t>(limit)].fetch_add(1, kRelaxed); }
    [[nodiscard]] uint64_t Refusals(Limit limit) const {
        return refusals_[static_cast<size_t>(limit)].load(kRelaxed);
    }
    // Requests that failed authentication (UNAUTHENTICATED) or authorisation (PERMISSION_DENIED).
    void CountAuthFailure(bool denied) { (denied ? denied_ : unauthenticated_).fetch_add(1); }
    // Follow messages that did not parse (the stream ended with INVALID_ARGUMENT).
    void CountUnparsable() { unparsable_.fetch_add(1, kRelaxed); }

    // Open Follow streams: also what --max-streams is checked against. TryOpenStream counts a
    // new stream unless `limit` are open already (then it returns false and counts nothing).
    [[nodiscard]] bool TryOpenStream(uint32_t limit);
    void CloseStream() { streams_.fetch_sub(1, kRelaxed); }
    [[nodiscard]] uint32_t OpenStreams() const { return streams_.load(kRelaxed); }
    [[nodiscard]] int64_t Sessions() const { return sessions_.load(kRelaxed); }

    // Answer bytes written but not yet taken by their peers, and the clients known now.
    void AddPendingBytes(int64_t delta) { pending_bytes_.fetch_add(delta, kRelaxed); }
    void SetClients(size_t clients) { clients_.store(clients, kRelaxed); }

    // prometheus::Collectable: every metric, for a scrape.
    [[nodiscard]] std::vector<prometheus::MetricFamily> Collect() const override;
    // The same in the text exposition format 0.0.4 (tests, logs).
    [[nodiscard]] std::string Render() const;

  private:
    static constexpr std::memory_order kRelaxed = std::memory_order_relaxed;
    static constexpr size_t kStatusCodes = 17;  // gRPC's codes, OK (0) to UNAUTHENTICATED (16)
    [[nodiscard]] static size_t Index(Rpc rpc) { return static_cast<size_t>(rpc); }

    struct RpcCounters {
        std::atomic<uint64_t> started{0};
        std::array<std::atomic<uint64_t>, kStatusCodes> handled{};
        LatencyHistogram handling;
        std::array<std::atomic<uint64_t>, ResultCounts::kStatuses> results{};
    };

    // grpc_server_* and terrain_results_total, into `out`.
    void CollectRpcs(std::vector<prometheus::MetricFamily>& out) const;

    const size_t session_bytes_;
    std::array<RpcCounters, kRpcCount> rpcs_{};
    std::atomic<uint64_t> messages_{0}, updates_{0}, tests_{0}, query_points_{0};
    LatencyHistogram message_latency_, update_latency_;
    std::atomic<uint32_t> streams_{0};
    std::atomic<int64_t> sessions_{0};
    std::atomic<int64_t> pending_bytes_{0};
    std::atomic<size_t> clients_{0};
    std::array<std::atomic<uint64_t>, kLimitCount> refusals_{};
    std::atomic<uint64_t> unauthenticated_{0}, denied_{0}, unparsable_{0};
};

// GET /metrics over HTTP/1.1 from a pool of threads (prometheus-cpp's Exposer on civetweb). A
// request must arrive whole within kRequestTimeout, so a client that trickles bytes is dropped
// and holds one thread at most that long.
class MetricsEndpoint {
  public:
    static constexpr size_t kThreads = 4;
    static constexpr std::chrono::milliseconds kRequestTimeout{2000};

    // Listens on `address` ("host:port", "[v6]:port"; port 0 picks one) and serves what
    // `collectables` collect, in order. Throws std::runtime_error when it cannot be bound.
    MetricsEndpoint(const std::string& address,
                    std::vector<std::shared_ptr<prometheus::Collectable>> collectables);
    MetricsEndpoint(const MetricsEndpoint&) = delete;
    MetricsEndpoint& operator=(const MetricsEndpoint&) = delete;
    ~MetricsEndpoint();

    [[nodiscard]] int port() const { return port_; }

  private:
    std::vector<std::shared_ptr<prometheus::Collectable>> collectables_;
    std::unique_ptr<prometheus::Exposer> exposer_;
    int port_ = 0;
};

// Whether a --metrics-listen value turns the endpoint off ("" or "off").
[[nodiscard]] inline bool MetricsDisabled(const std::string& address) {
    return address.empty() || address == "off";
}

}  // namespace terrain::server
