// Both ways of serving calls answer alike: gRPC's callback API (--poll-threads 0) and our own
// polled completion queues (the default), unary calls, admin calls and health checks included.
// The health service on the polled queues is ours (health_service.h), so it is held to gRPC's
// default service's behaviour here, and its Watch streams are bounded.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "grpc/health/v1/health.grpc.pb.h"
#include "server_test_support.h"

namespace terrain::server {
namespace {

using grpc::health::v1::Health;
using grpc::health::v1::HealthCheckRequest;
using grpc::health::v1::HealthCheckResponse;
using namespace std::chrono_literals;

class ServingModesTest : public testing::TestWithParam<uint32_t> {
  protected:
    void SetUp() override {
        ServerConfig config;
        config.poll_threads = GetParam();
        running_ = testkit::Start(config);
        channel_ = testkit::ChannelTo(running_->port);
    }

    [[nodiscard]] grpc::Status Check(const std::string& service,
                                     HealthCheckResponse& response) const {
        grpc::ClientContext context;
        context.set_deadline(std::chrono::system_clock::now() + 5s);
        HealthCheckRequest request;
        request.set_service(service);
        return Health::NewStub(channel_)->Check(&context, request, &response);
    }

    std::unique_ptr<RunningServer> running_;
    std::shared_ptr<grpc::Channel> channel_;
};

INSTANTIATE_TEST_SUITE_P(PollThreads, ServingModesTest, testing::Values(0u, 1u),
                         [](const testing::TestParamInfo<uint32_t>& threads) {
                             return threads.param == 0 ? std::string("CallbackApi")
                                                       : std::string("PolledQueues");
                         });

TEST_P(ServingModesTest, HealthChecksAnswerEveryNameSetAndNotFoundForOthers) {
    for (const char* service : {"", "terrain.v1.TerrainService"}) {
        HealthCheckResponse response;
        const grpc::Status status = Check(service, response);
        ASSERT_TRUE(status.ok()) << service << ": " << status.error_message();
        EXPECT_EQ(response.status(), HealthCheckResponse::SERVING) << service;
    }
    HealthCheckResponse response;
    EXPECT_EQ(Check("no.such.Service", response).error_code(), grpc::StatusCode::NOT_FOUND);
    running_->server->GetHealthCheckService()->SetServingStatus("terrain.v1.TerrainService", false);
    ASSERT_TRUE(Check("terrain.v1.TerrainService", response).ok());
    EXPECT_EQ(response.status(), HealthCheckResponse::NOT_SERVING);
}

TEST_P(ServingModesTest, AWatchSeesEveryChangeOfItsNameAndNotServingAtShutdown) {
    grpc::ClientContext context;
    HealthCheckRequest request;
    request.set_service("terrain.v1.TerrainService");
    auto watch = Health::NewStub(channel_)->Watch(&context, request);
    HealthCheckResponse response;
    ASSERT_TRUE(watch->Read(&response));
    EXPECT_EQ(response.status(), HealthCheckResponse::SERVING);

    grpc::HealthCheckServiceInterface* health = running_->server->GetHealthCheckService();
    health->SetServingStatus("other.Service", false);  // not this watch's name: nothing comes
    health->SetServingStatus("terrain.v1.TerrainService", false);
    ASSERT_TRUE(watch->Read(&response));
    EXPECT_EQ(response.status(), HealthCheckResponse::NOT_SERVING);
    health->SetServingStatus("terrain.v1.TerrainService", true);
    ASSERT_TRUE(watch->Read(&response));
    EXPECT_EQ(response.status(), HealthCheckResponse::SERVING);

    // A shutdown says NOT_SERVING first (so balancers stop sending), then ends the stream.
    std::thread stopping([&] { running_->Shutdown(300ms); });
    ASSERT_TRUE(watch->Read(&response));
    EXPECT_EQ(response.status(), HealthCheckResponse::NOT_SERVING);
    while (watch->Read(&response)) {
    }
    EXPECT_FALSE(watch->Finish().ok());
    stopping.join();
}

TEST_P(ServingModesTest, AWatchOfAnUnknownNameSaysSoAndSeesItOnceSet) {
    grpc::ClientContext context;
    HealthCheckRequest request;
    request.set_service("later.Service");
    auto watch = Health::NewStub(channel_)->Watch(&context, request);
    HealthCheckResponse response;
    ASSERT_TRUE(watch->Read(&response));
    EXPECT_EQ(response.status(), HealthCheckResponse::SERVICE_UNKNOWN);
    running_->server->GetHealthCheckService()->SetServingStatus("later.Service", true);
    ASSERT_TRUE(watch->Read(&response));
    EXPECT_EQ(response.status(), HealthCheckResponse::SERVING);
    context.TryCancel();
    while (watch->Read(&response)) {
    }
    EXPECT_EQ(watch->Finish().error_code(), grpc::StatusCode::CANCELLED);
}

TEST_P(ServingModesTest, UnaryAndAdminCallsAnswerAndGiveTheirSlotsBack) {
    auto stub = v1::TerrainService::NewStub(channel_);
    {
        grpc::ClientContext context;
        v1::GetTerrainInfoResponse info;
        ASSERT_TRUE(stub->GetTerrainInfo(&context, {}, &info).ok());
        EXPECT_GT(info.triangle_count(), 0u);
    }
    {
        grpc::ClientContext context;
        v1::QueryHeightsRequest request;
        v1::Point2* point = request.add_points();
        point->set_x(55);
        point->set_y(55);
        v1::QueryHeightsResponse response;
        const grpc::Status status = stub->QueryHeights(&context, request, &response);
        ASSERT_TRUE(status.ok()) << status.error_message();
        ASSERT_EQ(response.results_size(), 1);
        EXPECT_EQ(response.results(0).status(), v1::LOCATE_STATUS_OK);
    }
    {
        grpc::ClientContext context;
        v1::ReloadResponse response;
        const grpc::Status status =
            v1::TerrainAdmin::NewStub(channel_)->Reload(&context, {}, &response);
        EXPECT_TRUE(status.ok()) << status.error_message();
    }
    EXPECT_TRUE(testkit::Eventually(
        [&] { return running_->service->accounts().total_unary_calls() == 0; }));
}

TEST(PolledHealthTest, WatchStreamsAreBoundedByMaxStreamsAndFreedWhenTheyEnd) {
    ServerConfig config;
    config.max_streams = 2;
    auto running = testkit::Start(config);
    auto channel = testkit::ChannelTo(running->port);
    HealthCheckRequest request;
    struct Watch {
        grpc::ClientContext context;
        std::unique_ptr<grpc::ClientReader<HealthCheckResponse>> reader;
    };
    std::vector<std::unique_ptr<Watch>> watches;
    for (int i = 0; i < 2; ++i) {
        auto& watch = watches.emplace_back(std::make_unique<Watch>());
        watch->reader = Health::NewStub(channel)->Watch(&watch->context, request);
        HealthCheckResponse response;
        ASSERT_TRUE(watch->reader->Read(&response)) << i;
        EXPECT_EQ(response.status(), HealthCheckResponse::SERVING);
    }
    ASSERT_EQ(running->health->watchers(), 2u);
    {
        grpc::ClientContext context;
        auto refused = Health::NewStub(channel)->Watch(&context, request);
        HealthCheckResponse response;
        EXPECT_FALSE(refused->Read(&response));
        const grpc::Status status = refused->Finish();
        EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
        EXPECT_NE(status.error_message().find("too many watchers"), std::string::npos);
    }
    // Check still answers, and an ended watch makes room.
    HealthCheckResponse checked;
    grpc::ClientContext check_context;
    EXPECT_TRUE(Health::NewStub(channel)->Check(&check_context, request, &checked).ok());
    for (auto& watch : watches) watch->context.TryCancel();
    EXPECT_TRUE(testkit::Eventually([&] { return running->health->watchers() == 0; }));
    for (auto& watch : watches) {
        HealthCheckResponse response;
        while (watch->reader->Read(&response)) {
        }
        EXPECT_EQ(watch->reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
    }
}

}  // namespace
}  // namespace terrain::server
