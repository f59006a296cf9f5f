// ServerConfig: everything tf-server can be told, with its defaults, validated in one place.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace terrain::server {

// tf-server's --metrics-listen default (9464: Prometheus' conventional exporter port range).
inline constexpr const char* kDefaultMetricsListen = "127.0.0.1:9464";

// --locator null: the null service, the load tests' ceiling. The same server, protocol and
// message shapes, but every answer is a fixed one (ok, triangle 0, height 0) with no terrain
// work, so a load test against it measures gRPC and the service's own framework alone.
inline constexpr const char* kNullLocator = "null";

// Every --locator value: the locators (AllLocatorNames) and kNullLocator.
[[nodiscard]] std::vector<std::string> ServedLocatorNames();

struct ServerConfig {
    std::string pack_path{};     // --pack: a pack folder (tf-pack build)
    std::string terrain_path{};  // --terrain: any input tf-pack accepts, prepared at start
    // Neither: the bundled default terrain (data/default_terrain.asc).
    std::string listen_address = "127.0.0.1:50051";  // loopback: expose it on purpose
    std::string locator = "nas";
    uint32_t max_batch_updates = 10'000;         // updates per Follow message, points per query
    uint32_t max_entities_per_stream = 100'000;  // live sessions of one stream
    uint32_t max_streams = 10'000;               // open Follow streams of the server
    uint32_t max_message_bytes = 16u << 20;      // one received message
    uint32_t idle_session_seconds = 300;         // 0: sessions never expire
    uint32_t max_path_samples = 100'000;         // samples of one SamplePath
    uint32_t cpus = 0;                           // tf-server runs on this many CPUs; 0: all
    std::string log_level = "info";              // trace, debug, info, warn, error, critical, off
    bool reflection = true;                      // server reflection (grpcurl)
    // Prometheus GET /metrics, host:port (port 0 picks one); "" or "off": no endpoint. Off in
    // the struct so that in-process servers (tests) never contend for one fixed port; tf-server
    // starts from kDefaultMetricsListen.
    std::string metrics_listen{};
};

// Every problem of `config`, one sentence each; empty when it can be served.
[[nodiscard]] std::vector<std::string> Validate(const ServerConfig& config);

// The effective configuration on one line, for the start-up log.
[[nodiscard]] std::string Describe(const ServerConfig& config);

}  // namespace terrain::server
