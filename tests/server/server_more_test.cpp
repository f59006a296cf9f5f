// More integration tests of tf-server: a real DEM pack against the brute-force oracle, server
// reflection, SIGTERM draining a real tf-server process, idle session expiry and SamplePath
// stopping at a blocked triangle. In-process servers listen on 127.0.0.1:0 and are called through
// the generated stubs on a real channel, as in server_test.cpp.
#include <arpa/inet.h>
#include <fcntl.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "gdal_grid.h"
#include "server.h"
#include "server_test_support.h"
#include "terrain/locators.h"
#include "terrain/pack.h"
#include "terrain/prepare.h"
#include "terrain/v1/terrain.grpc.pb.h"
#include "test_meshes.h"

extern char** environ;

namespace terrain::server {
namespace {

using namespace std::chrono_literals;

std::shared_ptr<grpc::Channel> Connect(int port) {
    return grpc::CreateChannel("127.0.0.1:" + std::to_string(port),
                               grpc::InsecureChannelCredentials());
}

using testkit::Update;

// A folder of the test's own.
struct TempFolder : testkit::TempFolder {
    TempFolder() : testkit::TempFolder("server_more") {}
};

bool SameBits(double a, double b) {
    return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b) ||
           (std::isnan(a) && std::isnan(b));
}

// ---------------------------------------------------------------------------------------------
// a. A real DEM pack served as --pack serves it; Follow equals the brute-force oracle.

TEST(ServerMoreTest, FollowOnARealDemPackEqualsTheBruteForceOracle) {
    TempFolder temp;
    const std::string pack_dir = temp.path + "/pack";
    {
        PrepareOptions options;
        options.input = testing::SharedTerrain("dem/whiteboxR_DEM.tif");
        options.shard_size = 5000;
        PreparedTerrain prepared = PrepareTerrain(options);
        const PackInfo info = WritePack(pack_dir, prepared.terrain, prepared.metadata);
        ASSERT_GT(info.shards.size(), 1u);  // several shards: ids with padding between them
    }
    ServerConfig config;
    config.packs = {pack_dir};
    config.listen_address = "127.0.0.1:0";
    std::shared_ptr<const ServedTerrain> served = LoadServedTerrain(config);  // as tf-server --pack
    ASSERT_NE(served->pack_format_version, 0u);
    const std::unique_ptr<Locator> oracle = MakeLocator("brute", served->terrain);
    ASSERT_TRUE(oracle);
    std::unique_ptr<RunningServer> running = BuildServer(config, served);
    auto stub = v1::TerrainService::NewStub(Connect(running->port));

    {
        grpc::ClientContext context;
        v1::GetTerrainInfoResponse info;
        ASSERT_TRUE(stub->GetTerrainInfo(&context, {}, &info).ok());
        EXPECT_EQ(info.pack_id(), served->pack_id);
        EXPECT_EQ(info.shard_count(), served->terrain.mesh.shards().size());
        EXPECT_FALSE(info.has_blocked());
    }

    constexpr int kEntities = 16;
    constexpr int kSteps = 100;
    const Bounds box = served->terrain.mesh.bounds();
    const double step = served->terrain.mesh.mean_edge_length();
    std::mt19937_64 rng(5);
    std::vector<std::vector<Vec2>> walks;
    for (int e = 0; e < kEntities; ++e) {
        walks.push_back(testing::RandomWaypointWalk(box, step, kSteps, rng));
    }
    std::vector<Session> sessions(kEntities);  // the oracle's own sessions, one per entity

    grpc::ClientContext context;
    auto stream = stub->Follow(&context);
    int mismatches = 0, ok = 0, outside = 0;
    for (int s = 0; s < kSteps; ++s) {
        v1::FollowRequest request;
        for (int e = 0; e < kEntities; ++e) {
            const Vec2 p = walks[static_cast<size_t>(e)][static_cast<size_t>(s)];
            *request.add_updates() =
                Update(static_cast<uint64_t>(e) + 100, static_cast<uint64_t>(s), p.x, p.y);
        }
        v1::FollowResponse response;
        ASSERT_TRUE(stream->Write(request)) << "step " << s;
        ASSERT_TRUE(stream->Read(&response)) << "step " << s;
        ASSERT_EQ(response.results_size(), kEntities);
        for (int e = 0; e < kEntities; ++e) {
            const v1::EntityUpdate& u = request.updates(e);
            const v1::EntityResult& r = response.results(e);
            const LocateResult expected =
                oracle->Follow(sessions[static_cast<size_t>(e)], {u.x(), u.y()});
            const bool has_triangle = expected.triangle != kNoTriangle;
            const bool same = r.entity_id() == u.entity_id() && r.sequence() == u.sequence() &&
                              r.status() == ToProto(expected.status) &&
                              r.has_triangle() == has_triangle &&
                              (!has_triangle || r.triangle().triangle() == expected.triangle) &&
                              SameBits(r.height(), has_triangle ? expected.height : std::nan(""));
            if (!same) {
                ++mismatches;
                ADD_FAILURE() << "entity " << e << " step " << s << " at (" << u.x() << ", "
                              << u.y() << "): server status " << r.status() << " triangle "
                              << r.triangle().triangle() << " height " << r.height()
                              << "; oracle status " << ToString(expected.status) << " triangle "
                              << expected.triangle << " height " << expected.height;
            }
            ok += r.status() == v1::LOCATE_STATUS_OK;
            outside += r.status() == v1::LOCATE_STATUS_OUTSIDE;
        }
        if (mismatches > 10) break;
    }
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());
    EXPECT_EQ(mismatches, 0);
    EXPECT_GT(ok, kEntities * kSteps / 2);  // the walks mostly stand on the ground
    RecordProperty("ok", ok);
    RecordProperty("outside", outside);
}

// ---------------------------------------------------------------------------------------------
// b. Server reflection lists the service. Debian ships libgrpc++_reflection but not the
// generated reflection client (grpc/reflection/v1alpha/reflection.grpc.pb.h), so the request is
// encoded by hand and the response decoded just enough, through the generic stub.

// Protobuf wire format: the length-delimited fields `field` of `bytes` (top level only).
std::optional<std::vector<std::string>> LengthDelimited(const std::string& bytes, uint32_t field) {
    std::vector<std::string> out;
    size_t i = 0;
    auto varint = [&](uint64_t& v) {
        v = 0;
        for (int shift = 0; shift < 64; shift += 7) {
            if (i >= bytes.size()) return false;
            const auto b = static_cast<unsigned char>(bytes[i++]);
            v |= static_cast<uint64_t>(b & 0x7f) << shift;
            if ((b & 0x80) == 0) return true;
        }
        return false;
    };
    while (i < bytes.size()) {
        uint64_t key = 0, value = 0;
        if (!varint(key)) return std::nullopt;
        switch (key & 7) {
            case 0:
                if (!varint(value)) return std::nullopt;
                break;
            case 1:
                i += 8;
                break;
            case 5:
                i += 4;
                break;
            case 2:
                if (!varint(value) || value > bytes.size() - i) return std::nullopt;
                if ((key >> 3) == field) out.push_back(bytes.substr(i, static_cast<size_t>(value)));
                i += static_cast<size_t>(value);
                break;
            default:
                return std::nullopt;
        }
        if (i > bytes.size()) return std::nullopt;
    }
    return out;
}

std::string Flatten(const grpc::ByteBuffer& buffer) {
    std::vector<grpc::Slice> slices;
    if (!buffer.Dump(&slices).ok()) return {};
    std::string out;
    for (const grpc::Slice& s : slices) {
        out.append(reinterpret_cast<const char*>(s.begin()), s.size());
    }
    return out;
}

TEST(ServerMoreTest, ReflectionListsTheTerrainService) {
    std::shared_ptr<const ServedTerrain> served =
        MakeServedTerrain(Terrain::Make(testing::MustBuild(testing::GridInput(
                              10, 10, 10.0, 0.0, 0.0, testing::Hills, /*seed=*/3))),
                          "nas");
    ServerConfig config;
    config.listen_address = "127.0.0.1:0";
    ASSERT_TRUE(config.reflection);
    std::unique_ptr<RunningServer> running = BuildServer(config, served);
    std::shared_ptr<grpc::Channel> channel = Connect(running->port);

    grpc::GenericStub generic(channel);
    grpc::CompletionQueue cq;
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 10s);
    auto call = generic.PrepareCall(
        &context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
    void* tag = nullptr;
    bool ok = false;
    auto step = [&](intptr_t expected) {
        if (!cq.Next(&tag, &ok)) return false;
        return reinterpret_cast<intptr_t>(tag) == expected && ok;
    };
    call->StartCall(reinterpret_cast<void*>(1));
    ASSERT_TRUE(step(1)) << "start";
    // ServerReflectionRequest{list_services: ""}: field 7, wire type 2, length 0.
    const std::string request_bytes("\x3a\x00", 2);
    grpc::Slice slice(request_bytes);
    grpc::ByteBuffer request(&slice, 1);
    call->Write(request, reinterpret_cast<void*>(2));
    ASSERT_TRUE(step(2)) << "write";
    grpc::ByteBuffer response;
    call->Read(&response, reinterpret_cast<void*>(3));
    ASSERT_TRUE(step(3)) << "read";
    call->WritesDone(reinterpret_cast<void*>(4));
    ASSERT_TRUE(step(4)) << "writes done";
    grpc::Status status;
    call->Finish(&status, reinterpret_cast<void*>(5));
    ASSERT_TRUE(step(5)) << "finish";
    EXPECT_TRUE(status.ok()) << status.error_message();
    cq.Shutdown();
    while (cq.Next(&tag, &ok)) {
    }

    // ServerReflectionResponse.list_services_response = 6: ListServiceResponse{repeated
    // ServiceResponse service = 1}, ServiceResponse{string name = 1}.
    const std::string bytes = Flatten(response);
    const auto lists = LengthDelimited(bytes, 6);
    ASSERT_TRUE(lists.has_value()) << "undecodable response";
    ASSERT_EQ(lists->size(), 1u) << "no list_services_response";
    const auto services = LengthDelimited(lists->front(), 1);
    ASSERT_TRUE(services.has_value());
    std::vector<std::string> names;
    for (const std::string& service : *services) {
        const auto name = LengthDelimited(service, 1);
        ASSERT_TRUE(name.has_value() && name->size() == 1);
        names.push_back(name->front());
    }
    std::ostringstream listed;
    for (const std::string& n : names) listed << n << " ";
    EXPECT_NE(std::find(names.begin(), names.end(), "terrain.v1.TerrainService"), names.end())
        << listed.str();
    EXPECT_NE(std::find(names.begin(), names.end(), "grpc.health.v1.Health"), names.end())
        << listed.str();
}

// ---------------------------------------------------------------------------------------------
// c. SIGTERM drains: a real tf-server process answers every update it already received, refuses
// new streams and exits 0.

int FreePort() {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0) return 0;
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = 0;
    socklen_t length = sizeof addr;
    int port = 0;
    if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0 &&
        getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &length) == 0) {
        port = ntohs(addr.sin_port);
    }
    close(fd);
    return port;
}

std::string ReadFile(const std::string& path) {
    std::ifstream file(path);
    std::stringstream text;
    text << file.rdbuf();
    return text.str();
}

// A child process, killed if the test leaves early.
struct Child {
    pid_t pid = -1;
    ~Child() {
        if (pid > 0) {
            kill(pid, SIGKILL);
            waitpid(pid, nullptr, 0);
        }
    }
    // The exit status within `timeout`, or nullopt.
    std::optional<int> Wait(std::chrono::milliseconds timeout) {
        const auto until = std::chrono::steady_clock::now() + timeout;
        while (std::chrono::steady_clock::now() < until) {
            int status = 0;
            if (waitpid(pid, &status, WNOHANG) == pid) {
                pid = -1;
                return status;
            }
            std::this_thread::sleep_for(20ms);
        }
        return std::nullopt;
    }
};

TEST(ServerMoreTest, SigtermAnswersEveryReceivedUpdateRefusesNewStreamsAndExitsZero) {
    TempFolder temp;
    const std::string log = temp.path + "/tf-server.log";
    const int port = FreePort();
    ASSERT_NE(port, 0);
    const std::string listen = "127.0.0.1:" + std::to_string(port);

    Child child;
    {
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                         0644);
        posix_spawn_file_actions_adddup2(&actions, 1, 2);
        std::string binary = TF_SERVER_BINARY, flag = "--listen";
        std::vector<char*> argv = {binary.data(), flag.data(), const_cast<char*>(listen.c_str()),
                                   nullptr};
        const int error =
            posix_spawn(&child.pid, binary.c_str(), &actions, nullptr, argv.data(), environ);
        posix_spawn_file_actions_destroy(&actions);
        ASSERT_EQ(error, 0) << std::strerror(error);
    }

    std::shared_ptr<grpc::Channel> channel = Connect(port);
    auto stub = v1::TerrainService::NewStub(channel);
    v1::GetTerrainInfoResponse info;
    bool serving = false;
    for (int attempt = 0; attempt < 100 && !serving; ++attempt) {
        grpc::ClientContext context;
        context.set_deadline(std::chrono::system_clock::now() + 200ms);
        context.set_wait_for_ready(true);
        serving = stub->GetTerrainInfo(&context, {}, &info).ok();
    }
    ASSERT_TRUE(serving) << ReadFile(log);

    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 20s);
    auto stream = stub->Follow(&context);
    const double cx = (info.min_x() + info.max_x()) / 2, cy = (info.min_y() + info.max_y()) / 2;
    {  // One round trip first, so the server surely holds the stream before the signal.
        v1::FollowRequest request;
        *request.add_updates() = Update(1, 0, cx, cy);
        v1::FollowResponse response;
        ASSERT_TRUE(stream->Write(request));
        ASSERT_TRUE(stream->Read(&response));
        ASSERT_EQ(response.results_size(), 1);
    }
    // 1,000 updates: 250 entities four times each, near the centre.
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> offset(-0.2, 0.2);
    const double wx = info.max_x() - info.min_x(), wy = info.max_y() - info.min_y();
    v1::FollowRequest request;
    for (uint64_t round = 0; round < 4; ++round) {
        for (uint64_t e = 0; e < 250; ++e) {
            *request.add_updates() =
                Update(e + 1, round + 1, cx + offset(rng) * wx, cy + offset(rng) * wy);
        }
    }
    ASSERT_TRUE(stream->Write(request));
    ASSERT_EQ(kill(child.pid, SIGTERM), 0);

    v1::FollowResponse response;
    ASSERT_TRUE(stream->Read(&response)) << ReadFile(log);
    ASSERT_EQ(response.results_size(), 1000);
    for (int i = 0; i < 1000; ++i) {
        EXPECT_EQ(response.results(i).entity_id(), request.updates(i).entity_id()) << i;
        EXPECT_EQ(response.results(i).sequence(), request.updates(i).sequence()) << i;
        EXPECT_NE(response.results(i).status(), v1::LOCATE_STATUS_UNSPECIFIED) << i;
    }

    // Once the server drains, a new stream is refused.
    bool draining = false;
    for (int i = 0; i < 150 && !draining; ++i) {
        draining = ReadFile(log).find("draining") != std::string::npos;
        if (!draining) std::this_thread::sleep_for(20ms);
    }
    ASSERT_TRUE(draining) << ReadFile(log);
    // The log line comes just before the main thread starts the shutdown, so a stream opened in
    // between (microseconds; more under TSan) is still taken: the first ones may be answered.
    bool refused = false;
    for (int attempt = 0; attempt < 50 && !refused; ++attempt) {
        grpc::ClientContext late_context;
        late_context.set_deadline(std::chrono::system_clock::now() + 2s);
        auto late = v1::TerrainService::NewStub(channel)->Follow(&late_context);
        v1::FollowRequest one;
        *one.add_updates() = Update(9, 0, cx, cy);
        v1::FollowResponse answer;
        const bool answered = late->Write(one) && late->Read(&answer);
        late->WritesDone();
        const grpc::Status status = late->Finish();
        refused = !answered && !status.ok();
        if (refused) RecordProperty("late_stream_status", static_cast<int>(status.error_code()));
        if (!refused) std::this_thread::sleep_for(20ms);
    }
    EXPECT_TRUE(refused) << "new streams were still answered after 50 tries, well into the drain";

    stream->WritesDone();
    const grpc::Status status = stream->Finish();
    EXPECT_TRUE(status.ok()) << status.error_code() << " " << status.error_message();

    const std::optional<int> exit = child.Wait(8s);
    ASSERT_TRUE(exit.has_value()) << "tf-server still running 8 s after SIGTERM\n" << ReadFile(log);
    EXPECT_TRUE(WIFEXITED(*exit)) << ReadFile(log);
    EXPECT_EQ(WEXITSTATUS(*exit), 0) << ReadFile(log);
    EXPECT_NE(ReadFile(log).find("stopped"), std::string::npos) << ReadFile(log);
}

// ---------------------------------------------------------------------------------------------
// d. Idle sessions expire: an entity not updated for more than idle_session_seconds (counted
// in whole seconds, so up to one more) starts afresh.

TEST(ServerMoreTest, IdleSessionsExpire) {
    std::shared_ptr<const ServedTerrain> served =
        MakeServedTerrain(Terrain::Make(testing::MustBuild(testing::GridInput(
                              40, 30, 10.0, 0.0, 0.0, testing::Hills, /*seed=*/7))),
                          "nas");
    ServerConfig config;
    config.listen_address = "127.0.0.1:0";
    config.idle_session_seconds = 1;
    std::unique_ptr<RunningServer> running = BuildServer(config, served);
    auto stub = v1::TerrainService::NewStub(Connect(running->port));
    {
        grpc::ClientContext context;
        v1::GetTerrainInfoResponse info;
        ASSERT_TRUE(stub->GetTerrainInfo(&context, {}, &info).ok());
        EXPECT_EQ(info.idle_session_seconds(), 1u);
    }

    // A point whose fresh locate costs more than one test, so a fresh session shows.
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> ux(5, 395), uy(5, 295);
    Vec2 p{};
    uint32_t fresh_cost = 0;
    for (int i = 0; i < 1000 && fresh_cost <= 1; ++i) {
        p = {ux(rng), uy(rng)};
        fresh_cost = served->locator->Locate(p).cost.triangle_tests;
    }
    ASSERT_GT(fresh_cost, 1u);

    grpc::ClientContext context;
    auto stream = stub->Follow(&context);
    auto send = [&](std::vector<v1::EntityUpdate> updates) {
        v1::FollowRequest request;
        for (auto& u : updates) *request.add_updates() = std::move(u);
        v1::FollowResponse response;
        EXPECT_TRUE(stream->Write(request));
        EXPECT_TRUE(stream->Read(&response));
        EXPECT_EQ(response.results_size(), request.updates_size());
        return response;
    };
    v1::FollowResponse r = send({Update(1, 0, p.x, p.y)});
    ASSERT_EQ(r.results_size(), 1);
    EXPECT_EQ(r.results(0).tests(), fresh_cost);
    r = send({Update(1, 1, p.x, p.y)});  // the session lives: one test
    ASSERT_EQ(r.results_size(), 1);
    EXPECT_EQ(r.results(0).tests(), 1u);

    std::this_thread::sleep_for(2500ms);  // over idle + 1 s: sessions live at least idle s
    // Another entity's update runs the sweep; then entity 1 again, at the same place.
    r = send({Update(2, 0, p.x, p.y), Update(1, 2, p.x, p.y)});
    ASSERT_EQ(r.results_size(), 2);
    EXPECT_EQ(r.results(0).tests(), fresh_cost);
    EXPECT_EQ(r.results(1).tests(), fresh_cost) << "entity 1's idle session was not expired";
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());
}

// ---------------------------------------------------------------------------------------------
// e. SamplePath stops at a blocked triangle, its last sample BLOCKED.

TEST(ServerMoreTest, SamplePathStopsAtABlockedStrip) {
    // 40 x 10 cells of 10 m; the triangles with centroid x in [200, 220) are blocked.
    MeshInput input = testing::GridInput(40, 10, 10.0, 0.0, 0.0, testing::Hills);
    constexpr double kStripMin = 200, kStripMax = 220;
    input.attributes.clear();
    for (const auto& t : input.triangles) {
        const double x = (input.points[t[0]].x + input.points[t[1]].x + input.points[t[2]].x) / 3;
        input.attributes.push_back(
            TriangleAttributes::Make(x >= kStripMin && x < kStripMax, /*material=*/0));
    }
    std::shared_ptr<const ServedTerrain> served =
        MakeServedTerrain(Terrain::Make(testing::MustBuild(input)), "nas");
    ServerConfig config;
    config.listen_address = "127.0.0.1:0";
    std::unique_ptr<RunningServer> running = BuildServer(config, served);
    auto stub = v1::TerrainService::NewStub(Connect(running->port));

    v1::SamplePathRequest request;
    for (const Vec2 v : {Vec2{15, 52}, Vec2{120, 47}, Vec2{385, 55}}) {
        v1::Point2& p = *request.add_vertices();
        p.set_x(v.x);
        p.set_y(v.y);
    }
    request.set_spacing(7.0);
    grpc::ClientContext context;
    v1::SamplePathResponse response;
    ASSERT_TRUE(stub->SamplePath(&context, request, &response).ok());
    EXPECT_TRUE(response.blocked());
    ASSERT_GE(response.samples_size(), 2);
    const v1::PathSample& last = response.samples(response.samples_size() - 1);
    EXPECT_EQ(last.status(), v1::LOCATE_STATUS_BLOCKED);
    // It stopped where the path meets the strip (its west edge at x = 200), not before or beyond.
    EXPECT_NEAR(last.position().x(), kStripMin, 1e-6);
    EXPECT_LE(last.distance(), response.length());
    EXPECT_TRUE(last.has_triangle());  // the last allowed triangle, west of the strip
    EXPECT_FALSE(std::isnan(last.height()));
    double previous = -1;
    for (int i = 0; i < response.samples_size(); ++i) {
        const v1::PathSample& s = response.samples(i);
        if (i + 1 < response.samples_size()) {
            EXPECT_EQ(s.status(), v1::LOCATE_STATUS_OK) << i;
            EXPECT_LT(s.position().x(), kStripMin) << i;
        }
        EXPECT_GT(s.distance(), previous) << i;
        previous = s.distance();
    }
    // Every spacing from 0 up to the stop point, then the stop point.
    const auto regular = static_cast<int>(std::floor(last.distance() / 7.0)) + 1;
    EXPECT_EQ(response.samples_size(), regular + (std::fmod(last.distance(), 7.0) == 0 ? 0 : 1));
}

}  // namespace
}  // namespace terrain::server
