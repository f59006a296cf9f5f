// ServerConfig: everything tf-server can be told, with its defaults, validated in one place.
// docs/security.md says what each limit protects against.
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

// Transport security. Plaintext unless cert_file and key_file are given.
struct TlsConfig {
    std::string cert_file{};       // PEM certificate chain of the server
    std::string key_file{};        // PEM private key of the server
    std::string client_ca_file{};  // PEM CAs: client certificates are required and verified (mTLS)

    [[nodiscard]] bool enabled() const { return !cert_file.empty() || !key_file.empty(); }
};

// What one client (its token name, else its certificate subject, else its address) and all of
// them together may hold. 0 means no limit wherever a field says so.
struct ClientLimits {
    uint32_t max_client_streams = 1'000;                 // open Follow streams of one client
    uint64_t max_session_bytes = 2ull << 30;             // live sessions of all streams, bytes
    uint64_t max_client_session_bytes = 512ull << 20;    // of one client's streams, bytes
    uint64_t max_client_updates_per_second = 4'000'000;  // token bucket per client; 0: none
    uint64_t max_updates_per_second = 0;                 // all clients together; 0: none
    uint32_t max_client_unary_calls = 64;  // concurrent GetTerrainInfo, QueryHeights, SamplePath
    uint32_t max_unary_calls = 1'024;      // of all clients together
    uint64_t max_answer_bytes = 8u << 20;  // one QueryHeights or SamplePath answer, serialized
    // Answers written but not yet taken by the peer (a client that stops reading).
    uint64_t max_client_pending_bytes = 64u << 20;
    uint64_t max_pending_bytes = 1ull << 30;
};

// Connections: gRPC's channel arguments, and the descriptor cap. Seconds; 0: off.
struct ConnectionLimits {
    uint32_t handshake_timeout_seconds = 10;         // TCP accept to the client's HTTP/2 SETTINGS
    uint32_t max_connection_idle_seconds = 900;      // no call on a connection: GOAWAY
    uint32_t max_connection_age_seconds = 0;         // every connection: GOAWAY (rebalancing)
    uint32_t max_connection_age_grace_seconds = 30;  // after that GOAWAY, before closing
    uint32_t keepalive_seconds = 60;                 // the server pings a connection idle this long
    uint32_t keepalive_timeout_seconds = 20;         // and closes it when the ping is not answered
    uint32_t min_client_ping_seconds = 10;           // clients may ping no more often (2 strikes)
    // Descriptors the server may have open before it closes new connections at once; 0: the
    // descriptor limit (raised to its hard limit at start) minus kReservedDescriptors.
    uint32_t max_descriptors = 0;
};

// The OpenTopoData-compatible HTTP API (docs/http-api.md), on its own port.
struct HttpConfig {
    std::string listen{};                  // host:port; "" or "off": no HTTP API
    uint32_t max_locations = 100;          // per request (OpenTopoData's default)
    uint32_t threads = 4;                  // requests served at once; more wait in a queue of 20
    uint32_t max_body_bytes = 1u << 20;    // a POST body
    uint32_t request_timeout_ms = 10'000;  // a request (headers and body) slower than this: closed
};

struct ServerConfig {
    // --pack [NAME=]PATH, repeatable: pack folders (tf-pack build), each a dataset.
    std::vector<std::string> packs{};
    std::string catalogue_dir{};    // --catalogue: every pack folder in it is a dataset
    std::string default_dataset{};  // the dataset of requests that name none; "": the first
    std::string terrain_path{};     // --terrain: any input tf-pack accepts, prepared at start
    // None of them: the bundled default terrain (data/default_terrain.asc), named "default".
    std::string listen_address = "127.0.0.1:50051";  // loopback: expose it on purpose
    std::string locator = "nas";
    uint32_t max_batch_updates = 10'000;         // updates per Follow message, points per query
    uint32_t max_entities_per_stream = 100'000;  // live sessions of one stream
    uint32_t max_streams = 10'000;               // open Follow streams of the server
    uint32_t max_message_bytes = 16u << 20;      // one received message
    uint32_t idle_session_seconds = 300;         // 0: sessions never expire
    uint32_t idle_stream_seconds = 600;          // a Follow stream silent this long is closed
    uint32_t write_timeout_seconds = 30;         // an answer the peer does not take: cancelled
    uint32_t max_path_samples = 100'000;         // samples of one SamplePath
    double max_body_extent = 50;                 // metres: a body's contacts or disk radius
    // --edits-dir: every dataset's edit log there, as NAME.edits; "": in each pack folder
    // (edits.log), and no edits of a terrain prepared at start.
    std::string edits_dir{};
    // --edit-feed redis://HOST:PORT: replicas share their edits through Redis streams, applied
    // in the streams' order (edit_feed.h); "": each server's edits are its own.
    std::string edit_feed{};
    uint32_t cpus = 0;  // tf-server runs on this many CPUs; 0: all
    // Every call (health checks included) on this many threads of our own, each polling its
    // completion queue (call_pollers.h); 0: on gRPC's callback API.
    uint32_t poll_threads = 1;
    std::string log_level = "info";  // trace, debug, info, warn, error, critical, off
    bool reflection = true;          // server reflection (grpcurl)
    // Prometheus GET /metrics, host:port (port 0 picks one); "" or "off": no endpoint. Off in
    // the struct so that in-process servers (tests) never contend for one fixed port; tf-server
    // starts from kDefaultMetricsListen.
    std::string metrics_listen{};
    // Once listening, tf-server writes its bound port here (one line): how scripts and tests
    // find a port 0 picked, instead of reading the log.
    std::string port_file{};

    HttpConfig http;
    TlsConfig tls;
    bool insecure = false;      // allow plaintext on an address that is not loopback
    std::string tokens_file{};  // bearer tokens (docs/security.md); empty: no authentication
    ClientLimits limits;
    ConnectionLimits connections;
};

// Descriptors kept free of connections for everything else (pack files, logs, the metrics
// endpoint, gRPC's own pipes).
inline constexpr uint32_t kReservedDescriptors = 256;

// Every problem of `config`, one sentence each; empty when it can be served.
[[nodiscard]] std::vector<std::string> Validate(const ServerConfig& config);

// Whether a listen address ("host:port", "[v6]:port", "unix:...") only reaches this machine.
[[nodiscard]] bool IsLoopbackAddress(const std::string& address);

// The effective configuration on one line, for the start-up log.
[[nodiscard]] std::string Describe(const ServerConfig& config);

}  // namespace terrain::server
