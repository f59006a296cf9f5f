#include "server_config.h"

#include <spdlog/common.h>
#include <spdlog/fmt/fmt.h>

#include <algorithm>

#include "edit_feed.h"
#include "metrics.h"
#include "terrain/locators.h"

namespace terrain::server {

std::vector<std::string> ServedLocatorNames() {
    std::vector<std::string> names = AllLocatorNames();
    // Not a name to choose: a pack in the grid layout is served by nas-grid under --locator
    // nas, and a mesh has no grid to answer from.
    std::erase(names, "nas-grid");
    std::erase(names, "grid-cell");  // a benchmark's floor: no sessions, no blocked rule
    names.emplace_back(kNullLocator);
    return names;
}

bool IsLoopbackAddress(const std::string& address) {
    if (address.starts_with("unix:") || address.starts_with("unix-abstract:")) return true;
    std::string host = address;
    if (host.starts_with("ipv4:") || host.starts_with("ipv6:")) host = host.substr(5);
    if (host.starts_with("[")) {
        const size_t close = host.find(']');
        host = close == std::string::npos ? host : host.substr(1, close - 1);
    } else if (const size_t colon = host.rfind(':'); colon != std::string::npos) {
        host = host.substr(0, colon);
    }
    return host == "localhost" || host == "::1" || host.starts_with("127.");
}

namespace {

void ValidateTls(const ServerConfig& config, std::vector<std::string>& problems) {
    const TlsConfig& tls = config.tls;
    if (tls.cert_file.empty() != tls.key_file.empty()) {
        problems.emplace_back("give both --tls-cert and --tls-key, or neither");
    }
    if (!tls.client_ca_file.empty() && !tls.enabled()) {
        problems.emplace_back(
            "--tls-client-ca (client certificates) needs --tls-cert and --tls-key");
    }
    if (!tls.enabled() && !config.insecure && !config.listen_address.empty() &&
        !IsLoopbackAddress(config.listen_address)) {
        problems.push_back(
            fmt::format("--listen {} reaches beyond this machine in plaintext: give --tls-cert and "
                        "--tls-key, or --insecure to allow it (docs/security.md)",
                        config.listen_address));
    }
}

void ValidateLimits(const ServerConfig& config, std::vector<std::string>& problems) {
    const ClientLimits& l = config.limits;
    if (l.max_client_streams == 0) problems.emplace_back("--max-client-streams must be at least 1");
    if (l.max_client_unary_calls == 0 || l.max_unary_calls == 0) {
        problems.emplace_back("--max-client-unary-calls and --max-unary-calls must be at least 1");
    }
    // The token bucket holds one second of updates: a whole message must fit in it.
    for (const auto& [name, rate] :
         {std::pair{"--max-client-updates-per-second", l.max_client_updates_per_second},
          std::pair{"--max-updates-per-second", l.max_updates_per_second}}) {
        if (rate != 0 && rate < config.max_batch_updates) {
            problems.push_back(
                fmt::format("{} {} is below --max-batch {}: a full message could never pass", name,
                            rate, config.max_batch_updates));
        }
    }
    if (l.max_answer_bytes < 4096) problems.emplace_back("--max-answer-bytes must be >= 4096");
    if (l.max_client_pending_bytes < l.max_answer_bytes ||
        l.max_pending_bytes < l.max_client_pending_bytes) {
        problems.emplace_back(
            "--max-answer-bytes <= --max-client-pending-bytes <= --max-pending-bytes must hold");
    }
    if (l.max_client_session_bytes > l.max_session_bytes) {
        problems.emplace_back("--max-client-session-bytes must not exceed --max-session-bytes");
    }
    if (config.write_timeout_seconds == 0) {
        problems.emplace_back("--write-timeout-seconds must be at least 1");
    }
    const ConnectionLimits& c = config.connections;
    if (c.max_descriptors != 0 && c.max_descriptors < 64) {
        problems.emplace_back("--max-descriptors must be 0 (automatic) or at least 64");
    }
    if (c.keepalive_seconds != 0 && c.keepalive_timeout_seconds == 0) {
        problems.emplace_back("--keepalive-timeout-seconds must be at least 1");
    }
}

}  // namespace

std::vector<std::string> Validate(const ServerConfig& config) {
    std::vector<std::string> problems;
    if ((!config.packs.empty() || !config.catalogue_dir.empty()) && !config.terrain_path.empty()) {
        problems.emplace_back("give --pack or --catalogue, or --terrain, not both");
    }
    if (config.listen_address.empty()) problems.emplace_back("--listen is empty");
    if (!config.edit_feed.empty()) {
        if (std::string problem = EditFeed::ProblemWith(config.edit_feed); !problem.empty()) {
            problems.push_back(std::move(problem));
        }
    }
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
    if (!MetricsDisabled(config.http.listen) && config.http.listen.find(':') == std::string::npos) {
        problems.push_back(
            fmt::format("--http-listen '{}' is not host:port (or off)", config.http.listen));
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
    if (!(config.max_body_extent > 0 && config.max_body_extent <= 10'000)) {
        problems.push_back(
            fmt::format("--max-body-extent {} is out of range (0, 10000]", config.max_body_extent));
    }
    if (config.cpus > 4096) problems.emplace_back("--cpus must be at most 4096");
    if (config.poll_threads > 256) problems.emplace_back("--poll-threads must be at most 256");
    if (spdlog::level::from_str(config.log_level) == spdlog::level::off &&
        config.log_level != "off") {
        problems.push_back(fmt::format("unknown log level '{}'", config.log_level));
    }
    ValidateTls(config, problems);
    ValidateLimits(config, problems);
    return problems;
}

std::string Describe(const ServerConfig& config) {
    std::string source;
    for (const std::string& pack : config.packs)
        source += (source.empty() ? "pack " : ", pack ") + pack;
    if (!config.catalogue_dir.empty()) {
        source += (source.empty() ? "catalogue " : ", catalogue ") + config.catalogue_dir;
    }
    if (source.empty()) {
        source = !config.terrain_path.empty() ? "terrain " + config.terrain_path
                                              : std::string("default terrain");
    }
    if (!config.default_dataset.empty()) source += " (default " + config.default_dataset + ")";
    if (!config.edit_feed.empty()) source += ", edit feed " + config.edit_feed;
    const ClientLimits& l = config.limits;
    const ConnectionLimits& c = config.connections;
    const std::string transport = !config.tls.enabled()               ? std::string("plaintext")
                                  : config.tls.client_ca_file.empty() ? std::string("TLS")
                                                                      : std::string("mTLS");
    return fmt::format(
        "{}, listen {} ({}{}), locator {}, max batch {}, max entities/stream {}, max streams {} "
        "({} per client), max message {} B, idle session {} s, idle stream {} s, write timeout "
        "{} s, max path samples {}, max body extent {} m, sessions {} B ({} B per client), "
        "updates/s {} per client "
        "({} in all), unary calls {} per client ({} in all), answers {} B, pending answers {} B "
        "per client ({} B in all), handshake {} s, connection idle {} s, age {} s, keepalive {} "
        "s, descriptors {}, cpus {}, poll threads {}, reflection {}, metrics {}",
        source, config.listen_address, transport, config.tokens_file.empty() ? "" : ", tokens",
        config.locator, config.max_batch_updates, config.max_entities_per_stream,
        config.max_streams, l.max_client_streams, config.max_message_bytes,
        config.idle_session_seconds, config.idle_stream_seconds, config.write_timeout_seconds,
        config.max_path_samples, config.max_body_extent, l.max_session_bytes,
        l.max_client_session_bytes, l.max_client_updates_per_second, l.max_updates_per_second,
        l.max_client_unary_calls, l.max_unary_calls, l.max_answer_bytes, l.max_client_pending_bytes,
        l.max_pending_bytes, c.handshake_timeout_seconds, c.max_connection_idle_seconds,
        c.max_connection_age_seconds, c.keepalive_seconds,
        c.max_descriptors == 0 ? std::string("auto") : std::to_string(c.max_descriptors),
        config.cpus == 0 ? std::string("all") : std::to_string(config.cpus),
        config.poll_threads == 0 ? std::string("gRPC's") : std::to_string(config.poll_threads),
        config.reflection ? "on" : "off",
        MetricsDisabled(config.metrics_listen) ? std::string("off") : config.metrics_listen);
}

}  // namespace terrain::server
