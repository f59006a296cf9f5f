// Edits across replicas (tf-server --edit-feed): replicas on one pack and a redis-server of the
// test's own apply every edit, whichever replica took it, in one order and at the same versions,
// with the same heights as the oracle; a replica started or restarted later catches up before it
// serves; a log with edits made without the feed, and an unreachable feed, are refused saying
// why. And the client's version floor: a replica behind the version a client has seen refuses
// with UNAVAILABLE.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <thread>

#include "edit_log.h"
#include "edit_test_support.h"
#include "terrain/client/follower.h"
#include "terrain/core_locators.h"

extern char** environ;

namespace terrain::server {
namespace {

namespace fs = std::filesystem;
using testkit::CoreEdit;
using testkit::Edit;
using testkit::PackOfBundled;
using testkit::Raise;
using testkit::Serve;

int FreePort() {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t length = sizeof address;
    EXPECT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&address), length), 0);
    EXPECT_EQ(getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length), 0);
    close(fd);
    return ntohs(address.sin_port);
}

bool Listening(int port) {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    address.sin_port = htons(static_cast<uint16_t>(port));
    const bool connected = connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
    close(fd);
    return connected;
}

// A redis-server (scripts/setup installs it) on a free loopback port, its files in `dir`,
// every write fsync'd; killed when the test ends.
class RedisProcess {
  public:
    explicit RedisProcess(const std::string& dir) : port_(FreePort()) {
        fs::create_directories(dir);
        const std::string port = std::to_string(port_);
        std::vector<std::string> args = {"redis-server",
                                         "--port",
                                         port,
                                         "--bind",
                                         "127.0.0.1",
                                         "--dir",
                                         dir,
                                         "--appendonly",
                                         "yes",
                                         "--appendfsync",
                                         "always",
                                         "--save",
                                         "",
                                         "--logfile",
                                         dir + "/redis.log"};
        std::vector<char*> argv;
        for (std::string& a : args) argv.push_back(a.data());
        argv.push_back(nullptr);
        if (posix_spawnp(&pid_, "redis-server", nullptr, nullptr, argv.data(), environ) != 0) {
            pid_ = -1;
            ADD_FAILURE() << "cannot run redis-server (scripts/setup installs it)";
            return;
        }
        EXPECT_TRUE(testkit::Eventually([&] { return Listening(port_); }, std::chrono::seconds(20)))
            << "redis-server did not listen on " << port_;
    }
    ~RedisProcess() { Kill(); }
    RedisProcess(const RedisProcess&) = delete;
    RedisProcess& operator=(const RedisProcess&) = delete;

    void Kill() {
        if (pid_ <= 0) return;
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
        pid_ = -1;
    }
    [[nodiscard]] std::string url() const { return "redis://127.0.0.1:" + std::to_string(port_); }

  private:
    int port_;
    pid_t pid_ = -1;
};

uint64_t VersionOf(int port) {
    v1::GetTerrainInfoResponse info;
    grpc::ClientContext context;
    EXPECT_TRUE(testkit::StubFor(port)->GetTerrainInfo(&context, {}, &info).ok());
    return info.terrain_version();
}

std::vector<double> HeightsAt(int port, const std::vector<Vec2>& points) {
    v1::QueryHeightsRequest request;
    for (const Vec2& p : points) {
        v1::Point2& q = *request.add_points();
        q.set_x(p.x);
        q.set_y(p.y);
    }
    v1::QueryHeightsResponse response;
    grpc::ClientContext context;
    const grpc::Status status = testkit::StubFor(port)->QueryHeights(&context, request, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    std::vector<double> heights;
    for (const v1::HeightResult& r : response.results()) heights.push_back(r.height());
    return heights;
}

class EditFeedTest : public ::testing::Test {
  protected:
    EditFeedTest()
        : folder_("feed"),
          pack(folder_.path + "/bundled"),
          base(PackOfBundled(pack)),
          b(base.terrain.bounds()),
          edge(base.terrain.mean_edge_length()) {}

    // A folder of the test's (a replica's --edits-dir).
    [[nodiscard]] std::string Dir(const std::string& name) const {
        const std::string path = folder_.path + "/" + name;
        fs::create_directories(path);
        return path;
    }
    // Edit k's place: on a diagonal, apart from the others.
    [[nodiscard]] Vec2 Place(int k) const {
        const double t = (k % 9 + 1) / 10.0;
        return {b.min_x + t * (b.max_x - b.min_x), b.min_y + (1 - t) * (b.max_y - b.min_y)};
    }
    [[nodiscard]] std::vector<Vec2> Probes() const {
        std::vector<Vec2> points;
        for (int i = 0; i < 400; ++i) {
            const double u = (i % 20 + 0.5) / 20, v = (i / 20 + 0.5) / 20;
            points.push_back(
                {b.min_x + u * (b.max_x - b.min_x), b.min_y + v * (b.max_y - b.min_y)});
        }
        return points;
    }

    testkit::TempFolder folder_;
    const std::string pack;
    const PreparedTerrain base;
    const Bounds b;
    const double edge;
};

TEST_F(EditFeedTest, ReplicasApplyEveryEditInTheFeedsOrderAndALateOneCatchesUpBeforeServing) {
    RedisProcess redis(Dir("redis"));
    auto a = Serve(pack, Dir("a"), redis.url());
    auto c = Serve(pack, Dir("c"), redis.url());
    std::vector<v1::EditTerrainRequest> edits;
    for (int k = 0; k < 8; ++k) {
        edits.push_back(Raise(Place(k), 4 * edge, 5 + k, "edit-" + std::to_string(k)));
        RunningServer& taker = k % 2 == 0 ? *a : *c;
        v1::EditTerrainResponse r;
        const grpc::Status status = Edit(taker.port, edits.back(), r);
        ASSERT_TRUE(status.ok()) << status.error_message();
        // Answered once the replica that took it applied it: its version is the feed's order.
        EXPECT_EQ(r.terrain_version(), static_cast<uint64_t>(k + 1));
        EXPECT_FALSE(r.feed_position().empty());
        EXPECT_FALSE(r.repeated_edit());
    }
    // A retry through the other replica: answered as applied, not applied again.
    v1::EditTerrainResponse again;
    ASSERT_TRUE(Edit(c->port, edits[2], again).ok());
    EXPECT_TRUE(again.repeated_edit());
    EXPECT_EQ(again.terrain_version(), 3U);

    // The oracle: the edits in order on the pack's terrain.
    std::vector<EditedTerrain> steps;
    for (const auto& e : edits) {
        steps.push_back(
            ApplyEdit(steps.empty() ? base.terrain : steps.back().terrain, CoreEdit(e)));
    }
    const auto oracle = MakeCoreLocator("brute", steps.back().terrain);
    const std::vector<Vec2> probes = Probes();
    std::vector<double> expected;
    for (const Vec2& p : probes) expected.push_back(oracle->Locate(p).height);

    ASSERT_TRUE(
        testkit::Eventually([&] { return VersionOf(c->port) == 8; }, std::chrono::seconds(10)));
    EXPECT_EQ(VersionOf(a->port), 8U);
    // A replica started now (no log of its own) has applied the feed before it answers.
    auto late = Serve(pack, Dir("late"), redis.url());
    EXPECT_EQ(VersionOf(late->port), 8U);
    for (RunningServer* replica : {a.get(), c.get(), late.get()}) {
        const std::vector<double> heights = HeightsAt(replica->port, probes);
        ASSERT_EQ(heights.size(), probes.size());
        for (size_t i = 0; i < probes.size(); ++i) {
            ASSERT_EQ(heights[i], expected[i]) << "probe " << i << " on port " << replica->port;
        }
    }

    // One replica gone while two more edits are made; restarted, it replays its own log and
    // reads on from the entry it ends with.
    c.reset();
    v1::EditTerrainResponse r;
    ASSERT_TRUE(Edit(late->port, Raise(Place(0), 3 * edge, 2, "edit-8"), r).ok());
    ASSERT_TRUE(Edit(a->port, Raise(Place(1), 3 * edge, 2, "edit-9"), r).ok());
    EXPECT_EQ(r.terrain_version(), 10U);
    c = Serve(pack, Dir("c"), redis.url());
    EXPECT_EQ(VersionOf(c->port), 10U);
    EXPECT_EQ(HeightsAt(c->port, probes), HeightsAt(a->port, probes));
    // Its log holds each edit once, in the feed's order, with its entry.
    const uint64_t pack_id = c->service->catalogue().Get()->Find("")->pack_id;
    std::vector<v1::LoggedEdit> records;
    c.reset();
    const EditLog log(Dir("c") + "/bundled.edits", pack_id, records);
    ASSERT_EQ(records.size(), 10U);
    for (size_t i = 1; i < records.size(); ++i) {
        EXPECT_EQ(records[i].terrain_version(), i + 1);
        EXPECT_TRUE(FeedPositionBefore(records[i - 1].feed_position(), records[i].feed_position()));
    }
}

TEST_F(EditFeedTest, ALogTheFeedCannotContinueAndAnUnreachableFeedAreRefusedSayingWhy) {
    RedisProcess redis(Dir("redis"));
    {
        // An edit made without the feed: the other replicas never saw it.
        auto alone = Serve(pack, Dir("alone"));
        v1::EditTerrainResponse r;
        ASSERT_TRUE(Edit(alone->port, Raise(Place(3), 4 * edge, 5), r).ok());
    }
    try {
        (void)Serve(pack, Dir("alone"), redis.url());
        ADD_FAILURE() << "a log with edits made without the feed was followed";
    } catch (const std::exception& error) {
        EXPECT_NE(std::string(error.what()).find("made without the feed"), std::string::npos)
            << error.what();
    }
    {
        auto fed = Serve(pack, Dir("fed"), redis.url());
        v1::EditTerrainResponse r;
        ASSERT_TRUE(Edit(fed->port, Raise(Place(3), 4 * edge, 5, "x"), r).ok());
    }
    // The feed loses its data (a Redis without persistence restarted): the replica's last entry
    // is not there any more, so it refuses to start rather than disagree with the others.
    redis.Kill();
    fs::remove_all(Dir("redis"));
    RedisProcess empty(Dir("redis"));
    try {
        (void)Serve(pack, Dir("fed"), empty.url());
        ADD_FAILURE() << "a replica followed a feed that lost its edits";
    } catch (const std::exception& error) {
        EXPECT_NE(std::string(error.what()).find("no longer holds entry"), std::string::npos)
            << error.what();
    }
    // No feed at all: the replica serves its log's version; edits are refused, saying so.
    empty.Kill();
    auto cut_off = Serve(pack, Dir("cut-off"), empty.url());
    v1::EditTerrainResponse r;
    const grpc::Status status = Edit(cut_off->port, Raise(Place(4), 4 * edge, 5), r);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE);
    EXPECT_NE(status.error_message().find("edit feed"), std::string::npos)
        << status.error_message();
    EXPECT_EQ(VersionOf(cut_off->port), 0U);
}

TEST_F(EditFeedTest, AReplicaBehindTheVersionAClientHasSeenRefusesWithUnavailable) {
    auto running = Serve(pack, Dir("floor"));
    v1::EditTerrainResponse r;
    ASSERT_TRUE(Edit(running->port, Raise(Place(2), 4 * edge, 5), r).ok());
    ASSERT_EQ(r.terrain_version(), 1U);
    auto stub = testkit::StubFor(running->port);
    const Vec2 at = Place(2);
    for (const uint64_t floor : {uint64_t{0}, uint64_t{1}, uint64_t{2}}) {
        SCOPED_TRACE(floor);
        const grpc::StatusCode want =
            floor <= 1 ? grpc::StatusCode::OK : grpc::StatusCode::UNAVAILABLE;
        v1::QueryHeightsRequest query;
        query.add_points()->set_x(at.x);
        query.mutable_points(0)->set_y(at.y);
        query.set_min_terrain_version(floor);
        v1::QueryHeightsResponse answer;
        grpc::ClientContext query_context;
        const grpc::Status status = stub->QueryHeights(&query_context, query, &answer);
        EXPECT_EQ(status.error_code(), want);
        if (!status.ok()) {
            EXPECT_NE(status.error_message().find("serves terrain version 1, older than the "
                                                  "version 2"),
                      std::string::npos)
                << status.error_message();
        }
        v1::SamplePathRequest path;
        *path.add_vertices() = query.points(0);
        path.set_spacing(edge);
        path.set_min_terrain_version(floor);
        v1::SamplePathResponse samples;
        grpc::ClientContext path_context;
        EXPECT_EQ(stub->SamplePath(&path_context, path, &samples).error_code(), want);

        grpc::ClientContext follow_context;
        auto stream = stub->Follow(&follow_context);
        v1::FollowRequest follow;
        *follow.add_updates() = testkit::Update(1, 1, at.x, at.y);
        follow.set_min_terrain_version(floor);
        ASSERT_TRUE(stream->Write(follow));
        v1::FollowResponse followed;
        EXPECT_EQ(stream->Read(&followed), floor <= 1);
        if (floor <= 1) {
            EXPECT_EQ(followed.terrain_version(), 1U);
            stream->WritesDone();
            EXPECT_FALSE(stream->Read(&followed));
        }
        EXPECT_EQ(stream->Finish().error_code(), want);
    }
}

TEST_F(EditFeedTest, AFollowersUpdatesWaitForAServerBehindItsVersionAndAreAnsweredOnceItHasIt) {
    auto running = Serve(pack, Dir("waits"));
    client::FollowerOptions options;
    options.min_terrain_version = 1;  // seen elsewhere; this server is at 0
    options.initial_backoff = std::chrono::milliseconds(20);
    options.max_backoff = std::chrono::milliseconds(100);
    std::atomic<uint64_t> answered{0};
    std::atomic<double> height{0};
    client::Follower follower(
        testkit::ChannelTo(running->port),
        [&](const v1::EntityResult& r) {
            height = r.height();
            ++answered;
        },
        options);
    const Vec2 at = Place(5);
    const client::EntityUpdate update{7, at.x, at.y};
    follower.Send(std::span(&update, 1));
    EXPECT_FALSE(follower.Flush(std::chrono::steady_clock::now() + std::chrono::seconds(1)));
    EXPECT_EQ(answered.load(), 0U) << "answered from older ground than the client has seen";
    const v1::EditTerrainRequest raise = Raise(at, 4 * edge, 25);
    v1::EditTerrainResponse r;
    ASSERT_TRUE(Edit(running->port, raise, r).ok());
    ASSERT_TRUE(follower.Flush(std::chrono::steady_clock::now() + std::chrono::seconds(20)));
    EXPECT_EQ(answered.load(), 1U);
    EXPECT_EQ(follower.stats().terrain_version, 1U);
    EXPECT_GE(follower.stats().reconnects, 1U);
    const EditedTerrain want = ApplyEdit(base.terrain, CoreEdit(raise));
    EXPECT_EQ(height.load(), MakeCoreLocator("brute", want.terrain)->Locate(at).height);
}

}  // namespace
}  // namespace terrain::server
