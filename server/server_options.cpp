#include "server_options.h"

#include <algorithm>
#include <cctype>
#include <string>

namespace terrain::server {
namespace {

// "--max-client-streams" -> "TERRAIN_MAX_CLIENT_STREAMS".
std::string EnvName(const std::string& option) {
    std::string name = "TERRAIN_" + option.substr(2);
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) {
        return c == '-' ? '_' : static_cast<char>(std::toupper(c));
    });
    return name;
}

template <typename T>
CLI::Option* Add(CLI::App& app, const std::string& name, T& value, const std::string& help,
                 const char* group) {
    return app.add_option(name, value, help)
        ->envname(EnvName(name))
        ->capture_default_str()
        ->group(group);
}

}  // namespace

void AddServerOptions(CLI::App& app, ServerConfig& config) {
    constexpr const char* kTerrain = "Terrain";
    constexpr const char* kService = "Service";
    constexpr const char* kSecurity = "Security (docs/security.md)";
    constexpr const char* kLimits = "Limits per client and in all (0: none, where it says so)";
    constexpr const char* kConnections = "Connections (seconds; 0: off)";

    app.add_option("--pack", config.packs,
                   "Serve this pack folder (tf-pack build) as a dataset: [NAME=]PATH, repeatable "
                   "(no NAME: the folder's name)")
        ->envname("TERRAIN_PACK")
        ->group(kTerrain);
    app.add_option("--catalogue", config.catalogue_dir,
                   "Serve every pack folder in this folder, each named by its folder")
        ->envname("TERRAIN_CATALOGUE")
        ->group(kTerrain);
    app.add_option("--default-dataset", config.default_dataset,
                   "The dataset of requests that name none (default: the first --pack, else "
                   "the catalogue's first by name)")
        ->envname("TERRAIN_DEFAULT_DATASET")
        ->group(kTerrain);
    app.add_option("--terrain", config.terrain_path,
                   "Serve this input (any tf-pack input), prepared at start")
        ->envname("TERRAIN_TERRAIN")
        ->group(kTerrain);
    std::string locators;
    for (const std::string& name : ServedLocatorNames()) {
        locators += (locators.empty() ? "" : "|") + name;
    }
    Add(app, "--locator", config.locator,
        "Point-location algorithm: " + locators +
            " (null: no terrain work, the load tests' ceiling)",
        kTerrain);

    Add(app, "--listen", config.listen_address, "Address to listen on, host:port", kService);
    Add(app, "--port-file", config.port_file,
        "Write the bound gRPC port to this file once listening (for --listen HOST:0)", kService);
    Add(app, "--metrics-listen", config.metrics_listen,
        "Prometheus GET /metrics on host:port (\"\" or off: none)", kService);
    constexpr const char* kHttp = "HTTP API (OpenTopoData-compatible, docs/http-api.md)";
    Add(app, "--http-listen", config.http.listen,
        "GET and POST /v1/<dataset>, /health on host:port (\"\" or off: none); the same TLS and "
        "tokens as gRPC",
        kHttp);
    Add(app, "--http-max-locations", config.http.max_locations, "Locations per request", kHttp);
    Add(app, "--http-threads", config.http.threads, "Requests served at once", kHttp);
    Add(app, "--cpus", config.cpus,
        "Run on this many CPUs (0: all); gRPC's worker threads share them", kService);
    Add(app, "--poll-threads", config.poll_threads,
        "Serve every call on this many threads that poll their own completion queues (0: on "
        "gRPC's callback API threads)",
        kService);
    Add(app, "--log-level", config.log_level, "trace, debug, info, warn, error, critical or off",
        kService);
    app.add_flag("!--no-reflection", config.reflection, "Do not offer server reflection")
        ->envname("TERRAIN_NO_REFLECTION")
        ->group(kService);

    Add(app, "--tls-cert", config.tls.cert_file, "PEM certificate (chain): serve TLS", kSecurity);
    Add(app, "--tls-key", config.tls.key_file, "PEM private key of --tls-cert", kSecurity);
    Add(app, "--tls-client-ca", config.tls.client_ca_file,
        "PEM CA certificates: require client certificates signed by them (mTLS)", kSecurity);
    Add(app, "--tokens", config.tokens_file,
        "Bearer tokens file (NAME TOKEN [SCOPES] a line): every call must carry one", kSecurity);
    app.add_flag("--insecure", config.insecure,
                 "Allow plaintext on an address that is not loopback")
        ->envname("TERRAIN_INSECURE")
        ->group(kSecurity);

    Add(app, "--max-batch", config.max_batch_updates,
        "Updates per Follow message and points per QueryHeights", kLimits);
    Add(app, "--max-entities", config.max_entities_per_stream, "Live entities per Follow stream",
        kLimits);
    Add(app, "--max-streams", config.max_streams, "Open Follow streams of the server", kLimits);
    Add(app, "--max-message-bytes", config.max_message_bytes, "Largest message received", kLimits);
    Add(app, "--idle-session-seconds", config.idle_session_seconds,
        "Forget an entity not updated for this long (0: never)", kLimits);
    Add(app, "--idle-stream-seconds", config.idle_stream_seconds,
        "Close a Follow stream that sends nothing for this long (0: never)", kLimits);
    Add(app, "--write-timeout-seconds", config.write_timeout_seconds,
        "Cancel a call whose peer does not take its answer for this long", kLimits);
    Add(app, "--max-path-samples", config.max_path_samples, "Samples of one SamplePath", kLimits);
    Add(app, "--edits-dir", config.edits_dir,
        "Folder of the datasets' edit logs (NAME.edits); default: edits.log in each pack folder",
        kService);
    Add(app, "--edit-feed", config.edit_feed,
        "redis://HOST:PORT: share edits with the other replicas through Redis streams, applied "
        "in their order (docs/bodies-and-edits.md)",
        kService);
    Add(app, "--max-body-extent", config.max_body_extent,
        "Metres from a body's origin to its farthest contact, or its disk's radius", kLimits);
    ClientLimits& l = config.limits;
    Add(app, "--max-client-streams", l.max_client_streams, "Open Follow streams of one client",
        kLimits);
    Add(app, "--max-session-bytes", l.max_session_bytes, "Memory of all entity sessions", kLimits);
    Add(app, "--max-client-session-bytes", l.max_client_session_bytes,
        "Memory of one client's entity sessions", kLimits);
    Add(app, "--max-client-updates-per-second", l.max_client_updates_per_second,
        "Follow updates and query points per second of one client (0: none)", kLimits);
    Add(app, "--max-updates-per-second", l.max_updates_per_second,
        "Of all clients together (0: none)", kLimits);
    Add(app, "--max-client-unary-calls", l.max_client_unary_calls,
        "Concurrent unary calls of one client (unread answers count)", kLimits);
    Add(app, "--max-unary-calls", l.max_unary_calls, "Of all clients together", kLimits);
    Add(app, "--max-answer-bytes", l.max_answer_bytes, "Largest QueryHeights or SamplePath answer",
        kLimits);
    Add(app, "--max-client-pending-bytes", l.max_client_pending_bytes,
        "Answers one client has not read yet, bytes", kLimits);
    Add(app, "--max-pending-bytes", l.max_pending_bytes, "Of all clients together", kLimits);

    ConnectionLimits& c = config.connections;
    Add(app, "--handshake-timeout-seconds", c.handshake_timeout_seconds,
        "From accept to the client's HTTP/2 settings (TLS included)", kConnections);
    Add(app, "--max-connection-idle-seconds", c.max_connection_idle_seconds,
        "Close a connection with no call for this long", kConnections);
    Add(app, "--max-connection-age-seconds", c.max_connection_age_seconds,
        "Close every connection after this long (rebalancing behind a balancer)", kConnections);
    Add(app, "--max-connection-age-grace-seconds", c.max_connection_age_grace_seconds,
        "Calls may finish this long after that", kConnections);
    Add(app, "--keepalive-seconds", c.keepalive_seconds,
        "Ping a connection idle this long; close it when unanswered", kConnections);
    Add(app, "--keepalive-timeout-seconds", c.keepalive_timeout_seconds,
        "How long a ping may go unanswered", kConnections);
    Add(app, "--min-client-ping-seconds", c.min_client_ping_seconds,
        "Clients pinging more often are disconnected", kConnections);
    Add(app, "--max-descriptors", c.max_descriptors,
        "Close new connections while this many descriptors are open (0: the raised limit - 256)",
        kConnections);
}

}  // namespace terrain::server
