// The limits a client cannot talk its way past: streams, message sizes, session budgets, update
// rates, answer sizes, idle sessions and streams on the housekeeper's timer, a peer that stops
// reading; the reported session memory; and the null service the load tests measure against.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "follow_stream.h"
#include "server_test_support.h"
#include "status_mapping.h"

namespace terrain::server {
namespace {

using namespace std::chrono_literals;
using testkit::Eventually;
using testkit::Start;
using testkit::StubFor;
using testkit::Update;

using Stream = grpc::ClientReaderWriter<v1::FollowRequest, v1::FollowResponse>;

// Sends `updates` entities 1..n (ids from `first`) in one message and reads the answer.
bool Send(Stream& stream, uint64_t first, int n, uint64_t sequence = 1) {
    v1::FollowRequest request;
    for (int i = 0; i < n; ++i) {
        *request.add_updates() =
            Update(first + static_cast<uint64_t>(i), sequence, 5 + i % 150, 5 + i / 150);
    }
    v1::FollowResponse response;
    return stream.Write(request) && stream.Read(&response) && response.results_size() == n;
}

std::string TrailerValue(const grpc::ClientContext& context, const std::string& key) {
    const auto& trailers = context.GetServerTrailingMetadata();
    const auto it = trailers.find(key);
    return it == trailers.end() ? "" : std::string(it->second.data(), it->second.size());
}

// Every Follow limit holds on both ways of serving streams: gRPC's callback API
// (--poll-threads 0) and completion queues our own threads poll.
class FollowLimitsTest : public testing::TestWithParam<uint32_t> {
  protected:
    [[nodiscard]] ServerConfig Config() const {
        ServerConfig config;
        config.poll_threads = GetParam();
        return config;
    }
};

INSTANTIATE_TEST_SUITE_P(FollowThreads, FollowLimitsTest, testing::Values(0u, 1u, 2u),
                         [](const testing::TestParamInfo<uint32_t>& threads) {
                             return threads.param == 0
                                        ? std::string("CallbackApi")
                                        : "PolledQueues" + std::to_string(threads.param);
                         });

TEST_P(FollowLimitsTest, AClientsSessionsAreBoundedAcrossItsStreams) {
    ServerConfig config = Config();
    config.limits.max_client_session_bytes = 10 * FollowStream::kSessionBytes;
    auto running = Start(config);
    auto stub = StubFor(running->port);
    grpc::ClientContext a_context, b_context;
    auto a = stub->Follow(&a_context);
    auto b = stub->Follow(&b_context);
    ASSERT_TRUE(Send(*a, 1, 7));
    ASSERT_TRUE(Send(*b, 100, 3));  // 10 sessions: the budget is full
    v1::FollowRequest release;
    release.add_released_entity_ids(1);
    release.add_released_entity_ids(2);
    v1::FollowResponse response;
    ASSERT_TRUE(a->Write(release) && a->Read(&response));  // 8: room for two more
    ASSERT_TRUE(Send(*b, 200, 2));
    v1::FollowRequest one_more;
    *one_more.add_updates() = Update(300, 1, 5, 5);
    ASSERT_TRUE(b->Write(one_more));
    EXPECT_FALSE(b->Read(&response));
    const grpc::Status status = b->Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_NE(status.error_message().find("client 'peer:ipv4:127.0.0.1'"), std::string::npos)
        << status.error_message();
    EXPECT_NE(status.error_message().find("max_client_session_bytes = " +
                                          std::to_string(10 * FollowStream::kSessionBytes)),
              std::string::npos)
        << status.error_message();
    // b's sessions went with it, returned in its OnDone, just after the client saw it end;
    // then a still works.
    EXPECT_TRUE(Eventually([&] { return running->service->accounts().total_sessions() == 5u; }));
    EXPECT_TRUE(Send(*a, 400, 3));
    EXPECT_EQ(running->service->accounts().total_sessions(), 8u);
    a->WritesDone();
    EXPECT_TRUE(a->Finish().ok());
    EXPECT_TRUE(Eventually([&] { return running->service->accounts().total_sessions() == 0; }));
    EXPECT_EQ(running->service->metrics()->Refusals(Limit::kClientSessions), 1u);
}

TEST_P(FollowLimitsTest, AClientOverItsUpdateRateIsRefusedWithARetryHint) {
    ServerConfig config = Config();
    config.max_batch_updates = 200;
    config.limits.max_client_updates_per_second = 300;
    auto running = Start(config);
    auto stub = StubFor(running->port);
    grpc::ClientContext context;
    auto stream = stub->Follow(&context);
    ASSERT_TRUE(Send(*stream, 1, 200));  // 200 of the second's 300
    v1::FollowRequest request;
    for (uint64_t i = 0; i < 200; ++i) *request.add_updates() = Update(1000 + i, 1, 5, 5);
    v1::FollowResponse response;
    ASSERT_TRUE(stream->Write(request));
    EXPECT_FALSE(stream->Read(&response));
    const grpc::Status status = stream->Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_NE(status.error_message().find("max_client_updates_per_second = 300"), std::string::npos)
        << status.error_message();
    const std::string pushback = TrailerValue(context, kRetryPushbackTrailer);
    ASSERT_FALSE(pushback.empty());
    EXPECT_GT(std::stoi(pushback), 0);
    EXPECT_LE(std::stoi(pushback), 1000);

    // QueryHeights points count against the same bucket; it refills at 300 a second.
    v1::QueryHeightsRequest query;
    for (int i = 0; i < 200; ++i) query.add_points()->set_x(5);
    v1::QueryHeightsResponse answer;
    grpc::ClientContext refused;
    EXPECT_EQ(stub->QueryHeights(&refused, query, &answer).error_code(),
              grpc::StatusCode::RESOURCE_EXHAUSTED);
    std::this_thread::sleep_for(800ms);
    grpc::ClientContext later;
    EXPECT_TRUE(stub->QueryHeights(&later, query, &answer).ok());
}

TEST_P(FollowLimitsTest, ASilentStreamsSessionsExpireWithoutAnotherMessage) {
    ServerConfig config = Config();
    config.idle_session_seconds = 1;
    auto running = Start(config);
    auto stub = StubFor(running->port);
    grpc::ClientContext context;
    auto stream = stub->Follow(&context);
    ASSERT_TRUE(Send(*stream, 1, 10));
    EXPECT_EQ(running->service->metrics()->Sessions(), 10);
    // Nothing more is sent: the housekeeper's timer expires them.
    EXPECT_TRUE(Eventually([&] { return running->service->metrics()->Sessions() == 0; }, 6s));
    EXPECT_EQ(running->service->accounts().total_sessions(), 0u);
    ASSERT_TRUE(Send(*stream, 1, 2, 2));  // the stream itself lives on
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());
}

TEST_P(FollowLimitsTest, AnIdleStreamIsClosedWithAClearStatus) {
    ServerConfig config = Config();
    config.idle_stream_seconds = 1;
    auto running = Start(config);
    auto stub = StubFor(running->port);
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 10s);
    auto stream = stub->Follow(&context);
    ASSERT_TRUE(Send(*stream, 1, 3));
    v1::FollowResponse response;
    EXPECT_FALSE(stream->Read(&response));  // returns once the server ends the stream
    const grpc::Status status = stream->Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE);
    EXPECT_NE(status.error_message().find("idle_stream_seconds = 1"), std::string::npos)
        << status.error_message();
    EXPECT_TRUE(Eventually([&] { return running->service->metrics()->OpenStreams() == 0; }));
    EXPECT_EQ(running->service->metrics()->Refusals(Limit::kIdleStream), 1u);
}

TEST_P(FollowLimitsTest, AStreamWhosePeerStopsReadingIsCancelledAndItsAnswerFreed) {
    ServerConfig config = Config();
    config.write_timeout_seconds = 1;
    config.max_batch_updates = 2000;
    auto running = Start(config);
    auto stub = StubFor(running->port);
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 20s);
    auto stream = stub->Follow(&context);
    // Write answer after answer without reading one: the transport's windows fill, the
    // server's write of an answer stalls and the write timeout cancels the stream.
    std::atomic<bool> writing{true};
    std::thread writer([&] {
        v1::FollowRequest request;
        for (uint64_t i = 0; i < 2000; ++i) {
            *request.add_updates() = Update(1 + i, 1, 5.0 + static_cast<double>(i % 150), 5);
        }
        while (writing && stream->Write(request)) {
        }
        writing = false;
    });
    EXPECT_TRUE(Eventually(
        [&] { return running->service->metrics()->Refusals(Limit::kWriteTimeout) > 0; }, 15s));
    EXPECT_TRUE(Eventually([&] { return running->service->metrics()->OpenStreams() == 0; }));
    // The reactor's last reaction returns them just after: wait for it too.
    EXPECT_TRUE(Eventually([&] { return running->service->accounts().total_sessions() == 0; }));
    EXPECT_EQ(running->service->accounts().total_pending_bytes(), 0u);
    writing = false;
    context.TryCancel();
    writer.join();
    EXPECT_FALSE(stream->Finish().ok());
}

TEST(LimitsTest, AnAnswerOverMaxAnswerBytesIsRefusedNamingTheLimit) {
    ServerConfig config;
    config.limits.max_answer_bytes = 4096;
    config.limits.max_client_pending_bytes = 4096;
    config.limits.max_pending_bytes = 4096;
    auto running = Start(config);
    auto stub = StubFor(running->port);
    v1::QueryHeightsRequest query;
    for (int i = 0; i < 10; ++i) query.add_points()->set_x(5 + i);
    v1::QueryHeightsResponse answer;
    grpc::ClientContext small;
    ASSERT_TRUE(stub->QueryHeights(&small, query, &answer).ok());
    for (int i = 0; i < 200; ++i) query.add_points()->set_x(5 + i % 100);
    grpc::ClientContext large;
    const grpc::Status status = stub->QueryHeights(&large, query, &answer);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_NE(status.error_message().find("max_answer_bytes = 4096"), std::string::npos)
        << status.error_message();

    v1::SamplePathRequest path;
    path.add_vertices()->set_x(0);
    auto* end = path.add_vertices();
    end->set_x(200);
    end->set_y(200);
    path.set_spacing(0.5);
    v1::SamplePathResponse samples;
    grpc::ClientContext sample;
    const grpc::Status refused = stub->SamplePath(&sample, path, &samples);
    EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_NE(refused.error_message().find("SamplePath answer"), std::string::npos);
    EXPECT_TRUE(
        Eventually([&] { return running->service->accounts().total_pending_bytes() == 0u; }));
}

TEST(LimitsTest, TheLimitsArePublishedInGetTerrainInfo) {
    ServerConfig config;
    config.limits.max_client_streams = 7;
    config.limits.max_client_updates_per_second = 123456;
    config.idle_stream_seconds = 42;
    auto running = Start(config);
    grpc::ClientContext context;
    v1::GetTerrainInfoResponse info;
    ASSERT_TRUE(StubFor(running->port)->GetTerrainInfo(&context, {}, &info).ok());
    EXPECT_EQ(info.max_client_streams(), 7u);
    EXPECT_EQ(info.max_client_updates_per_second(), 123456u);
    EXPECT_EQ(info.idle_stream_seconds(), 42u);
    EXPECT_EQ(info.max_answer_bytes(), config.limits.max_answer_bytes);
    EXPECT_EQ(info.max_client_session_bytes(), config.limits.max_client_session_bytes);
}

TEST(LimitsConfigTest, InconsistentLimitsAreRefused) {
    ServerConfig config;
    config.limits.max_client_updates_per_second = 10;  // below max_batch_updates
    ASSERT_FALSE(Validate(config).empty());
    EXPECT_NE(Validate(config)[0].find("a full message could never pass"), std::string::npos);
    config = {};
    config.limits.max_client_session_bytes = config.limits.max_session_bytes + 1;
    EXPECT_FALSE(Validate(config).empty());
    config = {};
    config.write_timeout_seconds = 0;
    EXPECT_FALSE(Validate(config).empty());
    config = {};
    config.poll_threads = 257;
    ASSERT_FALSE(Validate(config).empty());
    EXPECT_NE(Validate(config)[0].find("--poll-threads"), std::string::npos);
}

// Streams spread over the pollers' queues: each answered in order, and a shutdown with streams
// open ends them all and returns every session.
TEST_P(FollowLimitsTest, ConcurrentStreamsAreAnsweredInOrderAndAShutdownEndsTheOpenOnes) {
    auto running = Start(Config());
    auto stub = StubFor(running->port);
    constexpr int kStreams = 8;
    constexpr uint64_t kMessages = 40;
    std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
    std::vector<std::unique_ptr<Stream>> streams;
    for (int i = 0; i < kStreams; ++i) {
        contexts.push_back(std::make_unique<grpc::ClientContext>());
        contexts.back()->set_deadline(std::chrono::system_clock::now() + 20s);
        streams.push_back(stub->Follow(contexts.back().get()));
    }
    std::vector<std::future<uint64_t>> answered;
    for (int i = 0; i < kStreams; ++i) {
        answered.push_back(std::async(std::launch::async, [&, i] {
            const auto id = static_cast<uint64_t>(i + 1);
            uint64_t in_order = 0;
            for (uint64_t sequence = 1; sequence <= kMessages; ++sequence) {
                v1::FollowRequest request;
                *request.add_updates() = Update(id, sequence, 5.0 + static_cast<double>(sequence),
                                                5.0 + static_cast<double>(i));
                v1::FollowResponse response;
                Stream& stream = *streams[static_cast<size_t>(i)];
                if (!stream.Write(request) || !stream.Read(&response)) break;
                if (response.results_size() == 1 && response.results(0).entity_id() == id &&
                    response.results(0).sequence() == sequence &&
                    response.results(0).status() == v1::LOCATE_STATUS_OK) {
                    ++in_order;
                }
            }
            return in_order;
        }));
    }
    for (auto& count : answered) EXPECT_EQ(count.get(), kMessages);
    EXPECT_EQ(running->service->metrics()->OpenStreams(), static_cast<uint32_t>(kStreams));
    EXPECT_EQ(running->service->accounts().total_sessions(), static_cast<uint64_t>(kStreams));

    running->Shutdown(100ms);  // the streams are still open
    for (auto& stream : streams) {
        v1::FollowResponse response;
        EXPECT_FALSE(stream->Read(&response));
        EXPECT_FALSE(stream->Finish().ok());
    }
    EXPECT_EQ(running->service->metrics()->OpenStreams(), 0u);
    EXPECT_EQ(running->service->accounts().total_sessions(), 0u);
}

TEST_P(FollowLimitsTest, AStreamBeyondMaxStreamsIsResourceExhaustedNamingTheLimit) {
    ServerConfig config = Config();
    config.max_streams = 2;
    auto running = Start(config);
    auto stub = StubFor(running->port);
    v1::FollowRequest request;
    *request.add_updates() = Update(1, 1, 50, 50);
    v1::FollowResponse response;

    // Two streams, each answered once, so that both are open on the server.
    grpc::ClientContext c1, c2;
    auto s1 = stub->Follow(&c1);
    auto s2 = stub->Follow(&c2);
    ASSERT_TRUE(s1->Write(request) && s1->Read(&response));
    ASSERT_TRUE(s2->Write(request) && s2->Read(&response));

    {
        grpc::ClientContext c3;
        auto s3 = stub->Follow(&c3);
        s3->Write(request);  // may fail: the server finishes the stream at once
        EXPECT_FALSE(s3->Read(&response));
        const grpc::Status status = s3->Finish();
        EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
        EXPECT_NE(status.error_message().find("max_streams = 2"), std::string::npos)
            << status.error_message();
    }

    // The open ones are unaffected; once one closes, a new stream is served (the server
    // uncounts a stream when it is done, a moment after the client's Finish returns).
    ASSERT_TRUE(s1->Write(request) && s1->Read(&response));
    s2->WritesDone();
    ASSERT_TRUE(s2->Finish().ok());
    bool served = false;
    for (int attempt = 0; attempt < 100 && !served; ++attempt) {
        grpc::ClientContext c4;
        auto s4 = stub->Follow(&c4);
        served = s4->Write(request) && s4->Read(&response);
        s4->WritesDone();
        const grpc::Status status = s4->Finish();
        served = served && status.ok();
        if (!served) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    EXPECT_TRUE(served);
    s1->WritesDone();
    EXPECT_TRUE(s1->Finish().ok());
}

TEST_P(FollowLimitsTest, AMessageOverTheLimitIsResourceExhaustedAndSmallerOnesAreServed) {
    ServerConfig config = Config();
    config.max_message_bytes = 4096;
    auto running = Start(config);
    auto stub = StubFor(running->port);
    v1::FollowRequest small, large;
    *small.add_updates() = Update(1, 1, 50, 50);
    for (uint64_t s = 1; s <= 400; ++s) *large.add_updates() = Update(2, s, 50, 50);
    ASSERT_GT(large.ByteSizeLong(), 4096u);

    {  // A Follow message over the limit ends its stream, naming both sizes.
        grpc::ClientContext context;
        auto stream = stub->Follow(&context);
        v1::FollowResponse response;
        ASSERT_TRUE(stream->Write(small) && stream->Read(&response));
        stream->Write(large);  // may fail: the server ends the stream
        EXPECT_FALSE(stream->Read(&response));
        const grpc::Status status = stream->Finish();
        EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
        EXPECT_NE(status.error_message().find(std::to_string(large.ByteSizeLong())),
                  std::string::npos)
            << status.error_message();
        EXPECT_NE(status.error_message().find("4096"), std::string::npos) << status.error_message();
    }
    {  // So does a QueryHeights request.
        v1::QueryHeightsRequest query;
        for (int i = 0; i < 400; ++i) {
            v1::Point2& p = *query.add_points();
            p.set_x(50);
            p.set_y(50);
        }
        grpc::ClientContext context;
        v1::QueryHeightsResponse answer;
        const grpc::Status status = stub->QueryHeights(&context, query, &answer);
        EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    }
    {  // The server goes on serving messages under the limit.
        grpc::ClientContext context;
        auto stream = stub->Follow(&context);
        v1::FollowResponse response;
        ASSERT_TRUE(stream->Write(small) && stream->Read(&response));
        EXPECT_EQ(response.results_size(), 1);
        stream->WritesDone();
        EXPECT_TRUE(stream->Finish().ok());
    }
}

TEST_P(FollowLimitsTest, TheNullServiceAnswersEveryUpdateInOrderWithTheFixedAnswerAndNoTests) {
    auto running = Start(Config(), kNullLocator);
    auto stub = StubFor(running->port);
    grpc::ClientContext info_context;
    v1::GetTerrainInfoResponse info;
    ASSERT_TRUE(stub->GetTerrainInfo(&info_context, {}, &info).ok());
    EXPECT_EQ(info.locator(), "null");

    grpc::ClientContext context;
    auto stream = stub->Follow(&context);
    v1::FollowRequest request;
    for (uint64_t s = 1; s <= 3; ++s) {
        for (uint64_t e = 1; e <= 4; ++e) {
            *request.add_updates() = Update(e, s, 10.0 * static_cast<double>(e + s), 50);
        }
    }
    v1::FollowResponse response;
    ASSERT_TRUE(stream->Write(request) && stream->Read(&response));
    ASSERT_EQ(response.results_size(), 12);
    for (int i = 0; i < 12; ++i) {
        const v1::EntityResult& r = response.results(i);
        EXPECT_EQ(r.entity_id(), request.updates(i).entity_id());
        EXPECT_EQ(r.sequence(), request.updates(i).sequence());
        EXPECT_EQ(r.status(), v1::LOCATE_STATUS_OK);
        EXPECT_EQ(r.height(), 0.0);
        EXPECT_EQ(r.tests(), 0u);
        EXPECT_EQ(r.triangle().triangle(), 0u);
        EXPECT_EQ(r.position().x(), request.updates(i).x());  // the same message shape
    }
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());
}

TEST(SessionMemoryTest, GetTerrainInfoReportsASmallNonZeroSessionSize) {
    auto running = Start(ServerConfig{});
    grpc::ClientContext context;
    v1::GetTerrainInfoResponse info;
    ASSERT_TRUE(StubFor(running->port)->GetTerrainInfo(&context, {}, &info).ok());
    EXPECT_GT(info.session_bytes(), 0u);
    EXPECT_LT(info.session_bytes(), 256u);
    EXPECT_GE(info.session_bytes(), sizeof(Session));
    RecordProperty("session_bytes", static_cast<int>(info.session_bytes()));
}

}  // namespace
}  // namespace terrain::server
