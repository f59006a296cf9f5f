// Building, running and stopping tf-server: BuildServer for tests (any port, in-process),
// RunServer for main (descriptor limits, signals, graceful shutdown).
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>

#include "admin_service.h"
#include "call_pollers.h"
#include "catalogue.h"
#include "health_service.h"
#include "http_api.h"
#include "metrics.h"
#include "reloader.h"
#include "served_terrain.h"
#include "server_config.h"
#include "terrain_service.h"

namespace terrain::server {

struct RunningServer {
    // Declared first so that they are destroyed last: the server must stop before its services
    // (and a reload's thread, which answers a Reload call, before the catalogue it swaps).
    std::unique_ptr<TerrainServiceImpl> service;
    std::unique_ptr<Reloader> reloader;
    // --edit-feed: edits shared with the other replicas; null without one. Stopped before the
    // server, so that edits waiting for it are answered.
    std::unique_ptr<EditFeed> feed;
    std::unique_ptr<AdminServiceImpl> admin;
    // --poll-threads N: every call on our own polled queues, health checks included; both null
    // on the callback API (gRPC's default health service then). Stopped once the server has
    // shut down, destroyed after it (the server uses the queues and the health service).
    std::unique_ptr<HealthService> health;
    std::unique_ptr<CallPollers> pollers;
    // The HTTP API on config.http.listen; null when that is off. Answers from `service`'s
    // catalogue and accounts, so it stops before them.
    std::unique_ptr<HttpApi> http;
    // GET /metrics on config.metrics_listen; null when that is off. Reads service's counters.
    std::unique_ptr<MetricsEndpoint> metrics;
    std::unique_ptr<grpc::Server> server;
    int port = 0;          // the bound port (config.listen_address may ask for port 0)
    int metrics_port = 0;  // the metrics endpoint's bound port; 0 when off
    int http_port = 0;     // the HTTP API's bound port; 0 when off

    RunningServer() = default;
    RunningServer(const RunningServer&) = delete;
    RunningServer& operator=(const RunningServer&) = delete;
    ~RunningServer();

    // Health NOT_SERVING, then refuse new calls and let the running ones finish until
    // `deadline` from now (after which they are cancelled), then stop the metrics endpoint
    // (it answers during the drain). Idempotent.
    void Shutdown(std::chrono::milliseconds deadline);
};

// Serves `catalogue` as `config` says (listen address, credentials, tokens, limits, metrics
// endpoint; --cpus and the descriptor cap are tf-server's, in RunServer); a reload rereads the
// datasets `config` names. Throws std::runtime_error when the address or the metrics address
// cannot be bound (a port in use included), or a TLS or tokens file is unusable.
[[nodiscard]] std::unique_ptr<RunningServer> BuildServer(
    const ServerConfig& config, std::shared_ptr<const Catalogue> catalogue);
// One terrain, as the dataset "default" (tests and benchmarks).
[[nodiscard]] std::unique_ptr<RunningServer> BuildServer(
    const ServerConfig& config, std::shared_ptr<const ServedTerrain> served);

// tf-server's life: loads the terrain, serves until SIGTERM or SIGINT, shuts down gracefully.
// Signals: SIGTERM and SIGINT drain (up to 5 s); SIGQUIT stops at once, cancelling calls;
// SIGHUP reloads the datasets (as TerrainAdmin.Reload does); SIGUSR1 logs the server's state;
// SIGUSR2 is ignored. A stop signal while the terrain loads exits at once (status 1).
// `config` must be valid. Returns the exit code: 0, or 1 when the terrain or address fails.
int RunServer(const ServerConfig& config);

}  // namespace terrain::server
