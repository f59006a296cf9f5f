// tf-server in-process on 127.0.0.1:0, called through the generated stub on a real channel, its
// answers checked against the brute-force oracle.
#include "server.h"

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <future>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "server_test_support.h"
#include "terrain/locators.h"
#include "terrain/v1/terrain.grpc.pb.h"
#include "test_meshes.h"

namespace terrain::server {
namespace {

constexpr uint32_t kMaxBatch = 500;
constexpr uint32_t kMaxEntities = 64;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

class ServerTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        // 40 x 30 cells of 10 m, far east and north as a UTM terrain would be.
        const MeshInput input =
            testing::GridInput(40, 30, 10.0, 500000.0, 4000000.0, testing::Hills, /*seed=*/7);
        std::shared_ptr<const ServedTerrain> served =
            MakeServedTerrain(Terrain::Make(testing::MustBuild(input)), "nas");
        served_ = served.get();
        oracle_ = MakeLocator("brute", served_->terrain).release();
        ServerConfig config;
        config.listen_address = "127.0.0.1:0";
        config.max_batch_updates = kMaxBatch;
        config.max_entities_per_stream = kMaxEntities;
        running_ = BuildServer(config, served).release();
        channel_ = new std::shared_ptr<grpc::Channel>(grpc::CreateChannel(
            "127.0.0.1:" + std::to_string(running_->port), grpc::InsecureChannelCredentials()));
    }
    static void TearDownTestSuite() {
        delete channel_;
        delete running_;  // stops the server before the terrain goes
        delete oracle_;
    }

    static std::unique_ptr<v1::TerrainService::Stub> Stub() {
        return v1::TerrainService::NewStub(*channel_);
    }
    static Bounds Box() { return served_->terrain.mesh.bounds(); }

    // The oracle's answer for a query without history.
    static void ExpectOracle(double x, double y, v1::LocateStatus status, double height,
                             uint32_t triangle, const std::string& where) {
        const LocateResult expected = oracle_->Locate({x, y});
        ASSERT_EQ(ToProto(expected.status), status) << where;
        if (expected.status == LocateStatus::kOk) {
            EXPECT_EQ(expected.triangle, triangle) << where;
            EXPECT_DOUBLE_EQ(expected.height, height) << where;
        } else {
            EXPECT_TRUE(std::isnan(height)) << where;
        }
    }

    static v1::EntityUpdate Update(uint64_t id, uint64_t sequence, double x, double y) {
        return testkit::Update(id, sequence, x, y);
    }

    static inline const ServedTerrain* served_ = nullptr;
    static inline const Locator* oracle_ = nullptr;
    static inline RunningServer* running_ = nullptr;
    static inline std::shared_ptr<grpc::Channel>* channel_ = nullptr;
};

TEST_F(ServerTest, GetTerrainInfoDescribesTheServedTerrain) {
    grpc::ClientContext context;
    v1::GetTerrainInfoResponse info;
    ASSERT_TRUE(Stub()->GetTerrainInfo(&context, {}, &info).ok());
    EXPECT_EQ(info.pack_id(), served_->pack_id);
    EXPECT_EQ(info.pack_id(), TerrainChecksum(served_->terrain));
    EXPECT_EQ(info.surface_triangle_count(), 40u * 30u * 2u);
    EXPECT_EQ(info.triangle_count(), served_->terrain.mesh.triangle_count());
    EXPECT_EQ(info.locator(), "nas");
    EXPECT_EQ(info.max_batch_updates(), kMaxBatch);
    EXPECT_EQ(info.max_entities_per_stream(), kMaxEntities);
    EXPECT_EQ(info.max_message_bytes(), 16u << 20);
    EXPECT_DOUBLE_EQ(info.min_x(), 500000.0);
    EXPECT_DOUBLE_EQ(info.max_y(), 4000300.0);
}

TEST_F(ServerTest, QueryHeightsEqualsTheOracleWithStatusesPerPoint) {
    std::mt19937_64 rng(1);
    const Bounds b = Box();
    std::uniform_real_distribution<double> ux(b.min_x - 50, b.max_x + 50);
    std::uniform_real_distribution<double> uy(b.min_y - 50, b.max_y + 50);
    v1::QueryHeightsRequest request;
    for (int i = 0; i < 400; ++i) {
        v1::Point2& p = *request.add_points();
        p.set_x(ux(rng));
        p.set_y(uy(rng));
    }
    request.mutable_points(17)->set_x(kNaN);
    request.mutable_points(99)->set_y(std::numeric_limits<double>::infinity());
    grpc::ClientContext context;
    v1::QueryHeightsResponse response;
    ASSERT_TRUE(Stub()->QueryHeights(&context, request, &response).ok());
    ASSERT_EQ(response.results_size(), request.points_size());
    int outside = 0;
    for (int i = 0; i < request.points_size(); ++i) {
        const v1::Point2& p = request.points(i);
        const v1::HeightResult& r = response.results(i);
        ExpectOracle(p.x(), p.y(), r.status(), r.height(), r.triangle().triangle(),
                     "point " + std::to_string(i));
        if (r.status() == v1::LOCATE_STATUS_OK) {
            EXPECT_EQ(r.triangle().pack_id(), served_->pack_id);
            EXPECT_GT(r.normal().z(), 0);
            EXPECT_GE(r.slope_degrees(), 0);
            EXPECT_LT(r.slope_degrees(), 90);
        }
        outside += r.status() == v1::LOCATE_STATUS_OUTSIDE;
    }
    EXPECT_GT(outside, 0);
    EXPECT_EQ(response.results(17).status(), v1::LOCATE_STATUS_INVALID_POSITION);
    EXPECT_EQ(response.results(99).status(), v1::LOCATE_STATUS_INVALID_POSITION);
}

TEST_F(ServerTest, QueryHeightsOverTheBatchLimitIsInvalidArgument) {
    v1::QueryHeightsRequest request;
    for (uint32_t i = 0; i <= kMaxBatch; ++i) request.add_points();
    grpc::ClientContext context;
    v1::QueryHeightsResponse response;
    const grpc::Status status = Stub()->QueryHeights(&context, request, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(status.error_message().find("max_batch_updates = 500"), std::string::npos)
        << status.error_message();
}

// Walks `entities` entities for `steps` messages on one stream; every update is answered once,
// in order, with the oracle's ground. Returns the failures' count (for use off the main thread).
int FollowAndCheck(v1::TerrainService::Stub& stub, const Locator& oracle, const Bounds& box,
                   int entities, int steps, uint64_t seed) {
    std::mt19937_64 rng(seed);
    Bounds inner{box.min_x + 1, box.min_y + 1, box.max_x - 1, box.max_y - 1};
    std::vector<std::vector<Vec2>> walks;
    for (int e = 0; e < entities; ++e) {
        walks.push_back(testing::RandomWaypointWalk(inner, 3.0, static_cast<size_t>(steps), rng));
    }
    grpc::ClientContext context;
    auto stream = stub.Follow(&context);
    int failures = 0;
    for (int s = 0; s < steps; ++s) {
        v1::FollowRequest request;
        for (int e = 0; e < entities; ++e) {
            const Vec2 p = walks[static_cast<size_t>(e)][static_cast<size_t>(s)];
            v1::EntityUpdate& u = *request.add_updates();
            u.set_entity_id(static_cast<uint64_t>(e) * 1000 + 7);
            u.set_sequence(static_cast<uint64_t>(s));
            u.set_x(p.x);
            u.set_y(p.y);
        }
        v1::FollowResponse response;
        if (!stream->Write(request) || !stream->Read(&response)) return failures + 1;
        if (response.results_size() != request.updates_size()) return failures + 1;
        for (int i = 0; i < request.updates_size(); ++i) {
            const v1::EntityUpdate& u = request.updates(i);
            const v1::EntityResult& r = response.results(i);
            const LocateResult expected = oracle.Locate({u.x(), u.y()});
            failures += r.entity_id() != u.entity_id() || r.sequence() != u.sequence() ||
                        r.status() != v1::LOCATE_STATUS_OK ||
                        expected.status != LocateStatus::kOk ||
                        r.triangle().triangle() != expected.triangle ||
                        std::abs(r.height() - expected.height) > 1e-9;
            if (expected.status == LocateStatus::kOk) {  // the mesh's normal and slope, exactly
                const Vec3 n = SurfaceNormal(oracle.terrain().mesh, expected.triangle);
                failures +=
                    r.normal().x() != n.x || r.normal().y() != n.y || r.normal().z() != n.z ||
                    r.slope_degrees() !=
                        SlopeRadians(oracle.terrain().mesh, expected.triangle) * (180.0 / M_PI);
            }
        }
    }
    stream->WritesDone();
    failures += !stream->Finish().ok();
    return failures;
}

TEST_F(ServerTest, FollowAnswersEveryUpdateOnceInOrderWithTheOraclesGround) {
    auto stub = Stub();
    EXPECT_EQ(FollowAndCheck(*stub, *oracle_, Box(), 8, 200, 2), 0);
}

TEST_F(ServerTest, FollowAnswersRepeatedEntitiesInOrderWithinOneMessage) {
    auto stub = Stub();
    grpc::ClientContext context;
    auto stream = stub->Follow(&context);
    const Bounds b = Box();
    v1::FollowRequest request;
    for (uint64_t s = 0; s < 20; ++s) {
        *request.add_updates() =
            Update(s % 3, s, b.min_x + 10 + static_cast<double>(s) * 5, b.min_y + 20);
    }
    v1::FollowResponse response;
    ASSERT_TRUE(stream->Write(request));
    ASSERT_TRUE(stream->Read(&response));
    ASSERT_EQ(response.results_size(), 20);
    for (int i = 0; i < 20; ++i) {
        EXPECT_EQ(response.results(i).entity_id(), static_cast<uint64_t>(i % 3));
        EXPECT_EQ(response.results(i).sequence(), static_cast<uint64_t>(i));
    }
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());
}

TEST_F(ServerTest, ANaNUpdateIsInvalidPositionAndTheStreamContinues) {
    auto stub = Stub();
    grpc::ClientContext context;
    auto stream = stub->Follow(&context);
    const Bounds b = Box();
    const double x = b.min_x + 55, y = b.min_y + 44;
    v1::FollowRequest request;
    *request.add_updates() = Update(1, 1, x, y);
    *request.add_updates() = Update(2, 1, kNaN, y);
    *request.add_updates() = Update(1, 2, x + 1, y + 1);
    *request.add_updates() = Update(3, 1, b.max_x + 100, y);  // off the terrain
    v1::FollowResponse response;
    ASSERT_TRUE(stream->Write(request));
    ASSERT_TRUE(stream->Read(&response));
    ASSERT_EQ(response.results_size(), 4);
    EXPECT_EQ(response.results(0).status(), v1::LOCATE_STATUS_OK);
    EXPECT_EQ(response.results(1).status(), v1::LOCATE_STATUS_INVALID_POSITION);
    EXPECT_TRUE(std::isnan(response.results(1).height()));
    EXPECT_FALSE(response.results(1).has_triangle());
    EXPECT_EQ(response.results(2).status(), v1::LOCATE_STATUS_OK);
    EXPECT_EQ(response.results(3).status(), v1::LOCATE_STATUS_OUTSIDE);

    request.Clear();
    *request.add_updates() = Update(2, 2, x, y);  // the entity that sent NaN recovers
    ASSERT_TRUE(stream->Write(request));
    ASSERT_TRUE(stream->Read(&response));
    ASSERT_EQ(response.results_size(), 1);
    EXPECT_EQ(response.results(0).status(), v1::LOCATE_STATUS_OK);
    ExpectOracle(x, y, response.results(0).status(), response.results(0).height(),
                 response.results(0).triangle().triangle(), "recovered");
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());
}

TEST_F(ServerTest, ABatchOverTheLimitEndsTheStreamWithInvalidArgument) {
    auto stub = Stub();
    grpc::ClientContext context;
    auto stream = stub->Follow(&context);
    v1::FollowRequest request;
    for (uint32_t i = 0; i <= kMaxBatch; ++i) *request.add_updates() = Update(1, i, 0, 0);
    stream->Write(request);
    v1::FollowResponse response;
    EXPECT_FALSE(stream->Read(&response));
    const grpc::Status status = stream->Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(status.error_message().find("max_batch_updates = 500"), std::string::npos)
        << status.error_message();
}

// The reactor reads ahead of its writes: messages sent back to back while the client reads
// nothing for a while (the answers, 20 KB each, back up behind HTTP/2's flow control, so an
// answer waits behind the one being written), then a half-close or a faulty message, still get
// every answer computed before the stream ends, in order.
TEST_F(ServerTest, MessagesSentAheadAreAllAnsweredBeforeTheStreamEnds) {
    auto stub = Stub();
    const Bounds b = Box();
    constexpr uint64_t kMessages = 200, kPerMessage = 300;
    for (const bool faulty_last : {false, true}) {
        grpc::ClientContext context;
        auto stream = stub->Follow(&context);
        uint64_t answered = 0;
        bool in_order = true;
        std::thread reader([&] {
            std::this_thread::sleep_for(std::chrono::milliseconds(300));
            v1::FollowResponse response;
            while (stream->Read(&response)) {
                ++answered;
                in_order = in_order && response.results_size() == kPerMessage;
                for (const v1::EntityResult& r : response.results()) {
                    in_order =
                        in_order && r.sequence() == answered && r.status() == v1::LOCATE_STATUS_OK;
                }
            }
        });
        for (uint64_t m = 0; m < kMessages; ++m) {
            v1::FollowRequest request;
            for (uint64_t e = 0; e < kPerMessage; ++e) {  // 60 entities, each 5 times
                *request.add_updates() = Update(
                    e % 60, m + 1, b.min_x + 5 + static_cast<double>(e % 60),
                    b.min_y + 5 + static_cast<double>(e / 60) + static_cast<double>(m) * 0.1);
            }
            if (!stream->Write(request)) break;  // answered below: the count says what is wrong
        }
        if (faulty_last) {
            v1::FollowRequest too_large;
            for (uint32_t i = 0; i <= kMaxBatch; ++i) *too_large.add_updates() = Update(1, i, 0, 0);
            stream->Write(too_large);
        } else {
            stream->WritesDone();
        }
        reader.join();
        EXPECT_EQ(answered, kMessages) << (faulty_last ? "faulty last message" : "half-close");
        EXPECT_TRUE(in_order);
        const grpc::Status status = stream->Finish();
        EXPECT_EQ(status.error_code(),
                  faulty_last ? grpc::StatusCode::INVALID_ARGUMENT : grpc::StatusCode::OK)
            << status.error_message();
    }
}

TEST_F(ServerTest, TooManyEntitiesEndTheStreamWithResourceExhausted) {
    auto stub = Stub();
    grpc::ClientContext context;
    auto stream = stub->Follow(&context);
    const Bounds b = Box();
    v1::FollowRequest request;
    // Released entities free their places: kMaxEntities live ones, released, then as many anew.
    for (uint64_t e = 0; e < kMaxEntities; ++e) {
        *request.add_updates() = Update(e, 0, b.min_x + 5, b.min_y + 5);
        request.add_released_entity_ids(e);
    }
    v1::FollowResponse response;
    ASSERT_TRUE(stream->Write(request));
    ASSERT_TRUE(stream->Read(&response));
    request.Clear();
    for (uint64_t e = 0; e <= kMaxEntities; ++e) {
        *request.add_updates() = Update(100 + e, 0, b.min_x + 5, b.min_y + 5);
    }
    stream->Write(request);
    EXPECT_FALSE(stream->Read(&response));
    const grpc::Status status = stream->Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_NE(status.error_message().find("max_entities_per_stream = 64"), std::string::npos)
        << status.error_message();
}

TEST_F(ServerTest, AHintResumesAnEntityOnANewStreamAtOneTest) {
    auto stub = Stub();
    const Bounds b = Box();
    const double x = b.min_x + 123.4, y = b.min_y + 201.7;
    v1::TriangleRef hint;
    {
        grpc::ClientContext context;
        auto stream = stub->Follow(&context);
        v1::FollowRequest request;
        *request.add_updates() = Update(42, 1, x, y);
        v1::FollowResponse response;
        ASSERT_TRUE(stream->Write(request));
        ASSERT_TRUE(stream->Read(&response));
        ASSERT_EQ(response.results(0).status(), v1::LOCATE_STATUS_OK);
        hint = response.results(0).triangle();
        stream->WritesDone();
        ASSERT_TRUE(stream->Finish().ok());
    }
    grpc::ClientContext context;
    auto stream = stub->Follow(&context);
    v1::FollowRequest request;
    *request.add_updates() = Update(42, 2, x + 0.01, y);
    *request.mutable_updates(0)->mutable_hint() = hint;
    // A hint for another terrain or out of range is ignored: still the right answer.
    *request.add_updates() = Update(43, 1, x, y);
    *request.mutable_updates(1)->mutable_hint() = hint;
    request.mutable_updates(1)->mutable_hint()->set_pack_id(served_->pack_id + 1);
    *request.add_updates() = Update(44, 1, x, y);
    *request.mutable_updates(2)->mutable_hint() = hint;
    request.mutable_updates(2)->mutable_hint()->set_triangle(1u << 30);
    v1::FollowResponse response;
    ASSERT_TRUE(stream->Write(request));
    ASSERT_TRUE(stream->Read(&response));
    ASSERT_EQ(response.results_size(), 3);
    ASSERT_TRUE(oracle_->Locate({x + 0.01, y}).triangle == hint.triangle());
    EXPECT_EQ(response.results(0).tests(), 1u);
    EXPECT_EQ(response.results(0).triangle().triangle(), hint.triangle());
    for (int i = 1; i < 3; ++i) {
        ExpectOracle(x, y, response.results(i).status(), response.results(i).height(),
                     response.results(i).triangle().triangle(), "ignored hint");
    }
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());
}

TEST_F(ServerTest, SamplePathFollowsThePolylineAtTheSpacing) {
    const Bounds b = Box();
    v1::SamplePathRequest request;
    auto add = [&](double x, double y) {
        v1::Point2& p = *request.add_vertices();
        p.set_x(x);
        p.set_y(y);
    };
    add(b.min_x + 5, b.min_y + 5);
    add(b.min_x + 305, b.min_y + 5);    // 300 m east
    add(b.min_x + 305, b.min_y + 105);  // 100 m north
    request.set_spacing(7);
    grpc::ClientContext context;
    v1::SamplePathResponse response;
    ASSERT_TRUE(Stub()->SamplePath(&context, request, &response).ok());
    EXPECT_DOUBLE_EQ(response.length(), 400);
    EXPECT_FALSE(response.blocked());
    ASSERT_EQ(response.samples_size(), 400 / 7 + 2);  // 0, 7, ..., 399 and the end
    for (int i = 0; i < response.samples_size(); ++i) {
        const v1::PathSample& s = response.samples(i);
        EXPECT_DOUBLE_EQ(s.distance(), i + 1 < response.samples_size() ? 7.0 * i : 400.0);
        ExpectOracle(s.position().x(), s.position().y(), s.status(), s.height(),
                     s.triangle().triangle(), "sample " + std::to_string(i));
    }

    request.set_spacing(0);
    grpc::ClientContext bad_context;
    EXPECT_EQ(Stub()->SamplePath(&bad_context, request, &response).error_code(),
              grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(ServerTest, HealthAnswersServing) {
    // grpc.health.v1.Health/Check through the generic stub: the request (service "") is empty,
    // the response is HealthCheckResponse{status: SERVING}, field 1 varint 1.
    grpc::GenericStub generic(*channel_);
    grpc::ByteBuffer response;
    for (const char* service : {"", "terrain.v1.TerrainService"}) {
        std::string bytes;
        if (*service != '\0') {
            bytes = std::string("\x0a") + static_cast<char>(std::strlen(service)) + service;
        }
        grpc::Slice slice(bytes);
        grpc::ByteBuffer req(&slice, 1);
        grpc::ClientContext context;
        std::promise<grpc::Status> done;
        generic.UnaryCall(&context, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &req,
                          &response, [&](grpc::Status s) { done.set_value(std::move(s)); });
        ASSERT_TRUE(done.get_future().get().ok()) << service;
        std::vector<grpc::Slice> slices;
        ASSERT_TRUE(response.Dump(&slices).ok());
        std::string answer;
        for (const grpc::Slice& s : slices) {
            answer.append(reinterpret_cast<const char*>(s.begin()), s.size());
        }
        EXPECT_EQ(answer, std::string("\x08\x01", 2)) << service;
    }
}

TEST_F(ServerTest, ManyConcurrentStreamsAreAllAnsweredCorrectly) {
    constexpr int kStreams = 16;
    std::vector<std::future<int>> failures;
    for (int t = 0; t < kStreams; ++t) {
        failures.push_back(std::async(std::launch::async, [t] {
            auto stub = Stub();
            return FollowAndCheck(*stub, *oracle_, Box(), 10, 100, 100 + static_cast<uint64_t>(t));
        }));
    }
    for (int t = 0; t < kStreams; ++t) EXPECT_EQ(failures[static_cast<size_t>(t)].get(), 0) << t;
}

}  // namespace
}  // namespace terrain::server
