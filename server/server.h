// Building, running and stopping tf-server: BuildServer for tests (any port, in-process),
// RunServer for main (descriptor limits, signals, graceful shutdown).
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>

#include "metrics.h"
#include "served_terrain.h"
#include "server_config.h"
#include "terrain_service.h"

namespace terrain::server {

struct RunningServer {
    // Declared first so that it is destroyed last: the server must stop before its service.
    std::unique_ptr<TerrainServiceImpl> service;
    // GET /metrics on config.metrics_listen; null when that is off. Reads service's counters.
    std::unique_ptr<MetricsEndpoint> metrics;
    std::unique_ptr<grpc::Server> server;
    int port = 0;          // the bound port (config.listen_address may ask for port 0)
    int metrics_port = 0;  // the metrics endpoint's bound port; 0 when off

    RunningServer() = default;
    RunningServer(const RunningServer&) = delete;
    RunningServer& operator=(const RunningServer&) = delete;
    ~RunningServer();

    // Health NOT_SERVING, then refuse new calls and let the running ones finish until
    // `deadline` from now (after which they are cancelled), then stop the metrics endpoint
    // (it answers during the drain). Idempotent.
    void Shutdown(std::chrono::milliseconds deadline);
};

// Serves `served` as `config` says (listen address, credentials, tokens, limits, metrics
// endpoint; --cpus and the descriptor cap are tf-server's, in RunServer). Throws
// std::runtime_error when the address or the metrics address cannot be bound (a port in use
// included), or a TLS or tokens file is unusable.
[[nodiscard]] std::unique_ptr<RunningServer> BuildServer(
    const ServerConfig& config, std::shared_ptr<const ServedTerrain> served);

// tf-server's life: loads the terrain, serves until SIGTERM or SIGINT, shuts down gracefully.
// Signals: SIGTERM and SIGINT drain (up to 5 s); SIGQUIT stops at once, cancelling calls;
// SIGHUP is logged and ignored (reloading comes later); SIGUSR1 logs the server's state;
// SIGUSR2 is ignored. A stop signal while the terrain loads exits at once (status 1).
// `config` must be valid. Returns the exit code: 0, or 1 when the terrain or address fails.
int RunServer(const ServerConfig& config);

}  // namespace terrain::server
