#include "metrics.h"

#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <iterator>
#include <stdexcept>

namespace terrain::server {

void Metrics::AddFollowMessage(const MessageCounts& counts) {
    messages_.fetch_add(1, kRelaxed);
    updates_.fetch_add(counts.updates, kRelaxed);
    tests_.fetch_add(counts.tests, kRelaxed);
    for (size_t i = 0; i < counts.by_status.size(); ++i) {
        if (counts.by_status[i] != 0) results_[i].fetch_add(counts.by_status[i], kRelaxed);
    }
    if (counts.session_delta != 0) sessions_.fetch_add(counts.session_delta, kRelaxed);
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

void LatencyHistogram::Render(std::string& out, const char* name, const char* help) const {
    auto back = std::back_inserter(out);
    fmt::format_to(back, "# HELP {} {}\n# TYPE {} histogram\n", name, help, name);
    uint64_t cumulative = 0;
    for (size_t i = 0; i < kBounds.size(); ++i) {
        cumulative += buckets_[i].load(kRelaxed);
        fmt::format_to(back, "{}_bucket{{le=\"{}\"}} {}\n", name, kBounds[i], cumulative);
    }
    cumulative += buckets_.back().load(kRelaxed);
    // +Inf and _count from the same sum, so that they agree within one scrape.
    fmt::format_to(back, "{}_bucket{{le=\"+Inf\"}} {}\n", name, cumulative);
    fmt::format_to(back, "{}_sum {}\n", name, static_cast<double>(sum_ns_.load(kRelaxed)) * 1e-9);
    fmt::format_to(back, "{}_count {}\n", name, cumulative);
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

std::string Metrics::Render() const {
    std::string out;
    auto back = std::back_inserter(out);
    auto header = [&](const char* name, const char* type, const char* help) {
        fmt::format_to(back, "# HELP {} {}\n# TYPE {} {}\n", name, help, name, type);
    };
    header("terrain_messages_total", "counter", "Follow request messages answered.");
    fmt::format_to(back, "terrain_messages_total {}\n", messages_.load(kRelaxed));
    header("terrain_updates_total", "counter", "Follow entity updates answered.");
    fmt::format_to(back, "terrain_updates_total {}\n", updates_.load(kRelaxed));
    header("terrain_results_total", "counter", "Follow results by status.");
    constexpr const char* kStatus[4] = {"ok", "outside", "blocked", "invalid_position"};
    for (size_t i = 0; i < results_.size(); ++i) {
        fmt::format_to(back, "terrain_results_total{{status=\"{}\"}} {}\n", kStatus[i],
                       results_[i].load(kRelaxed));
    }
    header("terrain_point_tests_total", "counter",
           "Point-in-triangle tests spent on Follow updates (tests per update = "
           "terrain_point_tests_total / terrain_updates_total).");
    fmt::format_to(back, "terrain_point_tests_total {}\n", tests_.load(kRelaxed));
    header("terrain_query_points_total", "counter", "Points asked by QueryHeights.");
    fmt::format_to(back, "terrain_query_points_total {}\n", query_points_.load(kRelaxed));

    message_latency_.Render(out, "terrain_message_latency_seconds",
                            "Follow messages: time from a message read to its response written.");
    update_latency_.Render(out, "terrain_update_latency_seconds",
                           "Follow updates: time each update spent in the server, from its "
                           "message read to the response written (one observation per update).");

    header("terrain_streams", "gauge", "Open Follow streams.");
    fmt::format_to(back, "terrain_streams {}\n", streams_.load(kRelaxed));
    header("terrain_sessions", "gauge", "Live entity sessions across all Follow streams.");
    fmt::format_to(back, "terrain_sessions {}\n", sessions_.load(kRelaxed));
    return out;
}

namespace {

constexpr int kPollMs = 100;               // how soon Stop is noticed
constexpr size_t kMaxRequestBytes = 8192;  // a scrape's request is a few hundred bytes

void SendAll(int fd, const std::string& data) {
    size_t sent = 0;
    while (sent < data.size()) {
        const ssize_t n = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return;
        sent += static_cast<size_t>(n);
    }
}

std::string Response(const char* status, const char* content_type, const std::string& body) {
    return fmt::format(
        "HTTP/1.1 {}\r\nContent-Type: {}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{}",
        status, content_type, body.size(), body);
}

}  // namespace

MetricsEndpoint::MetricsEndpoint(const std::string& address, const Metrics& metrics)
    : metrics_(metrics) {
    const size_t colon = address.rfind(':');
    if (colon == std::string::npos) {
        throw std::runtime_error("metrics address '" + address + "' is not host:port");
    }
    std::string host = address.substr(0, colon);
    const std::string service = address.substr(colon + 1);
    if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
        host = host.substr(1, host.size() - 2);
    }
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
    addrinfo* found = nullptr;
    if (const int rc =
            ::getaddrinfo(host.empty() ? nullptr : host.c_str(), service.c_str(), &hints, &found);
        rc != 0) {
        throw std::runtime_error("cannot resolve metrics address '" + address +
                                 "': " + ::gai_strerror(rc));
    }
    std::string why = "no address";
    for (const addrinfo* a = found; a != nullptr && listen_fd_ < 0; a = a->ai_next) {
        const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
        if (fd < 0) continue;
        const int one = 1;
        ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
        if (::bind(fd, a->ai_addr, a->ai_addrlen) == 0 && ::listen(fd, 64) == 0) {
            listen_fd_ = fd;
        } else {
            why = std::strerror(errno);
            ::close(fd);
        }
    }
    ::freeaddrinfo(found);
    if (listen_fd_ < 0) {
        throw std::runtime_error("cannot listen for metrics on " + address + ": " + why);
    }
    sockaddr_storage bound{};
    socklen_t length = sizeof bound;
    ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&bound), &length);
    port_ = bound.ss_family == AF_INET6
                ? ntohs(reinterpret_cast<const sockaddr_in6*>(&bound)->sin6_port)
                : ntohs(reinterpret_cast<const sockaddr_in*>(&bound)->sin_port);
    thread_ = std::thread([this] { Serve(); });
}

void MetricsEndpoint::Stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
    if (listen_fd_ >= 0) {
        ::close(listen_fd_);
        listen_fd_ = -1;
    }
}

void MetricsEndpoint::Serve() {
    while (!stop_.load()) {
        pollfd p{listen_fd_, POLLIN, 0};
        if (::poll(&p, 1, kPollMs) <= 0) continue;
        const int connection = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
        if (connection < 0) continue;
        Answer(connection);
        ::close(connection);
    }
}

void MetricsEndpoint::Answer(int connection) const {
    // One slow client must not hold the only thread: give up on it after a second.
    timeval timeout{1, 0};
    ::setsockopt(connection, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    ::setsockopt(connection, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
    std::string request;
    char buffer[1024];
    while (request.find("\r\n\r\n") == std::string::npos && request.size() < kMaxRequestBytes) {
        const ssize_t n = ::recv(connection, buffer, sizeof buffer, 0);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;
        request.append(buffer, static_cast<size_t>(n));
    }
    const size_t line_end = request.find("\r\n");
    if (line_end == std::string::npos) return;             // not HTTP, or timed out: just close
    const std::string line = request.substr(0, line_end);  // "GET /metrics HTTP/1.1"
    const size_t sp1 = line.find(' ');
    const size_t sp2 = line.find(' ', sp1 == std::string::npos ? sp1 : sp1 + 1);
    if (sp1 == std::string::npos || sp2 == std::string::npos) {
        SendAll(connection, Response("400 Bad Request", "text/plain", "bad request\n"));
        return;
    }
    const std::string method = line.substr(0, sp1);
    std::string path = line.substr(sp1 + 1, sp2 - sp1 - 1);
    path = path.substr(0, path.find('?'));
    if (path != "/metrics") {
        SendAll(connection, Response("404 Not Found", "text/plain", "not found; try /metrics\n"));
    } else if (method != "GET" && method != "HEAD") {
        SendAll(connection, Response("405 Method Not Allowed", "text/plain", "GET only\n"));
    } else {
        std::string response =
            Response("200 OK", "text/plain; version=0.0.4; charset=utf-8", metrics_.Render());
        if (method == "HEAD") response.resize(response.find("\r\n\r\n") + 4);
        SendAll(connection, response);
    }
}

}  // namespace terrain::server
