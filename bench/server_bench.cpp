// server-bench: what one entity update costs in tf-server. Starts the server in-process on
// 127.0.0.1:0 over the bundled terrain and measures
//  (a) in process, without gRPC: the body of the Follow update path (Locator::Follow on the
//      entity's session, then FillGround into an EntityResult), as the reactor runs it, and
//      what converting a message's positions from a request frame to the source CRS adds per
//      point (longitude/latitude, another UTM zone's CRS, a local east-north-up frame);
//  (b) over loopback: one Follow stream, messages of 1, 100 and 1,000 updates for 256
//      random-waypoint entities at 0.1 mean edge lengths per step, round trip per message.
//  (c) a million sessions: 10 streams of 100,000 entities, every answer checked;
//  (d) 2,000 Follow streams open at once, one entity each;
//  (e) the OpenTopoData-compatible HTTP API: GET /v1/default with 100 locations a request on one
//      keep-alive connection, beside QueryHeights of the same 100 points on gRPC.
// Each timing of (a) and (b) is the median of 5 runs; the whole program takes a few seconds.
#include <grpcpp/grpcpp.h>
#include <httplib.h>
#include <sched.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "server.h"
#include "terrain/frame.h"
#include "terrain/tools/random_waypoint.h"
#include "terrain/v1/terrain.grpc.pb.h"

namespace {

using terrain::Bounds;
using terrain::Vec2;
using Clock = std::chrono::steady_clock;

constexpr int kEntities = 256;
constexpr int kRuns = 5;
constexpr double kStepEdges = 0.1;

// kEntities random-waypoint walkers, each moving `step` a call.
struct Walkers {
    double step;
    std::vector<terrain::tools::RandomWaypointWalker> walkers;

    Walkers(const Bounds& box, double s, uint64_t seed)
        : step(s), walkers(terrain::tools::RandomWaypointWalkers(box, kEntities, seed)) {}
    Vec2 Next(size_t e) { return walkers[e].Step(step); }
};

double Median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

int AvailableCpus() {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof set, &set) != 0) return 0;
    return CPU_COUNT(&set);
}

}  // namespace

int main(int argc, char** argv) {
    using namespace terrain;
    using namespace terrain::server;
    CLI::App app{
        "server-bench: what one entity update costs in tf-server, in process and over "
        "loopback (no options; a few seconds)"};
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 2;
    }
    spdlog::set_level(spdlog::level::warn);  // no stream open/close lines in the table

    ServerConfig config;
    config.listen_address = "127.0.0.1:0";
    config.http.listen = "127.0.0.1:0";
    // One client opens (d)'s 2,000 streams: over the default per-client limit of 1,000.
    config.limits.max_client_streams = 4000;
    std::shared_ptr<const ServedTerrain> served = LoadServedTerrain(config);
    std::unique_ptr<RunningServer> running = BuildServer(config, served);
    const TriangleMesh& mesh = served->terrain.mesh;
    const Bounds box = mesh.bounds();
    const double step = kStepEdges * mesh.mean_edge_length();

    std::printf("server-bench: nproc=%d build=%s terrain=%s triangles=%u locator=%s\n",
                AvailableCpus(), TERRAIN_BUILD_TYPE, TERRAIN_DEFAULT_GRID,
                mesh.surface_triangle_count(), std::string(served->locator->name()).c_str());
    std::printf(
        "%d entities, random-waypoint steps of %.1f mean edge lengths (%.3f units); "
        "median of %d runs\n\n",
        kEntities, kStepEdges, step, kRuns);
    std::printf("%-34s %10s %12s %14s %10s\n", "path", "updates", "ns/update", "updates/s",
                "tests/upd");

    // (a) In process: the reactor's per-update body without gRPC or the session map.
    {
        constexpr int kSteps = 2000;
        std::vector<Session> sessions(kEntities);
        Walkers walkers(box, step, 1);
        std::vector<Vec2> points;
        points.reserve(static_cast<size_t>(kEntities) * kSteps * (kRuns + 1));
        for (int i = 0; i < kEntities * kSteps * (kRuns + 1); ++i) {
            points.push_back(walkers.Next(static_cast<size_t>(i % kEntities)));
        }
        v1::EntityResult result;
        std::vector<double> ns;
        uint64_t tests = 0, updates = 0;
        double sink = 0;
        for (int run = 0; run <= kRuns; ++run) {  // run 0 warms the sessions up
            const size_t base = static_cast<size_t>(run) * kEntities * kSteps;
            const auto start = Clock::now();
            for (size_t i = 0; i < static_cast<size_t>(kEntities) * kSteps; ++i) {
                Session& session = sessions[i % kEntities];
                const LocateResult located = served->locator->Follow(session, points[base + i]);
                FillGround(*served, located, result, &session);
                sink += result.height();
                if (run > 0) tests += located.cost.triangle_tests;
            }
            const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
            if (run > 0) {
                ns.push_back(seconds * 1e9 / (kEntities * kSteps));
                updates += static_cast<uint64_t>(kEntities) * kSteps;
            }
        }
        const double median = Median(ns);
        std::printf("%-34s %10d %12.1f %14.0f %10.2f\n", "in-process Follow+FillGround",
                    kEntities * kSteps, median, 1e9 / median,
                    static_cast<double>(tests) / static_cast<double>(updates));
        if (sink == 42.4242) std::printf(" ");  // keeps the loop's results alive
    }

    // (a') Frames: a message's positions converted to the source CRS in one PROJ call, as
    // FollowStream does, in batches of 1,000 points.
    if (!served->source_crs.wkt.empty()) {
        constexpr size_t kBatch = 1000;
        constexpr size_t kBatches = 200;
        Walkers walkers(box, step, 3);
        std::vector<Vec2> source(kBatch * kBatches);
        for (size_t i = 0; i < source.size(); ++i) source[i] = walkers.Next(i % kEntities);
        const std::vector<Vec2> wgs84 = [&] {
            std::vector<Vec2> lonlat = source;
            geo::TransformFor(served->source_crs, geo::FrameSpec::Crs("EPSG:4326"))
                .FromSource(lonlat);
            return lonlat;
        }();
        struct FrameCase {
            const char* label;
            geo::FrameSpec frame;
        };
        const Vec2 origin = wgs84[0];
        for (const FrameCase& c :
             {FrameCase{"frame EPSG:4326 to source", geo::FrameSpec::Crs("EPSG:4326")},
              FrameCase{"frame EPSG:32617 to source", geo::FrameSpec::Crs("EPSG:32617")},
              FrameCase{"frame local ENU to source",
                        geo::FrameSpec::Local(origin.x, origin.y, 0)}}) {
            const geo::FrameTransform& transform = geo::TransformFor(served->source_crs, c.frame);
            std::vector<Vec2> in_frame = source;
            transform.FromSource(in_frame);
            std::vector<Vec2> batch(kBatch);
            std::vector<double> ns;
            double sink = 0;
            for (int run = 0; run <= kRuns; ++run) {
                const auto start = Clock::now();
                for (size_t b = 0; b < kBatches; ++b) {
                    std::copy_n(in_frame.begin() + static_cast<std::ptrdiff_t>(b * kBatch), kBatch,
                                batch.begin());
                    transform.ToSource(batch);
                    sink += batch[b % kBatch].x;
                }
                const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
                if (run > 0) ns.push_back(seconds * 1e9 / static_cast<double>(source.size()));
            }
            const double median = Median(ns);
            std::printf("%-34s %10zu %12.1f %14.0f %10s\n", c.label, source.size(), median,
                        1e9 / median, "-");
            if (sink == 42.4242) std::printf(" ");
        }
    }

    // (b) Over loopback: one Follow stream, a message of `batch` updates, its answer, repeat.
    auto stub = v1::TerrainService::NewStub(grpc::CreateChannel(
        "127.0.0.1:" + std::to_string(running->port), grpc::InsecureChannelCredentials()));
    struct Case {
        int batch, messages;
    };
    // Sized so that each run takes a few tenths of a second at most.
    for (const Case c : {Case{1, 3000}, Case{100, 300}, Case{1000, 100}}) {
        grpc::ClientContext context;
        auto stream = stub->Follow(&context);
        Walkers walkers(box, step, 2);
        uint64_t sequence = 0;
        size_t next_entity = 0;
        std::vector<double> ns;
        uint64_t tests = 0, updates = 0;
        bool failed = false;
        for (int run = 0; run <= kRuns && !failed; ++run) {  // run 0 opens the sessions
            std::vector<v1::FollowRequest> requests(static_cast<size_t>(c.messages));
            for (v1::FollowRequest& request : requests) {
                for (int u = 0; u < c.batch; ++u) {
                    const size_t e = next_entity;
                    next_entity = (next_entity + 1) % kEntities;
                    const Vec2 p = walkers.Next(e);
                    v1::EntityUpdate& update = *request.add_updates();
                    update.set_entity_id(e);
                    update.set_sequence(sequence++);
                    update.set_x(p.x);
                    update.set_y(p.y);
                }
            }
            v1::FollowResponse response;
            uint64_t run_tests = 0;
            const auto start = Clock::now();
            for (const v1::FollowRequest& request : requests) {
                if (!stream->Write(request) || !stream->Read(&response) ||
                    response.results_size() != c.batch) {
                    failed = true;
                    break;
                }
                for (const v1::EntityResult& r : response.results()) run_tests += r.tests();
            }
            const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
            if (run > 0) {
                ns.push_back(seconds * 1e9 / (static_cast<double>(c.messages) * c.batch));
                tests += run_tests;
                updates += static_cast<uint64_t>(c.messages) * static_cast<uint64_t>(c.batch);
            }
        }
        stream->WritesDone();
        const grpc::Status status = stream->Finish();
        if (failed || !status.ok()) {
            std::printf("loopback batch %d: stream failed: %s\n", c.batch,
                        status.error_message().c_str());
            return 1;
        }
        const double median = Median(ns);
        const std::string label = "loopback Follow, " + std::to_string(c.batch) + " upd/message";
        std::printf("%-34s %10d %12.1f %14.0f %10.2f\n", label.c_str(), c.messages * c.batch,
                    median, 1e9 / median,
                    static_cast<double>(tests) / static_cast<double>(updates));
    }
    // (c) Scale: a million sessions in all, 10 streams of 100,000 entities each (the default
    // per-stream limit), every entity updated twice in messages of 1,000; every answer checked.
    {
        constexpr int kStreams = 10, kPerStream = 100'000, kBatch = 1000, kRounds = 2;
        auto resident = [] {
            long pages = 0, rss = 0;
            if (FILE* f = std::fopen("/proc/self/statm", "r")) {
                if (std::fscanf(f, "%ld %ld", &pages, &rss) != 2) rss = 0;
                std::fclose(f);
            }
            return static_cast<double>(rss) * 4096.0;
        };
        const double before = resident();
        std::vector<std::thread> threads;
        std::vector<uint64_t> answered(kStreams, 0);
        std::vector<int> ok(kStreams, 0);
        std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
        using Stream = grpc::ClientReaderWriter<v1::FollowRequest, v1::FollowResponse>;
        std::vector<std::unique_ptr<Stream>> streams;
        for (int t = 0; t < kStreams; ++t) {
            contexts.push_back(std::make_unique<grpc::ClientContext>());
            streams.push_back(stub->Follow(contexts.back().get()));
        }
        double peak = before;
        const auto start = Clock::now();
        for (int t = 0; t < kStreams; ++t) {
            threads.emplace_back([&, t] {
                std::mt19937_64 rng(100 + static_cast<uint64_t>(t));
                std::uniform_real_distribution<double> ux(box.min_x, box.max_x),
                    uy(box.min_y, box.max_y);
                v1::FollowResponse response;
                bool good = true;
                for (int round = 0; round < kRounds && good; ++round) {
                    for (int first = 0; first < kPerStream && good; first += kBatch) {
                        v1::FollowRequest request;
                        for (int e = first; e < first + kBatch; ++e) {
                            v1::EntityUpdate& u = *request.add_updates();
                            u.set_entity_id(static_cast<uint64_t>(e));
                            u.set_sequence(static_cast<uint64_t>(round));
                            u.set_x(ux(rng));
                            u.set_y(uy(rng));
                        }
                        good = streams[static_cast<size_t>(t)]->Write(request) &&
                               streams[static_cast<size_t>(t)]->Read(&response) &&
                               response.results_size() == kBatch;
                        for (int i = 0; good && i < kBatch; ++i)
                            good = response.results(i).entity_id() ==
                                       static_cast<uint64_t>(first + i) &&
                                   response.results(i).sequence() == static_cast<uint64_t>(round);
                        if (good) answered[static_cast<size_t>(t)] += kBatch;
                    }
                }
                ok[static_cast<size_t>(t)] = good ? 1 : 0;
            });
        }
        for (std::thread& th : threads) th.join();
        const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
        peak = std::max(peak, resident());  // the sessions are still open here
        uint64_t total = 0;
        bool all_ok = true;
        for (int t = 0; t < kStreams; ++t) {
            total += answered[static_cast<size_t>(t)];
            all_ok = all_ok && ok[static_cast<size_t>(t)] == 1;
        }
        for (auto& st : streams) {
            st->WritesDone();
            (void)st->Finish();
        }
        std::printf(
            "\nscale: %d streams x %d entities = %d sessions, %d rounds in messages of %d: "
            "%llu of %llu updates answered in order (%s), %.2f s, %.0f updates/s, "
            "resident memory +%.0f MB (%.0f B per session, server and client together)\n",
            kStreams, kPerStream, kStreams * kPerStream, kRounds, kBatch,
            static_cast<unsigned long long>(total),
            static_cast<unsigned long long>(uint64_t{kStreams} * kPerStream * kRounds),
            all_ok ? "ok" : "FAILED", seconds, static_cast<double>(total) / seconds,
            (peak - before) / 1e6, (peak - before) / (kStreams * kPerStream));
        if (!all_ok) return 1;
    }
    // (d) Many streams: 2,000 Follow streams open at once (a VR room per stream, one entity
    // each), served by the server's few threads; 20 rounds of one update per stream.
    {
        constexpr int kThreads = 10, kPerThread = 200, kSteps = 20;
        std::vector<std::thread> threads;
        std::vector<uint64_t> answered(kThreads, 0);
        const auto start = Clock::now();
        for (int t = 0; t < kThreads; ++t) {
            threads.emplace_back([&, t] {
                using Stream = grpc::ClientReaderWriter<v1::FollowRequest, v1::FollowResponse>;
                std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
                std::vector<std::unique_ptr<Stream>> mine;
                for (int i = 0; i < kPerThread; ++i) {
                    contexts.push_back(std::make_unique<grpc::ClientContext>());
                    mine.push_back(stub->Follow(contexts.back().get()));
                }
                Walkers walkers(box, step, 200 + static_cast<uint64_t>(t));
                v1::FollowResponse response;
                for (int s = 0; s < kSteps; ++s) {
                    for (int i = 0; i < kPerThread; ++i) {  // every stream's update first...
                        const Vec2 p = walkers.Next(static_cast<size_t>(i % kEntities));
                        v1::FollowRequest request;
                        v1::EntityUpdate& u = *request.add_updates();
                        u.set_entity_id(1);
                        u.set_sequence(static_cast<uint64_t>(s));
                        u.set_x(p.x);
                        u.set_y(p.y);
                        if (!mine[static_cast<size_t>(i)]->Write(request)) return;
                    }
                    for (int i = 0; i < kPerThread; ++i) {  // ...then every answer
                        if (!mine[static_cast<size_t>(i)]->Read(&response) ||
                            response.results_size() != 1 ||
                            response.results(0).sequence() != static_cast<uint64_t>(s))
                            return;
                        ++answered[static_cast<size_t>(t)];
                    }
                }
                for (auto& st : mine) {
                    st->WritesDone();
                    (void)st->Finish();
                }
            });
        }
        for (std::thread& th : threads) th.join();
        const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
        uint64_t total = 0;
        for (uint64_t a : answered) total += a;
        const uint64_t expected = uint64_t{kThreads} * kPerThread * kSteps;
        std::printf(
            "streams: %d Follow streams open at once, %d rounds of one update each: %llu "
            "of %llu answered in order (%s), %.2f s with opening, %.0f updates/s\n",
            kThreads * kPerThread, kSteps, static_cast<unsigned long long>(total),
            static_cast<unsigned long long>(expected), total == expected ? "ok" : "FAILED", seconds,
            static_cast<double>(total) / seconds);
        if (total != expected) return 1;
    }
    // (e) HTTP against gRPC, 100 points a request, one connection, request after request.
    {
        constexpr int kPoints = 100;
        constexpr int kRequests = 400;
        Walkers walkers(box, step * 50, 4);
        std::vector<Vec2> lonlat(kPoints);
        for (size_t i = 0; i < lonlat.size(); ++i) lonlat[i] = walkers.Next(i % kEntities);
        geo::TransformFor(served->source_crs, geo::FrameSpec::Crs("EPSG:4326")).FromSource(lonlat);
        std::string locations;
        v1::QueryHeightsRequest query;
        query.mutable_frame()->set_crs("EPSG:4326");
        for (const Vec2 p : lonlat) {
            char pair[64];
            std::snprintf(pair, sizeof pair, "%s%.7f,%.7f", locations.empty() ? "" : "|", p.y, p.x);
            locations += pair;
            v1::Point2& q = *query.add_points();
            q.set_x(p.x);
            q.set_y(p.y);
        }
        const std::string path = "/v1/default?locations=" + locations;
        httplib::Client http("127.0.0.1", running->http_port);
        http.set_keep_alive(true);
        http.set_tcp_nodelay(true);
        auto unary = v1::TerrainService::NewStub(grpc::CreateChannel(
            "127.0.0.1:" + std::to_string(running->port), grpc::InsecureChannelCredentials()));
        std::vector<double> http_rates, grpc_rates;
        for (int run = 0; run <= kRuns; ++run) {
            auto start = Clock::now();
            for (int i = 0; i < kRequests; ++i) {
                const auto response = http.Get(path);
                if (!response || response->status != 200) {
                    std::printf("HTTP API: request failed\n");
                    return 1;
                }
            }
            const double http_seconds = std::chrono::duration<double>(Clock::now() - start).count();
            start = Clock::now();
            for (int i = 0; i < kRequests; ++i) {
                grpc::ClientContext context;
                v1::QueryHeightsResponse response;
                if (!unary->QueryHeights(&context, query, &response).ok()) {
                    std::printf("QueryHeights failed\n");
                    return 1;
                }
            }
            const double grpc_seconds = std::chrono::duration<double>(Clock::now() - start).count();
            if (run == 0) continue;  // warms both up
            http_rates.push_back(kRequests * kPoints / http_seconds);
            grpc_rates.push_back(kRequests * kPoints / grpc_seconds);
        }
        const double http_rate = Median(http_rates), grpc_rate = Median(grpc_rates);
        std::printf("\n%-34s %10d %12.1f %14.0f\n", "HTTP GET /v1, 100 lat,lng/request",
                    kRequests * kPoints, 1e9 / http_rate, http_rate);
        std::printf("%-34s %10d %12.1f %14.0f\n", "gRPC QueryHeights, 100 points",
                    kRequests * kPoints, 1e9 / grpc_rate, grpc_rate);
        std::printf("HTTP API: %.2f of QueryHeights' points per second (one connection, in turn)\n",
                    http_rate / grpc_rate);
    }
    running->Shutdown(std::chrono::milliseconds(1000));
    return 0;
}
