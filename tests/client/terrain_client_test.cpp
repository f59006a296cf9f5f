// TerrainClient against an in-process tf-server on a loopback port, its answers checked against
// the brute-force oracle; ClientError for refused calls and unreachable servers; the client's
// slope-adaptive stride against the core's.
#include "terrain/client/terrain_client.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include "client_test_support.h"
#include "terrain/client/channel.h"
#include "terrain/client/stride.h"
#include "terrain/stride.h"

namespace terrain::client {
namespace {

using namespace std::chrono_literals;
using testing::Oracle;

class TerrainClientTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() { server_ = testing::StartServer().release(); }
    static void TearDownTestSuite() { delete server_; }

    static TerrainClient Client() { return TerrainClient(testing::Target(server_->port)); }

    static void ExpectOracle(double x, double y, v1::LocateStatus status, double height,
                             uint32_t triangle, const std::string& where) {
        const LocateResult expected = Oracle().Locate({x, y});
        ASSERT_EQ(server::ToProto(expected.status), status) << where;
        if (expected.status == LocateStatus::kOk) {
            EXPECT_EQ(expected.triangle, triangle) << where;
            EXPECT_DOUBLE_EQ(expected.height, height) << where;
        } else {
            EXPECT_TRUE(std::isnan(height)) << where;
        }
    }

    static inline server::RunningServer* server_ = nullptr;
};

TEST_F(TerrainClientTest, InfoDescribesTheServedTerrain) {
    const v1::GetTerrainInfoResponse info = Client().Info();
    EXPECT_EQ(info.pack_id(), testing::SharedTerrain()->pack_id);
    EXPECT_EQ(info.surface_triangle_count(), 40u * 30u * 2u);
    EXPECT_EQ(info.max_batch_updates(), testing::kMaxBatch);
    EXPECT_EQ(info.locator(), "nas");
    EXPECT_DOUBLE_EQ(info.min_x(), 500000.0);
    EXPECT_DOUBLE_EQ(info.max_y(), 4000300.0);
}

TEST_F(TerrainClientTest, QueryHeightsEqualsTheOracleWithStatusesPerPoint) {
    std::mt19937_64 rng(3);
    const Bounds b = testing::Inner(-40);  // beyond the terrain too
    std::uniform_real_distribution<double> ux(b.min_x, b.max_x), uy(b.min_y, b.max_y);
    std::vector<Point> points;
    for (int i = 0; i < 300; ++i) points.push_back({ux(rng), uy(rng)});
    points[5].x = std::nan("");
    const v1::QueryHeightsResponse response = Client().QueryHeights(points);
    ASSERT_EQ(response.results_size(), static_cast<int>(points.size()));
    int outside = 0;
    for (size_t i = 0; i < points.size(); ++i) {
        const v1::HeightResult& r = response.results(static_cast<int>(i));
        ExpectOracle(points[i].x, points[i].y, r.status(), r.height(), r.triangle().triangle(),
                     "point " + std::to_string(i));
        outside += r.status() == v1::LOCATE_STATUS_OUTSIDE;
    }
    EXPECT_GT(outside, 0);
    EXPECT_EQ(response.results(5).status(), v1::LOCATE_STATUS_INVALID_POSITION);
}

TEST_F(TerrainClientTest, QueryHeightsOverTheBatchLimitThrowsInvalidArgument) {
    const std::vector<Point> points(testing::kMaxBatch + 1, Point{500010, 4000010});
    try {
        (void)Client().QueryHeights(points);
        FAIL() << "no ClientError";
    } catch (const ClientError& e) {
        EXPECT_EQ(e.code(), grpc::StatusCode::INVALID_ARGUMENT);
        EXPECT_EQ(e.rpc(), "QueryHeights");
        EXPECT_FALSE(e.transient());
        EXPECT_NE(e.status_message().find("max_batch_updates = 500"), std::string::npos)
            << e.what();
        EXPECT_NE(std::string(e.what()).find("QueryHeights: INVALID_ARGUMENT: "), std::string::npos)
            << e.what();
    }
}

TEST_F(TerrainClientTest, SamplePathFollowsThePolylineAtTheSpacing) {
    const std::vector<Point> polyline = {{500005, 4000005}, {500305, 4000005}, {500305, 4000105}};
    const v1::SamplePathResponse response = Client().SamplePath(polyline, 7);
    EXPECT_DOUBLE_EQ(response.length(), 400);
    EXPECT_FALSE(response.blocked());
    ASSERT_EQ(response.samples_size(), 400 / 7 + 2);
    for (const v1::PathSample& s : response.samples()) {
        ExpectOracle(s.position().x(), s.position().y(), s.status(), s.height(),
                     s.triangle().triangle(), "distance " + std::to_string(s.distance()));
    }
}

TEST_F(TerrainClientTest, SamplePathWithZeroSpacingThrowsInvalidArgument) {
    const std::vector<Point> polyline = {{500005, 4000005}, {500305, 4000005}};
    try {
        (void)Client().SamplePath(polyline, 0);
        FAIL() << "no ClientError";
    } catch (const ClientError& e) {
        EXPECT_EQ(e.code(), grpc::StatusCode::INVALID_ARGUMENT) << e.what();
    }
}

TEST_F(TerrainClientTest, HealthIsServingForTheServerAndTheService) {
    const TerrainClient client = Client();
    EXPECT_EQ(client.Health(), HealthStatus::kServing);
    EXPECT_EQ(client.Health(kServiceName), HealthStatus::kServing);
    try {
        (void)client.Health("no.such.Service");
        FAIL() << "no ClientError";
    } catch (const ClientError& e) {
        EXPECT_EQ(e.code(), grpc::StatusCode::NOT_FOUND) << e.what();
    }
}

TEST_F(TerrainClientTest, HealthIsNotServingOnceShutdownBegins) {
    auto running = testing::StartServer();
    const TerrainClient client(testing::Target(running->port));
    ASSERT_EQ(client.Health(kServiceName), HealthStatus::kServing);
    running->server->GetHealthCheckService()->SetServingStatus(false);  // as Shutdown does first
    EXPECT_EQ(client.Health(kServiceName), HealthStatus::kNotServing);
}

TEST(TerrainClient, AnUnreachableServerThrowsUnavailableAtOnce) {
    const TerrainClient client(testing::Target(testing::FreePort()));
    const auto start = std::chrono::steady_clock::now();
    try {
        (void)client.Info();
        FAIL() << "no ClientError";
    } catch (const ClientError& e) {
        EXPECT_EQ(e.code(), grpc::StatusCode::UNAVAILABLE) << e.what();
        EXPECT_TRUE(e.transient());
    }
    EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
}

// A connection that takes longer than the reconnect backoff to set up (a slow or far link: TCP,
// TLS and HTTP/2 SETTINGS take a few round trips) still connects: gRPC takes its connect timeout
// from GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, which once held the 100 ms backoff, so a first call
// over a 250 ms round trip failed UNAVAILABLE ("timed out before receiving SETTINGS frame").
TEST_F(TerrainClientTest, AServerBehindASlowLinkAnswersTheFirstCall) {
    const testing::SlowLink link(server_->port, 125ms);
    ASSERT_NE(link.port(), 0);
    const TerrainClient client(testing::Target(link.port()));
    try {
        const v1::GetTerrainInfoResponse info = client.Info({.timeout = 10s});
        EXPECT_EQ(info.pack_id(), testing::SharedTerrain()->pack_id);
    } catch (const ClientError& e) {
        FAIL() << e.what();
    }
}

TEST(TerrainClient, WaitForReadyEndsAtTheDeadline) {
    const TerrainClient client(MakeChannel(testing::Target(testing::FreePort())));
    const auto start = std::chrono::steady_clock::now();
    try {
        (void)client.Health("", {.timeout = 300ms, .wait_for_ready = true});
        FAIL() << "no ClientError";
    } catch (const ClientError& e) {
        EXPECT_EQ(e.code(), grpc::StatusCode::DEADLINE_EXCEEDED) << e.what();
        EXPECT_EQ(e.rpc(), "Health/Check");
    }
    const auto took = std::chrono::steady_clock::now() - start;
    EXPECT_GE(took, 250ms);
    EXPECT_LT(took, 5s);
}

TEST(SlopeAdaptiveStride, EqualsTheCoresStride) {
    for (const double base : {0.5, 1.0, 30.0}) {
        for (const double min_fraction : {0.1, 0.2, 0.5}) {
            for (double degrees = 0; degrees < 90; degrees += 0.25) {
                const double radians = degrees * (M_PI / 180.0);
                const double core = terrain::SlopeAdaptiveStride(radians, {base, min_fraction});
                const double ours = SlopeAdaptiveStride(degrees, {base, min_fraction});
                EXPECT_NEAR(ours, core, 1e-12 * base) << degrees << " degrees";
            }
        }
    }
}

TEST(SlopeAdaptiveStride, NextStrideUsesTheLastAnswersSlope) {
    v1::EntityResult result;
    EXPECT_DOUBLE_EQ(NextStride(result, {2.0, 0.2}), 2.0);  // no triangle: flat
    result.mutable_triangle()->set_triangle(3);
    result.set_slope_degrees(60);
    EXPECT_NEAR(NextStride(result, {2.0, 0.2}), 1.0, 1e-12);
    result.set_slope_degrees(89);
    EXPECT_NEAR(NextStride(result, {2.0, 0.2}), 0.4, 1e-12);
}

}  // namespace
}  // namespace terrain::client
