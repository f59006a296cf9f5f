// Follower against in-process tf-servers on loopback ports: random walks answered exactly once,
// in order, with the oracle's ground; a server restart mid-run with updates in flight; hints
// resuming entities on the new server; permanent errors; giving up; releases.
#include "terrain/client/follower.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <map>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "client_test_support.h"
#include "terrain/client/channel.h"
#include "terrain/client/result_queue.h"
#include "terrain/client/terrain_client.h"
#include "test_meshes.h"

namespace terrain::client {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using testing::Collector;

// `entities` random-waypoint walks of `steps` positions, steps of 3 m, inside the terrain.
std::vector<std::vector<Vec2>> Walks(int entities, size_t steps, uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::vector<std::vector<Vec2>> walks;
    for (int e = 0; e < entities; ++e) {
        walks.push_back(terrain::testing::RandomWaypointWalk(testing::Inner(), 3.0, steps, rng));
    }
    return walks;
}

uint64_t EntityId(size_t e) { return 1000 + 17 * e; }

// Step `s` of every walk as one message.
void SendStep(Follower& follower, const std::vector<std::vector<Vec2>>& walks, size_t s) {
    std::vector<EntityUpdate> updates;
    for (size_t e = 0; e < walks.size(); ++e) {
        updates.push_back({EntityId(e), walks[e][s].x, walks[e][s].y});
    }
    follower.Send(updates);
}

// Any collector of results by entity (Collector for rows, ColumnCollector for columns).
template <typename ResultsByEntity>
int ExpectAllAnswered(const ResultsByEntity& collector,
                      const std::vector<std::vector<Vec2>>& walks) {
    const auto results = collector.Results();
    EXPECT_EQ(results.size(), walks.size());
    int failures = 0;
    for (size_t e = 0; e < walks.size(); ++e) {
        const auto it = results.find(EntityId(e));
        if (it == results.end()) {
            ADD_FAILURE() << "entity " << EntityId(e) << " has no results";
            ++failures;
            continue;
        }
        failures += testing::ExpectWalkAnswered(it->second, walks[e],
                                                "entity " + std::to_string(EntityId(e)));
    }
    return failures;
}

FollowerOptions FastOptions() {
    FollowerOptions options;
    options.initial_backoff = 20ms;
    options.max_backoff = 200ms;
    options.give_up_after = 20s;
    return options;
}

class FollowerTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() { server_ = testing::StartServer().release(); }
    static void TearDownTestSuite() { delete server_; }
    static std::shared_ptr<grpc::Channel> Channel() {
        return MakeChannel(testing::Target(server_->port));
    }
    static inline server::RunningServer* server_ = nullptr;
};

TEST_F(FollowerTest, TwentyWalkersAreAnsweredOnceInOrderWithTheOraclesGround) {
    const auto walks = Walks(20, 200, 11);
    Collector collector;
    {
        Follower follower(Channel(), collector.Callback());
        for (size_t s = 0; s < 200; ++s) SendStep(follower, walks, s);
        ASSERT_TRUE(follower.Flush(Clock::now() + 30s));
        const FollowerStats stats = follower.stats();
        EXPECT_EQ(stats.sent_updates, 4000u);
        EXPECT_EQ(stats.answered, 4000u);
        EXPECT_EQ(stats.reconnects, 0u);
        EXPECT_EQ(stats.resent_updates, 0u);
        EXPECT_EQ(stats.duplicates_dropped, 0u);
        const auto results = collector.Results();
        for (size_t e = 0; e < walks.size(); ++e) {
            const std::optional<v1::TriangleRef> hint = follower.LastHint(EntityId(e));
            ASSERT_TRUE(hint.has_value());
            EXPECT_EQ(hint->triangle(), results.at(EntityId(e)).back().triangle().triangle());
            EXPECT_EQ(hint->pack_id(), testing::SharedTerrain()->pack_id);
        }
        EXPECT_FALSE(follower.LastHint(1).has_value());
    }
    EXPECT_EQ(ExpectAllAnswered(collector, walks), 0);
}

TEST_F(FollowerTest, SendsFromManyThreadsAreAllAnswered) {
    const auto walks = Walks(8, 100, 12);
    Collector collector;
    Follower follower(Channel(), collector.Callback());
    std::vector<std::thread> threads;
    for (size_t e = 0; e < walks.size(); ++e) {
        threads.emplace_back([&, e] {
            for (const Vec2& p : walks[e]) {
                const EntityUpdate u{EntityId(e), p.x, p.y};
                follower.Send(std::span(&u, 1));
            }
        });
    }
    for (std::thread& t : threads) t.join();
    ASSERT_TRUE(follower.Flush(Clock::now() + 30s));
    EXPECT_EQ(ExpectAllAnswered(collector, walks), 0);
}

// Steps [from, to) of every walk as one message, step by step (an entity updated several times
// in one message is answered in that order). [Limit: (to - from) * walks <= kMaxBatch]
void SendSteps(Follower& follower, const std::vector<std::vector<Vec2>>& walks, size_t from,
               size_t to) {
    std::vector<EntityUpdate> updates;
    for (size_t s = from; s < to; ++s) {
        for (size_t e = 0; e < walks.size(); ++e) {
            updates.push_back({EntityId(e), walks[e][s].x, walks[e][s].y});
        }
    }
    follower.Send(updates);
}

// Sends every step of `walks` in messages of kPerMessage steps (send_steps(from, to)), with
// the server on `port` restarted under it until a restart left updates to re-send; then checks
// that the collector has every update answered once, in order, with the oracle's ground.
constexpr size_t kRestartSteps = 1200, kPerMessage = 25;  // 20 entities x 25 steps = kMaxBatch
template <typename ResultsByEntity, typename SendStepsFn>
void ExpectAnsweredAcrossRestarts(Follower& follower, const ResultsByEntity& collector, int port,
                                  const std::vector<std::vector<Vec2>>& walks,
                                  SendStepsFn send_steps) {
    auto server = testing::StartServer(port);
    size_t s = 0;
    auto send = [&](size_t messages) {
        for (size_t m = 0; m < messages; ++m, s += kPerMessage) send_steps(s, s + kPerMessage);
    };
    send(2);
    // A burst, then the server goes at once: some of it is written and unanswered, the rest
    // still queued. The server may still answer it all first on a loaded machine, so up to five
    // restarts, each from a working stream, until one leaves updates to re-send.
    for (int round = 0; round < 5 && follower.stats().resent_updates == 0; ++round) {
        ASSERT_TRUE(follower.Flush(Clock::now() + 30s));
        send(8);
        server->Shutdown(0ms);
        server.reset();
        send(1);  // while no server runs
        std::this_thread::sleep_for(100ms);
        server = testing::StartServer(port);
    }
    while (s < kRestartSteps) send(1);
    ASSERT_TRUE(follower.Flush(Clock::now() + 30s));

    const FollowerStats stats = follower.stats();
    EXPECT_EQ(stats.sent_updates, walks.size() * kRestartSteps);
    EXPECT_EQ(stats.answered, walks.size() * kRestartSteps);
    EXPECT_GE(stats.reconnects, 1u);
    EXPECT_GE(stats.resent_updates, 1u);
    EXPECT_EQ(stats.duplicates_dropped, 0u);
    EXPECT_EQ(ExpectAllAnswered(collector, walks), 0);
}

TEST(FollowerRestart, EveryUpdateIsAnsweredOnceInOrderAcrossAServerRestart) {
    const int port = testing::FreePort();
    const auto walks = Walks(20, kRestartSteps, 13);
    Collector collector;
    Follower follower(MakeChannel(testing::Target(port)), collector.Callback(), FastOptions());
    ExpectAnsweredAcrossRestarts(follower, collector, port, walks, [&](size_t from, size_t to) {
        SendSteps(follower, walks, from, to);
    });
}

TEST(FollowerRestart, HintsResumeEachEntityOnTheNewServerAtOneTest) {
    const int port = testing::FreePort();
    auto server_a = testing::StartServer(port);
    ResultQueue queue;
    Follower follower(MakeChannel(testing::Target(port)), queue.Callback(), FastOptions());
    std::mt19937_64 rng(14);
    const Bounds b = testing::Inner(5);
    std::uniform_real_distribution<double> ux(b.min_x, b.max_x), uy(b.min_y, b.max_y);
    std::vector<EntityUpdate> first, second;
    for (uint64_t e = 1; e <= 30; ++e) {
        first.push_back({e, ux(rng), uy(rng)});
        second.push_back({e, first.back().x + 0.001, first.back().y + 0.001});
    }
    follower.Send(first);
    ASSERT_TRUE(follower.Flush(Clock::now() + 30s));
    server_a->Shutdown(0ms);
    server_a.reset();
    auto server_b = testing::StartServer(port);
    follower.Send(second);
    ASSERT_TRUE(follower.Flush(Clock::now() + 30s));
    EXPECT_GE(follower.stats().reconnects, 1u);

    int same_triangle = 0;
    for (size_t i = 0; i < first.size() + second.size(); ++i) {
        const std::optional<v1::EntityResult> r = queue.TryPop();
        ASSERT_TRUE(r.has_value());
        if (r->sequence() != 2) continue;
        const EntityUpdate& u = second[r->entity_id() - 1];
        const EntityUpdate& before = first[r->entity_id() - 1];
        const LocateResult now = testing::Oracle().Locate({u.x, u.y});
        ASSERT_EQ(r->triangle().triangle(), now.triangle);
        if (testing::Oracle().Locate({before.x, before.y}).triangle == now.triangle) {
            ++same_triangle;
            EXPECT_EQ(r->tests(), 1u) << "entity " << r->entity_id() << " did not resume";
        }
    }
    EXPECT_GT(same_triangle, 20);
}

// A body's footprint goes with its first update on every stream: after the server restarts,
// every answer is still a body's, each contact with the oracle's ground where it stands.
TEST(FollowerRestart, BodiesAreDeclaredAgainOnTheNewServer) {
    const int port = testing::FreePort();
    auto server = testing::StartServer(port);
    ResultQueue queue;
    Follower follower(MakeChannel(testing::Target(port)), queue.Callback(), FastOptions());
    v1::Footprint car;
    for (const auto& [x, y] : {std::pair{3.0, 1.5}, {3.0, -1.5}, {-3.0, 1.5}, {-3.0, -1.5}}) {
        v1::Point2& c = *car.add_contacts();
        c.set_x(x);
        c.set_y(y);
    }
    constexpr uint64_t kCars = 10;
    for (uint64_t e = 1; e <= kCars; ++e) follower.DeclareBody(e, car);
    std::mt19937_64 rng(15);
    const Bounds b = testing::Inner(10);
    std::uniform_real_distribution<double> ux(b.min_x, b.max_x), uy(b.min_y, b.max_y);
    std::vector<EntityUpdate> sent;
    auto send_round = [&] {
        std::vector<EntityUpdate> round;
        for (uint64_t e = 1; e <= kCars; ++e)
            round.push_back({e, ux(rng), uy(rng), 0.1 * static_cast<double>(e)});
        follower.Send(round);
        sent.insert(sent.end(), round.begin(), round.end());
    };
    send_round();
    send_round();
    ASSERT_TRUE(follower.Flush(Clock::now() + 30s));
    server->Shutdown(0ms);
    server.reset();
    server = testing::StartServer(port);
    send_round();
    ASSERT_TRUE(follower.Flush(Clock::now() + 30s));
    EXPECT_GE(follower.stats().reconnects, 1u);

    for (size_t i = 0; i < sent.size(); ++i) {
        const std::optional<v1::EntityResult> r = queue.TryPop();
        ASSERT_TRUE(r.has_value());
        ASSERT_TRUE(r->has_body()) << "entity " << r->entity_id() << " update " << r->sequence();
        ASSERT_EQ(r->body().contacts_size(), 4);
        const EntityUpdate& u = sent[(r->sequence() - 1) * kCars + r->entity_id() - 1];
        const double c = std::cos(u.heading), s = std::sin(u.heading);
        for (int k = 0; k < 4; ++k) {
            const v1::Point2& offset = car.contacts(k);
            const Vec2 at{u.x + offset.x() * c - offset.y() * s,
                          u.y + offset.x() * s + offset.y() * c};
            const LocateResult truth = testing::Oracle().Locate(at);
            ASSERT_EQ(r->body().contacts(k).status(), v1::LOCATE_STATUS_OK);
            EXPECT_EQ(r->body().contacts(k).height(), truth.height);
        }
        EXPECT_EQ(r->status(), v1::LOCATE_STATUS_OK);
        EXPECT_TRUE(r->body().has_pose());
    }
}

TEST_F(FollowerTest, ABatchOverTheLimitIsPermanentAndFlushFails) {
    std::promise<grpc::Status> failed;
    std::atomic<int> errors{0};
    Follower follower(
        Channel(), [](const v1::EntityResult&) {}, FastOptions(),
        [&](const grpc::Status& status) {
            if (errors++ == 0) failed.set_value(status);
        });
    const std::vector<EntityUpdate> updates(testing::kMaxBatch + 1,
                                            EntityUpdate{1, 500010, 4000010});
    follower.Send(updates);
    auto future = failed.get_future();
    ASSERT_EQ(future.wait_for(10s), std::future_status::ready);
    const grpc::Status status = future.get();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(status.error_message().find("max_batch_updates = 500"), std::string::npos)
        << status.error_message();
    const auto start = Clock::now();
    EXPECT_FALSE(follower.Flush(Clock::now() + 10s));
    EXPECT_LT(Clock::now() - start, 1s);         // at once: the follower failed
    follower.Send(std::span(updates).first(1));  // ignored, no crash
    EXPECT_EQ(follower.stats().reconnects, 0u);
    EXPECT_EQ(errors.load(), 1);
}

TEST(FollowerPushback, ARateLimitedStreamWaitsOutThePushbackAndLosesNothing) {
    server::ServerConfig config;
    config.limits.max_client_updates_per_second = testing::kMaxBatch * 2;  // 1,000 a second
    auto server = testing::StartServer(config);
    Collector collector;
    std::atomic<int> errors{0};
    Follower follower(MakeChannel(testing::Target(server->port)), collector.Callback(),
                      FastOptions(), [&](const grpc::Status&) { ++errors; });
    // 3,000 updates at once: the first two seconds' worth are refused with a pushback, so the
    // follower reconnects after it and resends, in order, until every one is answered.
    const auto walks = Walks(50, 60, 11);
    for (size_t s = 0; s < 60; ++s) SendStep(follower, walks, s);
    EXPECT_TRUE(follower.Flush(Clock::now() + 20s));
    EXPECT_EQ(errors.load(), 0);
    EXPECT_EQ(ExpectAllAnswered(collector, walks), 0);
    EXPECT_GT(follower.stats().reconnects, 0u);
    EXPECT_GT(server->service->metrics()->Refusals(server::Limit::kClientUpdatesPerSecond), 0u);
}

// A Follow service that reads every message and never answers: a replica cut off behind a proxy
// that keeps the client's connection open.
class SilentService final : public v1::TerrainService::CallbackService {
  public:
    grpc::ServerBidiReactor<v1::FollowRequest, v1::FollowResponse>* Follow(
        grpc::CallbackServerContext* /*context*/) override {
        class Reactor final
            : public grpc::ServerBidiReactor<v1::FollowRequest, v1::FollowResponse> {
          public:
            explicit Reactor(std::atomic<int>& streams) {
                ++streams;
                StartRead(&request_);
            }
            void OnReadDone(bool ok) override {
                if (ok) {
                    StartRead(&request_);
                } else {
                    Finish(grpc::Status::CANCELLED);
                }
            }
            void OnDone() override { delete this; }

          private:
            v1::FollowRequest request_;
        };
        return new Reactor(streams);
    }
    std::atomic<int> streams{0};
};

TEST(FollowerStall, AStreamThatStopsAnsweringIsCancelledAndItsUpdatesResent) {
    SilentService service;
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(&service);
    std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
    ASSERT_NE(port, 0);
    FollowerOptions options = FastOptions();
    options.answer_timeout = 200ms;
    std::atomic<int> errors{0};
    {
        Collector collector;
        Follower follower(MakeChannel(testing::Target(port)), collector.Callback(), options,
                          [&](const grpc::Status&) { ++errors; });
        const auto walks = Walks(3, 2, 5);
        SendStep(follower, walks, 0);
        EXPECT_FALSE(follower.Flush(Clock::now() + 1500ms));  // nothing answers
        const FollowerStats stats = follower.stats();
        EXPECT_GE(stats.stalls, 2u);      // each silent stream cancelled after 200 ms ...
        EXPECT_GE(stats.reconnects, 2u);  // ... and the updates written again on a new one
        EXPECT_GE(stats.resent_updates, 6u);
        EXPECT_GE(service.streams.load(), 3);
        EXPECT_EQ(errors.load(), 0);  // a stall is transient: the follower goes on
    }
    server->Shutdown();
}

TEST_F(FollowerTest, TooManyEntitiesIsPermanent) {
    std::promise<grpc::Status> failed;
    Follower follower(
        Channel(), [](const v1::EntityResult&) {}, FastOptions(),
        [&](const grpc::Status& status) { failed.set_value(status); });
    std::vector<EntityUpdate> updates;
    for (uint64_t e = 0; e <= testing::kMaxEntities; ++e) updates.push_back({e, 500010, 4000010});
    follower.Send(updates);
    auto future = failed.get_future();
    ASSERT_EQ(future.wait_for(10s), std::future_status::ready);
    EXPECT_EQ(future.get().error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_FALSE(follower.Flush(Clock::now() + 1s));
}

TEST(Follower, GivesUpWhenNoServerAnswersForGiveUpAfter) {
    std::promise<grpc::Status> failed;
    FollowerOptions options = FastOptions();
    options.give_up_after = 400ms;
    const auto start = Clock::now();
    Follower follower(
        MakeChannel(testing::Target(testing::FreePort())), [](const v1::EntityResult&) {}, options,
        [&](const grpc::Status& status) { failed.set_value(status); });
    const EntityUpdate u{1, 500010, 4000010};
    follower.Send(std::span(&u, 1));
    EXPECT_FALSE(follower.Flush(Clock::now() + 10s));
    auto future = failed.get_future();
    ASSERT_EQ(future.wait_for(1s), std::future_status::ready);
    EXPECT_EQ(future.get().error_code(), grpc::StatusCode::UNAVAILABLE);
    EXPECT_GE(Clock::now() - start, 400ms);
    EXPECT_LT(Clock::now() - start, 5s);
}

TEST_F(FollowerTest, ReleaseForgetsTheHintAndNumberingGoesOn) {
    ResultQueue queue;
    Follower follower(Channel(), queue.Callback());
    const EntityUpdate u{7, 500100.5, 4000100.5};
    follower.Send(std::span(&u, 1));
    ASSERT_TRUE(follower.Flush(Clock::now() + 10s));
    ASSERT_TRUE(follower.LastHint(7).has_value());
    const uint64_t id = 7;
    follower.Release(std::span(&id, 1));
    EXPECT_FALSE(follower.LastHint(7).has_value());
    follower.Send(std::span(&u, 1));
    ASSERT_TRUE(follower.Flush(Clock::now() + 10s));
    ASSERT_EQ(queue.size(), 2u);
    EXPECT_EQ(queue.TryPop()->sequence(), 1u);
    const v1::EntityResult again = *queue.TryPop();
    EXPECT_EQ(again.sequence(), 2u);
    EXPECT_EQ(again.status(), v1::LOCATE_STATUS_OK);
    EXPECT_TRUE(follower.LastHint(7).has_value());
}

TEST_F(FollowerTest, DestroyingWithUnansweredUpdatesReturnsPromptly) {
    const auto walks = Walks(20, 200, 15);
    std::atomic<uint64_t> answered{0};
    const auto start = Clock::now();
    {
        Follower follower(Channel(), [&](const v1::EntityResult&) { ++answered; });
        for (size_t s = 0; s < 200; ++s) SendStep(follower, walks, s);
    }
    EXPECT_LT(Clock::now() - start, 5s);
    EXPECT_EQ(answered.load(), 4000u);  // the close waits for the answers (well within its bound)
}

TEST(ResultQueue, PopsInOrderAndTimesOutWhenEmpty) {
    ResultQueue queue;
    const ResultQueue::ResultCallback push = queue.Callback();
    for (uint64_t s = 1; s <= 3; ++s) {
        v1::EntityResult r;
        r.set_sequence(s);
        push(r);
    }
    EXPECT_EQ(queue.size(), 3u);
    for (uint64_t s = 1; s <= 3; ++s) EXPECT_EQ(queue.Pop(Clock::now() + 1s)->sequence(), s);
    const auto start = Clock::now();
    EXPECT_FALSE(queue.Pop(Clock::now() + 50ms).has_value());
    EXPECT_GE(Clock::now() - start, 50ms);
    EXPECT_FALSE(queue.TryPop().has_value());
}

TEST(ResultQueue, PopWakesOnAPushFromAnotherThread) {
    auto queue = std::make_shared<ResultQueue>();
    const ResultQueue::ResultCallback push = ResultQueue::Callback(queue);
    std::thread pusher([&] {
        std::this_thread::sleep_for(20ms);
        v1::EntityResult r;
        r.set_entity_id(9);
        push(r);
    });
    const std::optional<v1::EntityResult> r = queue->Pop(Clock::now() + 10s);
    pusher.join();
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->entity_id(), 9u);
}

TEST_F(FollowerTest, ResultsArriveThroughAResultQueue) {
    const auto walks = Walks(5, 50, 16);
    auto queue = std::make_shared<ResultQueue>();
    Follower follower(Channel(), ResultQueue::Callback(queue));
    for (size_t s = 0; s < 50; ++s) SendStep(follower, walks, s);
    std::map<uint64_t, std::vector<v1::EntityResult>> results;
    for (int i = 0; i < 250; ++i) {
        std::optional<v1::EntityResult> r = queue->Pop(Clock::now() + 10s);
        ASSERT_TRUE(r.has_value()) << i;
        results[r->entity_id()].push_back(*r);
    }
    for (size_t e = 0; e < walks.size(); ++e) {
        EXPECT_EQ(testing::ExpectWalkAnswered(results[EntityId(e)], walks[e], "queued"), 0);
    }
}

// ---------------------------------------------------------------------------------------------
// Columnar messages (SendColumns): the same guarantees as rows.

// Rows of columnar answers as EntityResults, by entity (what Collector keeps for rows).
class ColumnCollector {
  public:
    Follower::ColumnCallback Callback() {
        return [this](const ColumnAnswer& answer) {
            const v1::GroundColumns& ground = answer.columns.ground();
            std::lock_guard lock(mu_);
            answer.ForEachRow([&](size_t i) {
                const auto row = static_cast<int>(i);
                v1::EntityResult r;
                r.set_entity_id(answer.entity_ids[i]);
                r.set_sequence(answer.sequences[i]);
                r.set_status(ground.status(row));
                r.set_height(ground.height(row));
                r.set_tests(ground.tests(row));
                if (ground.triangle(row) != kNoTriangleColumn) {
                    r.mutable_triangle()->set_pack_id(ground.pack_id());
                    r.mutable_triangle()->set_triangle(ground.triangle(row));
                }
                r.mutable_position()->set_x(answer.x[i]);
                r.mutable_position()->set_y(answer.y[i]);
                results_[r.entity_id()].push_back(r);
            });
        };
    }
    [[nodiscard]] std::map<uint64_t, std::vector<v1::EntityResult>> Results() const {
        std::lock_guard lock(mu_);
        return results_;
    }

  private:
    mutable std::mutex mu_;
    std::map<uint64_t, std::vector<v1::EntityResult>> results_;
};

// Steps [from, to) of every walk as one columnar message.
void SendColumnSteps(Follower& follower, const std::vector<std::vector<Vec2>>& walks, size_t from,
                     size_t to) {
    std::vector<uint64_t> ids;
    std::vector<double> x, y;
    for (size_t s = from; s < to; ++s) {
        for (size_t e = 0; e < walks.size(); ++e) {
            ids.push_back(EntityId(e));
            x.push_back(walks[e][s].x);
            y.push_back(walks[e][s].y);
        }
    }
    follower.SendColumns(ids, x, y);
}

TEST(FollowerColumns, EveryUpdateIsAnsweredOnceInOrderAcrossAServerRestart) {
    const int port = testing::FreePort();
    const auto walks = Walks(20, kRestartSteps, 23);
    ColumnCollector collector;
    Follower follower(MakeChannel(testing::Target(port)), collector.Callback(), FastOptions());
    ExpectAnsweredAcrossRestarts(follower, collector, port, walks, [&](size_t from, size_t to) {
        SendColumnSteps(follower, walks, from, to);
    });
}

TEST(FollowerColumns, HintsResumeEachEntityOnTheNewServerAtOneTest) {
    const int port = testing::FreePort();
    auto server_a = testing::StartServer(port);
    ColumnCollector collector;
    Follower follower(MakeChannel(testing::Target(port)), collector.Callback(), FastOptions());
    std::mt19937_64 rng(24);
    const Bounds b = testing::Inner(5);
    std::uniform_real_distribution<double> ux(b.min_x, b.max_x), uy(b.min_y, b.max_y);
    std::vector<uint64_t> ids;
    std::vector<double> x1, y1, x2, y2;
    for (uint64_t e = 1; e <= 30; ++e) {
        ids.push_back(e);
        x1.push_back(ux(rng));
        y1.push_back(uy(rng));
        x2.push_back(x1.back() + 0.001);
        y2.push_back(y1.back() + 0.001);
    }
    follower.SendColumns(ids, x1, y1);
    ASSERT_TRUE(follower.Flush(Clock::now() + 30s));
    server_a->Shutdown(0ms);
    server_a.reset();
    auto server_b = testing::StartServer(port);
    follower.SendColumns(ids, x2, y2);
    ASSERT_TRUE(follower.Flush(Clock::now() + 30s));
    EXPECT_GE(follower.stats().reconnects, 1u);

    int same_triangle = 0;
    const auto results = collector.Results();
    for (size_t i = 0; i < ids.size(); ++i) {
        const std::vector<v1::EntityResult>& r = results.at(ids[i]);
        ASSERT_EQ(r.size(), 2u);
        const LocateResult now = testing::Oracle().Locate({x2[i], y2[i]});
        ASSERT_EQ(r[1].triangle().triangle(), now.triangle);
        if (testing::Oracle().Locate({x1[i], y1[i]}).triangle == now.triangle) {
            ++same_triangle;
            EXPECT_EQ(r[1].tests(), 1u) << "entity " << ids[i] << " did not resume";
        }
    }
    EXPECT_GT(same_triangle, 20);
}

TEST_F(FollowerTest, SendColumnsRefusesARowFollowerAndColumnsOfDifferentLengths) {
    Collector rows;
    Follower row_follower(Channel(), rows.Callback());
    const std::vector<uint64_t> ids{1, 2};
    const std::vector<double> x{100, 110}, y{100};
    EXPECT_THROW(row_follower.SendColumns(ids, x, x), std::invalid_argument);
    ColumnCollector columns;
    Follower column_follower(Channel(), columns.Callback());
    EXPECT_THROW(column_follower.SendColumns(ids, x, y), std::invalid_argument);
    EXPECT_EQ(column_follower.stats().sent_updates, 0u);
}

}  // namespace
}  // namespace terrain::client
