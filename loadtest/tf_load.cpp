// tf-load: drives tf-server with random-waypoint entities over Follow streams and reports
// throughput, round-trip latency percentiles, and every lost, duplicated or out-of-order
// answer. With --null-server it runs the same load against the null service first (tf-server
// --locator null: the same server with no terrain work) and reports the service's throughput as
// a ratio of that ceiling. Exits 1 when any answer is wrong, lost, duplicated or out of order.
#include <absl/synchronization/mutex.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <optional>
#include <string>

#include "load_report_format.h"
#include "load_run.h"
#include "terrain/tools/connection_options.h"

int main(int argc, char** argv) {
    using terrain::load::LoadSpec;
    LoadSpec spec;
    std::string server = "127.0.0.1:50051", null_server, label = "load", mode = "open";
    double count = 0;
    bool json = false;
    CLI::App app{"tf-load: load test of tf-server's Follow streams"};
    app.add_option("--server", server, "The service, host:port")
        ->envname("TERRAIN_SERVER")
        ->capture_default_str();
    app.add_option(
        "--null-server", null_server,
        "The null service (tf-server --locator null), host:port: the ceiling, run first");
    app.add_option("--entities", spec.entities, "Entities in all")->capture_default_str();
    app.add_option("--streams", spec.streams, "Follow streams (each its own connection)")
        ->capture_default_str();
    app.add_option("--rate", spec.rate_hz,
                   "Updates per entity per second (closed loop: 0 sends as fast as answered)")
        ->capture_default_str();
    app.add_option("--speed", spec.speed, "Walking speed, plan units per second")
        ->capture_default_str();
    app.add_option("--batch", spec.batch,
                   "Updates per message (0: a stream's whole tick in one message)")
        ->capture_default_str();
    std::string wire = "rows";
    app.add_option("--wire", wire, "Follow messages as rows (EntityUpdate) or packed columns")
        ->check(CLI::IsMember({"rows", "columns"}))
        ->capture_default_str();
    std::vector<double> contacts;
    app.add_option("--contacts", contacts,
                   "Every entity a body (a vehicle) on these contact points, X Y X Y ... in "
                   "metres, x forward along its travel, y to its left (rows only)")
        ->delimiter(' ')
        ->allow_extra_args(false);
    app.add_option("--edit-every", spec.edit_every_s,
                   "Edit the terrain every this many seconds (EditTerrain, an admin token): each "
                   "answer is checked against the version it names (rows, --check-pack)");
    app.add_option("--duration", spec.duration_s, "Seconds of sending, warm-up included")
        ->capture_default_str();
    app.add_option("--count", count, "Stop after this many updates sent (instead of --duration)");
    app.add_option("--warmup", spec.warmup_s, "Seconds that count for correctness only")
        ->capture_default_str();
    app.add_option("--mode", mode, "open (sent on schedule) or closed (after the last answer)")
        ->check(CLI::IsMember({"open", "closed"}))
        ->capture_default_str();
    app.add_option("--check-pack", spec.check_pack,
                   "The served pack: check a sample of heights against it");
    app.add_option("--check-every", spec.check_every, "Check every n-th entity (0: none)")
        ->capture_default_str();
    app.add_option("--seed", spec.seed, "Random seed of the walks")->capture_default_str();
    app.add_option("--flush-timeout", spec.flush_timeout_s,
                   "Seconds to wait for the last answers after sending")
        ->capture_default_str();
    app.add_option("--stream-lifetime", spec.stream_lifetime_s,
                   "Churn: reopen each stream after a random lifetime of this mean, seconds")
        ->capture_default_str();
    app.add_option("--entity-churn", spec.entity_churn_per_s,
                   "Churn: release and replace this fraction of the entities per second")
        ->capture_default_str();
    app.add_option("--answer-timeout", spec.answer_timeout_s,
                   "Cancel and resend a stream unanswered this long, seconds (0: never)")
        ->capture_default_str();
    app.add_option("--label", label, "Scenario name in the output")->capture_default_str();
    app.add_flag("--json", json, "One JSON object instead of a table");
    terrain::tools::ConnectionFlags connection;
    terrain::tools::AddConnectionOptions(app, connection);
    CLI11_PARSE(app, argc, argv);
    // As tf-server: Debian's Abseil checks lock order on every lock of gRPC's (its debug
    // default), which the generator, sharing the server's cores, should not pay.
    absl::SetMutexDeadlockDetectionMode(absl::OnDeadlockCycle::kIgnore);
    spec.closed_loop = mode == "closed";
    spec.columns = wire == "columns";
    if (contacts.size() % 2 != 0) {
        std::fprintf(stderr, "tf-load: --contacts takes X Y pairs, not %zu numbers\n",
                     contacts.size());
        return 2;
    }
    for (size_t i = 0; i + 1 < contacts.size(); i += 2) {
        spec.contacts.push_back({contacts[i], contacts[i + 1]});
    }
    if (!spec.contacts.empty() && spec.columns) {
        std::fprintf(stderr, "tf-load: bodies (--contacts) update in rows, not --wire columns\n");
        return 2;
    }
    if (count > 0) {
        spec.max_updates = static_cast<uint64_t>(count);
        if (app.count("--duration") == 0) spec.duration_s = 1e6;  // the count decides
    }

    try {
        spec.security = terrain::tools::ChannelSecurityFrom(connection);
        std::optional<terrain::load::LoadReport> ceiling;
        if (!null_server.empty()) ceiling = terrain::load::RunLoad(null_server, spec);
        const terrain::load::LoadReport service = terrain::load::RunLoad(server, spec);
        if (ceiling && ceiling->locator != "null") {
            std::fprintf(stderr, "tf-load: --null-server %s serves locator '%s', not 'null'\n",
                         null_server.c_str(), ceiling->locator.c_str());
            return 1;
        }
        const std::string out = json ? terrain::load::FormatJson(label, spec, service, ceiling)
                                     : terrain::load::FormatTable(label, spec, service, ceiling);
        // Flushed here, not at exit: a report piped to a file must be whole even if something
        // after main fails, and a write error (a full disk) is an error.
        if (std::fputs(out.c_str(), stdout) < 0 || std::fflush(stdout) != 0) {
            std::fprintf(stderr, "tf-load: cannot write the report: %s\n", std::strerror(errno));
            return 1;
        }
        const bool correct = service.Correct() && (!ceiling || ceiling->Correct());
        if (!correct) {
            std::fprintf(stderr,
                         "tf-load: answers were lost, duplicated, out of order or wrong (see "
                         "above)\n");
        }
        return correct ? 0 : 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "tf-load: %s\n", e.what());
        return 1;
    }
}
