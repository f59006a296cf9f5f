#include "server_config.h"

#include <spdlog/common.h>
#include <spdlog/fmt/fmt.h>

#include <algorithm>

#include "metrics.h"
#include "terrain/locators.h"

namespace terrain::server {

std::vector<std::string> ServedLocatorNames() {
    std::vector<std::string> names = AllLocatorNames();
    names.emplace_back(kNullLocator);
    return names;
}

std::vector<std::string> Validate(const ServerConfig& config) {
    std::vector<std::string> problems;
    if (!config.pack_path.empty() && !config.terrain_path.empty()) {
        problems.emplace_back("give --pack or --terrain, not both");
    }
    if (config.listen_address.empty()) problems.emplace_back("--listen is empty");
    const std::vector<std::string> names = ServedLocatorNames();
    if (std::find(names.begin(), names.end(), config.locator) == names.end()) {
        std::string known;
        for (const std::string& name : names) known += (known.empty() ? "" : ", ") + name;
        problems.push_back(fmt::format("unknown locator '{}' (one of: {})", config.locator, known));
    }
    if (config.max_streams == 0) problems.emplace_back("--max-streams must be at least 1");
    if (!MetricsDisabled(config.metrics_listen) &&
        config.metrics_listen.find(':') == std::string::npos) {
        problems.push_back(
            fmt::format("--metrics-listen '{}' is not host:port (or off)", config.metrics_listen));
    }
    if (config.max_batch_updates == 0) problems.emplace_back("--max-batch must be at least 1");
    if (config.max_entities_per_stream == 0) {
        problems.emplace_back("--max-entities must be at least 1");
    }
    // Below a few KiB not even a small batch fits; gRPC takes the size as a signed int.
    if (config.max_message_bytes < 4096 || config.max_message_bytes > (1u << 31) - 1) {
        problems.push_back(fmt::format("--max-message-bytes {} is out of range [4096, 2^31)",
                                       config.max_message_bytes));
    }
    if (config.max_path_samples < 2) problems.emplace_back("--max-path-samples must be >= 2");
    if (config.cpus > 4096) problems.emplace_back("--cpus must be at most 4096");
    if (spdlog::level::from_str(config.log_level) == spdlog::level::off &&
        config.log_level != "off") {
        problems.push_back(fmt::format("unknown log level '{}'", config.log_level));
    }
    return problems;
}

std::string Describe(const ServerConfig& config) {
    const std::string source = !config.pack_path.empty()      ? "pack " + config.pack_path
                               : !config.terrain_path.empty() ? "terrain " + config.terrain_path
                                                              : std::string("default terrain");
    return fmt::format(
        "{}, listen {}, locator {}, max batch {}, max entities/stream {}, max streams {}, "
        "max message {} B, idle session {} s, max path samples {}, cpus {}, reflection {}, "
        "metrics {}",
        source, config.listen_address, config.locator, config.max_batch_updates,
        config.max_entities_per_stream, config.max_streams, config.max_message_bytes,
        config.idle_session_seconds, config.max_path_samples,
        config.cpus == 0 ? std::string("all") : std::to_string(config.cpus),
        config.reflection ? "on" : "off",
        MetricsDisabled(config.metrics_listen) ? std::string("off") : config.metrics_listen);
}

}  // namespace terrain::server
