// tf-server: serves a terrain over gRPC (terrain.v1.TerrainService). Every option can also come
// from an environment variable TERRAIN_<NAME> (for containers); the command line wins.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>
#include <vector>

#include "server.h"
#include "server_config.h"
#include "terrain/locators.h"

namespace {

constexpr int kUsageError = 2;

}  // namespace

int main(int argc, char** argv) {
    terrain::server::ServerConfig config;
    config.metrics_listen = terrain::server::kDefaultMetricsListen;
    CLI::App app{"tf-server: the terrain-height service (gRPC terrain.v1.TerrainService)"};
    app.add_option("--pack", config.pack_path, "Serve this pack folder (tf-pack build)")
        ->envname("TERRAIN_PACK");
    app.add_option("--terrain", config.terrain_path,
                   "Serve this input (any tf-pack input), prepared at start")
        ->envname("TERRAIN_TERRAIN");
    app.add_option("--listen", config.listen_address, "Address to listen on, host:port")
        ->envname("TERRAIN_LISTEN")
        ->capture_default_str();
    std::string locators;
    for (const std::string& name : terrain::server::ServedLocatorNames()) {
        locators += (locators.empty() ? "" : "|") + name;
    }
    app.add_option("--locator", config.locator,
                   "Point-location algorithm: " + locators +
                       " (null: no terrain work, the load tests' ceiling)")
        ->envname("TERRAIN_LOCATOR")
        ->capture_default_str();
    app.add_option("--max-batch", config.max_batch_updates,
                   "Updates per Follow message and points per QueryHeights")
        ->envname("TERRAIN_MAX_BATCH")
        ->capture_default_str();
    app.add_option("--max-entities", config.max_entities_per_stream,
                   "Live entities per Follow stream")
        ->envname("TERRAIN_MAX_ENTITIES")
        ->capture_default_str();
    app.add_option("--max-streams", config.max_streams, "Open Follow streams of the server")
        ->envname("TERRAIN_MAX_STREAMS")
        ->capture_default_str();
    app.add_option("--max-message-bytes", config.max_message_bytes, "Largest message received")
        ->envname("TERRAIN_MAX_MESSAGE_BYTES")
        ->capture_default_str();
    app.add_option("--idle-session-seconds", config.idle_session_seconds,
                   "Forget an entity not updated for this long (0: never)")
        ->envname("TERRAIN_IDLE_SESSION_SECONDS")
        ->capture_default_str();
    app.add_option("--max-path-samples", config.max_path_samples, "Samples of one SamplePath")
        ->envname("TERRAIN_MAX_PATH_SAMPLES")
        ->capture_default_str();
    app.add_option("--cpus", config.cpus,
                   "Run on this many CPUs (0: all); gRPC's worker threads share them")
        ->envname("TERRAIN_CPUS")
        ->capture_default_str();
    app.add_option("--log-level", config.log_level,
                   "trace, debug, info, warn, error, critical or off")
        ->envname("TERRAIN_LOG_LEVEL")
        ->capture_default_str();
    app.add_option("--metrics-listen", config.metrics_listen,
                   "Prometheus GET /metrics on host:port (\"\" or off: none)")
        ->envname("TERRAIN_METRICS_LISTEN")
        ->capture_default_str();
    app.add_flag("!--no-reflection", config.reflection, "Do not offer server reflection")
        ->envname("TERRAIN_NO_REFLECTION");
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
    spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");
    spdlog::set_level(spdlog::level::from_str(config.log_level));
    return terrain::server::RunServer(config);
}
