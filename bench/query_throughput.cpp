// tf-query-bench: QueryHeights throughput from the C++ client against running servers, points
// sent as rows (Point2) or as packed columns (PointColumns), each beside the null service
// (tf-server --locator null) run the same way. Callers on their own connections send batches
// back to back for --seconds; the table gives points answered per second and the median batch
// time. Exits 1 when any call fails.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "terrain/client/channel.h"
#include "terrain/client/terrain_client.h"

namespace {

using Clock = std::chrono::steady_clock;
using terrain::client::TerrainClient;

struct Run {
    std::string target, wire;
    double points_per_s = 0;
    double median_batch_us = 0;
    uint64_t calls = 0, failures = 0;
};

std::shared_ptr<grpc::Channel> OwnChannel(const std::string& target) {
    terrain::client::ChannelOptions options;
    options.own_connection = true;
    options.max_receive_message_bytes = 64 << 20;
    return terrain::client::MakeChannel(target, options);
}

Run Measure(const std::string& target, bool columns, uint32_t callers, uint32_t batch,
            double seconds) {
    const TerrainClient probe(OwnChannel(target));
    const terrain::v1::GetTerrainInfoResponse info = probe.Info();
    // Points inside the bounds, a fresh set per caller.
    std::vector<std::vector<double>> xs(callers), ys(callers);
    std::vector<std::vector<terrain::client::Point>> rows(callers);
    for (uint32_t c = 0; c < callers; ++c) {
        std::mt19937_64 rng(c + 1);
        std::uniform_real_distribution<double> ux(info.min_x(), info.max_x()),
            uy(info.min_y(), info.max_y());
        for (uint32_t i = 0; i < batch; ++i) {
            xs[c].push_back(ux(rng));
            ys[c].push_back(uy(rng));
            rows[c].push_back({xs[c].back(), ys[c].back()});
        }
    }
    std::atomic<uint64_t> points{0}, calls{0}, failures{0};
    std::vector<std::vector<double>> batch_us(callers);
    const Clock::time_point start = Clock::now();
    const Clock::time_point warm = start + std::chrono::milliseconds(500);
    const Clock::time_point end =
        warm + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
    std::vector<std::thread> threads;
    for (uint32_t c = 0; c < callers; ++c) {
        threads.emplace_back([&, c] {
            const TerrainClient client(OwnChannel(target));
            while (Clock::now() < end) {
                const Clock::time_point began = Clock::now();
                try {
                    size_t answered = 0;
                    if (columns) {
                        answered = static_cast<size_t>(
                            client.QueryHeightColumns(xs[c], ys[c]).height_size());
                    } else {
                        answered = static_cast<size_t>(client.QueryHeights(rows[c]).results_size());
                    }
                    if (answered != batch) ++failures;
                } catch (const std::exception& e) {
                    if (failures++ == 0) std::fprintf(stderr, "tf-query-bench: %s\n", e.what());
                    continue;
                }
                const Clock::time_point done = Clock::now();
                if (began >= warm && done <= end) {
                    points += batch;
                    ++calls;
                    batch_us[c].push_back(
                        std::chrono::duration<double, std::micro>(done - began).count());
                }
            }
        });
    }
    for (std::thread& t : threads) t.join();
    std::vector<double> all;
    for (const auto& v : batch_us) all.insert(all.end(), v.begin(), v.end());
    Run run{target, columns ? "columns" : "rows"};
    run.points_per_s = static_cast<double>(points) / seconds;
    run.calls = calls;
    run.failures = failures;
    if (!all.empty()) {
        std::nth_element(all.begin(), all.begin() + static_cast<long>(all.size() / 2), all.end());
        run.median_batch_us = all[all.size() / 2];
    }
    return run;
}

}  // namespace

int main(int argc, char** argv) {
    std::string server = "127.0.0.1:50051", null_server;
    uint32_t callers = 4, batch = 5000;
    double seconds = 5;
    std::vector<std::string> wires{"rows", "columns"};
    bool json = false;
    CLI::App app{"tf-query-bench: QueryHeights throughput, rows against packed columns"};
    app.add_option("--server", server, "The service, host:port")->capture_default_str();
    app.add_option("--null-server", null_server,
                   "The null service (tf-server --locator null), run the same way");
    app.add_option("--callers", callers, "Concurrent callers, each its own connection")
        ->check(CLI::Range(1u, 256u))
        ->capture_default_str();
    app.add_option("--batch", batch, "Points per call (at most the server's max_batch_updates)")
        ->check(CLI::Range(1u, 1'000'000u))
        ->capture_default_str();
    app.add_option("--seconds", seconds, "Measured seconds per run (after 0.5 s warm-up)")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--wire", wires, "Shapes to run: rows, columns")
        ->check(CLI::IsMember({"rows", "columns"}))
        ->capture_default_str();
    app.add_flag("--json", json, "One JSON object instead of a table");
    CLI11_PARSE(app, argc, argv);

    std::vector<Run> runs;
    try {
        for (const std::string& wire : wires) {
            if (!null_server.empty()) {
                runs.push_back(Measure(null_server, wire == "columns", callers, batch, seconds));
            }
            runs.push_back(Measure(server, wire == "columns", callers, batch, seconds));
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "tf-query-bench: %s\n", e.what());
        return 1;
    }
    uint64_t failures = 0;
    for (const Run& r : runs) failures += r.failures;
    if (json) {
        nlohmann::json out = {{"callers", callers}, {"batch", batch}, {"seconds", seconds}};
        for (const Run& r : runs) {
            out["runs"].push_back({{"target", r.target},
                                   {"wire", r.wire},
                                   {"service", r.target == null_server ? "null" : "service"},
                                   {"points_per_s", r.points_per_s},
                                   {"median_batch_us", r.median_batch_us},
                                   {"calls", r.calls},
                                   {"failures", r.failures}});
        }
        std::printf("%s\n", out.dump(2).c_str());
    } else {
        std::printf("QueryHeights: %u callers, %u points per call, %.1f s each\n", callers, batch,
                    seconds);
        std::printf("%-8s %-8s %14s %16s %8s %9s\n", "wire", "server", "points/s", "median call us",
                    "calls", "failures");
        for (const Run& r : runs) {
            std::printf("%-8s %-8s %14.0f %16.1f %8llu %9llu\n", r.wire.c_str(),
                        r.target == null_server ? "null" : "service", r.points_per_s,
                        r.median_batch_us, static_cast<unsigned long long>(r.calls),
                        static_cast<unsigned long long>(r.failures));
        }
    }
    return failures == 0 ? 0 : 1;
}
