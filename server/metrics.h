// Metrics: the service's counters and gauges, and a minimal Prometheus endpoint for them
// (prometheus-cpp is not packaged in Debian 12). Text exposition format 0.0.4, served on
// GET /metrics by one small thread.
//
// The hot path never takes a lock: a Follow reactor accumulates a message's counts locally and
// adds them here once per message, with relaxed atomics (a scrape may see one message's counts
// half added; Prometheus counters tolerate that).
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>
#include <thread>

namespace terrain::server {

// One Follow message's counts, gathered without any shared state.
struct MessageCounts {
    uint64_t updates = 0;
    uint64_t tests = 0;
    std::array<uint64_t, 4> by_status{};  // LocateStatus order: ok, outside, blocked, invalid
    int64_t session_delta = 0;            // sessions created minus released and expired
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
    // `name`'s _bucket, _sum and _count lines, after its HELP and TYPE.
    void Render(std::string& out, const char* name, const char* help) const;

  private:
    static constexpr std::memory_order kRelaxed = std::memory_order_relaxed;
    std::array<std::atomic<uint64_t>, kBounds.size() + 1> buckets_{};  // not cumulative
    std::atomic<uint64_t> sum_ns_{0};
};

class Metrics {
  public:
    // A Follow message answered (its response about to be written).
    void AddFollowMessage(const MessageCounts& counts);
    // The time from a Follow message read to its response written, which each of its
    // `updates` spent in the server too.
    void ObserveMessageLatency(std::chrono::nanoseconds latency, uint64_t updates);
    void AddQueryPoints(uint64_t points) { query_points_.fetch_add(points, kRelaxed); }
    void AddSessions(int64_t delta) { sessions_.fetch_add(delta, kRelaxed); }

    // Open Follow streams: also what --max-streams is checked against. TryOpenStream counts a
    // new stream unless `limit` are open already (then it returns false and counts nothing).
    [[nodiscard]] bool TryOpenStream(uint32_t limit);
    void CloseStream() { streams_.fetch_sub(1, kRelaxed); }
    [[nodiscard]] uint32_t OpenStreams() const { return streams_.load(kRelaxed); }

    // Every metric in the text exposition format 0.0.4.
    [[nodiscard]] std::string Render() const;

  private:
    static constexpr std::memory_order kRelaxed = std::memory_order_relaxed;

    std::atomic<uint64_t> messages_{0}, updates_{0}, tests_{0}, query_points_{0};
    std::array<std::atomic<uint64_t>, 4> results_{};
    LatencyHistogram message_latency_, update_latency_;
    std::atomic<uint32_t> streams_{0};
    std::atomic<int64_t> sessions_{0};
};

// GET /metrics over plain HTTP/1.1 (one request per connection), from one thread with a
// blocking accept loop that polls a stop flag; any other path gets 404.
class MetricsEndpoint {
  public:
    // Listens on `address` ("host:port", "[v6]:port"; port 0 picks one). Throws
    // std::runtime_error when it cannot be bound.
    MetricsEndpoint(const std::string& address, const Metrics& metrics);
    MetricsEndpoint(const MetricsEndpoint&) = delete;
    MetricsEndpoint& operator=(const MetricsEndpoint&) = delete;
    ~MetricsEndpoint() { Stop(); }

    [[nodiscard]] int port() const { return port_; }
    // Stops accepting and joins the thread (at most one poll interval). Idempotent.
    void Stop();

  private:
    void Serve();
    void Answer(int connection) const;

    const Metrics& metrics_;
    int listen_fd_ = -1;
    int port_ = 0;
    std::atomic<bool> stop_{false};
    std::thread thread_;
};

// Whether a --metrics-listen value turns the endpoint off ("" or "off").
[[nodiscard]] inline bool MetricsDisabled(const std::string& address) {
    return address.empty() || address == "off";
}

}  // namespace terrain::server
