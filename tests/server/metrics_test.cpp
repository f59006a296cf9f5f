// The Prometheus endpoint (scraped over a raw socket), on in-process servers on loopback ports.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <thread>

#include "server.h"
#include "server_test_support.h"
#include "terrain/v1/terrain.grpc.pb.h"

namespace terrain::server {
namespace {

using testkit::HttpGet;
using testkit::Sample;
using testkit::ScrapeUntil;
using testkit::Start;
using testkit::Update;

std::unique_ptr<v1::TerrainService::Stub> StubFor(const RunningServer& running) {
    return testkit::StubFor(running.port);
}

TEST(MetricsTest, TheEndpointCountsFollowUpdatesByStatusAndGaugesStreamsAndSessions) {
    ServerConfig config;
    config.metrics_listen = "127.0.0.1:0";
    auto running = Start(config);
    ASSERT_GT(running->metrics_port, 0);
    const int port = running->metrics_port;
    auto stub = StubFor(*running);

    grpc::ClientContext context;
    auto stream = stub->Follow(&context);
    v1::FollowResponse response;
    // Message 1: three entities on the ground. Message 2: one of them again, a NaN and one off
    // the terrain (200 m x 200 m, from the origin). Message 3: entity 1 released.
    v1::FollowRequest request;
    for (uint64_t e = 1; e <= 3; ++e) {
        *request.add_updates() = Update(e, 1, 10.0 * static_cast<double>(e), 50);
    }
    ASSERT_TRUE(stream->Write(request));
    ASSERT_TRUE(stream->Read(&response));
    request.Clear();
    *request.add_updates() = Update(1, 2, 12, 51);
    *request.add_updates() = Update(4, 1, std::nan(""), 5);
    *request.add_updates() = Update(5, 1, 500, 5);
    ASSERT_TRUE(stream->Write(request));
    ASSERT_TRUE(stream->Read(&response));
    request.Clear();
    request.add_released_entity_ids(1);
    ASSERT_TRUE(stream->Write(request));
    ASSERT_TRUE(stream->Read(&response));

    // Three messages; the third's latency is observed once its write completes on the server.
    std::string scrape = ScrapeUntil(port, [](const std::string& s) {
        return Sample(s, "terrain_message_latency_seconds_count") == 3;
    });
    EXPECT_NE(scrape.find("HTTP/1.1 200 OK\r\n"), std::string::npos) << scrape;
    EXPECT_NE(scrape.find("Content-Type: text/plain"), std::string::npos);
    EXPECT_NE(scrape.find("# TYPE terrain_updates_total counter"), std::string::npos);
    EXPECT_NE(scrape.find("# TYPE terrain_update_latency_seconds histogram"), std::string::npos);
    EXPECT_EQ(Sample(scrape, "terrain_messages_total"), 3);
    EXPECT_EQ(Sample(scrape, "terrain_updates_total"), 6);
    EXPECT_EQ(Sample(scrape, "terrain_results_total{grpc_method=\"Follow\",status=\"ok\"}"), 4);
    EXPECT_EQ(Sample(scrape, "terrain_results_total{grpc_method=\"Follow\",status=\"outside\"}"),
              1);
    EXPECT_EQ(Sample(scrape, "terrain_results_total{grpc_method=\"Follow\",status=\"blocked\"}"),
              0);
    EXPECT_EQ(
        Sample(scrape, "terrain_results_total{grpc_method=\"Follow\",status=\"invalid_position\"}"),
        1);
    EXPECT_GE(Sample(scrape, "terrain_point_tests_total"), 4);  // at least one per ok result
    EXPECT_EQ(Sample(scrape, "terrain_message_latency_seconds_bucket{le=\"+Inf\"}"), 3);
    EXPECT_GT(Sample(scrape, "terrain_message_latency_seconds_sum"), 0);
    // Per update: 3 + 3 + 0 (the release-only message has none).
    EXPECT_NE(scrape.find("# TYPE terrain_update_latency_seconds histogram"), std::string::npos);
    EXPECT_EQ(Sample(scrape, "terrain_update_latency_seconds_count"), 6);
    // Each update observes its message's latency, and no message had more than 3 updates
    // (whatever the three latencies were: the release-only message may be the slowest).
    EXPECT_GT(Sample(scrape, "terrain_update_latency_seconds_sum"), 0);
    EXPECT_LE(Sample(scrape, "terrain_update_latency_seconds_sum"),
              3 * Sample(scrape, "terrain_message_latency_seconds_sum") * (1 + 1e-9));
    EXPECT_EQ(Sample(scrape, "terrain_streams"), 1);
    // Entities 1..5 each got a session (NaN and outside ones too); 1 was released.
    EXPECT_EQ(Sample(scrape, "terrain_sessions"), 4);
    EXPECT_EQ(Sample(scrape, "terrain_query_points_total"), 0);

    stream->WritesDone();
    ASSERT_TRUE(stream->Finish().ok());

    v1::QueryHeightsRequest query;
    for (int i = 0; i < 7; ++i) query.add_points();
    grpc::ClientContext query_context;
    v1::QueryHeightsResponse answer;
    ASSERT_TRUE(stub->QueryHeights(&query_context, query, &answer).ok());

    scrape = ScrapeUntil(port, [](const std::string& s) {
        return Sample(s, "terrain_streams") == 0 && Sample(s, "terrain_sessions") == 0;
    });
    EXPECT_EQ(Sample(scrape, "terrain_streams"), 0);
    EXPECT_EQ(Sample(scrape, "terrain_sessions"), 0);
    EXPECT_EQ(Sample(scrape, "terrain_query_points_total"), 7);
    EXPECT_EQ(Sample(scrape, "terrain_updates_total"), 6);  // counters do not go back

    const std::string other = HttpGet(port, "/");
    EXPECT_NE(other.find("HTTP/1.1 404 Not Found\r\n"), std::string::npos) << other;

    running->Shutdown(std::chrono::milliseconds(100));
    EXPECT_EQ(HttpGet(port, "/metrics"), "");  // the endpoint stopped with the server
}

TEST(MetricsTest, OffOrEmptyMeansNoEndpoint) {
    for (const char* address : {"", "off"}) {
        ServerConfig config;
        config.metrics_listen = address;
        auto running = Start(config);
        EXPECT_EQ(running->metrics, nullptr) << address;
        EXPECT_EQ(running->metrics_port, 0) << address;
    }
}

TEST(MetricsTest, AnUnbindableMetricsAddressFailsTheStart) {
    ServerConfig config;
    config.metrics_listen = "127.0.0.1:0";
    auto first = Start(config);
    config.metrics_listen = "127.0.0.1:" + std::to_string(first->metrics_port);
    EXPECT_THROW((void)Start(config), std::runtime_error);
}

TEST(MetricsTest, RenderedHistogramBucketsAreCumulative) {
    Metrics metrics;
    metrics.ObserveMessageLatency(std::chrono::nanoseconds(500), 1);  // <= 1e-6
    metrics.ObserveMessageLatency(std::chrono::microseconds(30), 1);  // <= 5e-5
    metrics.ObserveMessageLatency(std::chrono::seconds(1), 1);        // +Inf only
    const std::string text = "\n" + metrics.Render();
    for (const char* name : {"terrain_message_latency_seconds", "terrain_update_latency_seconds"}) {
        const std::string n(name);
        EXPECT_EQ(Sample(text, n + "_bucket{le=\"1e-06\"}"), 1) << n;
        EXPECT_EQ(Sample(text, n + "_bucket{le=\"2.5e-05\"}"), 1) << n;
        EXPECT_EQ(Sample(text, n + "_bucket{le=\"5e-05\"}"), 2) << n;
        EXPECT_EQ(Sample(text, n + "_bucket{le=\"0.1\"}"), 2) << n;
        EXPECT_EQ(Sample(text, n + "_bucket{le=\"+Inf\"}"), 3) << n;
        EXPECT_EQ(Sample(text, n + "_count"), 3) << n;
        EXPECT_NEAR(Sample(text, n + "_sum"), 1.0000305, 1e-9) << n;
    }
}

TEST(MetricsTest, AMessageCountsOncePerMessageAndOncePerUpdate) {
    Metrics metrics;
    metrics.ObserveMessageLatency(std::chrono::microseconds(200), 1000);  // <= 2.5e-4
    metrics.ObserveMessageLatency(std::chrono::microseconds(3), 0);       // releases only
    const std::string text = "\n" + metrics.Render();
    EXPECT_EQ(Sample(text, "terrain_message_latency_seconds_count"), 2);
    EXPECT_EQ(Sample(text, "terrain_update_latency_seconds_count"), 1000);
    EXPECT_EQ(Sample(text, "terrain_update_latency_seconds_bucket{le=\"0.0001\"}"), 0);
    EXPECT_EQ(Sample(text, "terrain_update_latency_seconds_bucket{le=\"0.00025\"}"), 1000);
    EXPECT_NEAR(Sample(text, "terrain_update_latency_seconds_sum"), 0.2, 1e-9);
}

}  // namespace
}  // namespace terrain::server
