// tf-server: serves a terrain over gRPC (terrain.v1.TerrainService). Every option can also come
// from an environment variable TERRAIN_<NAME> (for containers); the command line wins.
#include <absl/synchronization/mutex.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>
#include <vector>

#include "server.h"
#include "server_config.h"
#include "server_options.h"

namespace {

constexpr int kUsageError = 2;

}  // namespace

int main(int argc, char** argv) {
    terrain::server::ServerConfig config;
    config.metrics_listen = terrain::server::kDefaultMetricsListen;
    CLI::App app{"tf-server: the terrain-height service (gRPC terrain.v1.TerrainService)"};
    terrain::server::AddServerOptions(app, config);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);  // prints help, or the error and a hint
        return code == 0 ? 0 : kUsageError;
    }

    const std::vector<std::string> problems = terrain::server::Validate(config);
    if (!problems.empty()) {
        for (const std::string& problem : problems) {
            std::fprintf(stderr, "tf-server: %s\n", problem.c_str());
        }
        std::fprintf(stderr, "Run with --help for more information.\n");
        return kUsageError;
    }
    // Debian's Abseil checks every mutex acquisition for lock-order cycles (its debug-build
    // default): 4-7% of the server's CPU on single-update messages, in gRPC's own locks.
    absl::SetMutexDeadlockDetectionMode(absl::OnDeadlockCycle::kIgnore);
    spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");
    spdlog::set_level(spdlog::level::from_str(config.log_level));
    spdlog::flush_on(spdlog::level::info);  // a log read by a supervisor or a test is up to date
    return terrain::server::RunServer(config);
}
