// The metrics an operator reads: every RPC by method and gRPC code, answers by status, the
// process, the build and the datasets; and every metric the Grafana dashboard uses is on a live
// server.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>

#include "follow_stream.h"
#include "metrics.h"
#include "server.h"
#include "server_test_support.h"
#include "terrain/v1/terrain.grpc.pb.h"

namespace terrain::server {
namespace {

using testkit::Sample;
using testkit::ScrapeUntil;
using testkit::Start;
using testkit::Update;

// The series of `rpc`'s grpc_server_* metric `name`, `extra` labels after the method's.
std::string Series(const char* name, Rpc rpc, const std::string& extra = "") {
    const RpcName n = NameOf(rpc);
    return std::string(name) + "{grpc_service=\"" + n.service + "\",grpc_method=\"" + n.method +
           "\",grpc_type=\"" + n.type + "\"" + extra + "}";
}
std::string Handled(Rpc rpc, grpc::StatusCode code) {
    return Series("grpc_server_handled_total", rpc,
                  std::string(",grpc_code=\"") + StatusCodeName(code) + "\"");
}
std::string Results(const char* method, const char* status) {
    return std::string("terrain_results_total{grpc_method=\"") + method + "\",status=\"" + status +
           "\"}";
}

// One call of every RPC, some refused, on `port`. Returns Reload's status and SamplePath's
// sample count.
struct Traffic {
    grpc::Status reload;
    int path_samples = 0;
};
Traffic CallEveryRpc(int port) {
    Traffic traffic;
    auto stub = testkit::StubFor(port);
    {
        grpc::ClientContext context;
        v1::GetTerrainInfoResponse info;
        EXPECT_TRUE(stub->GetTerrainInfo(&context, {}, &info).ok());
    }
    {  // ok, outside, invalid
        v1::QueryHeightsRequest query;
        v1::Point2* p = query.add_points();
        p->set_x(10);
        p->set_y(50);
        p = query.add_points();
        p->set_x(500);
        p->set_y(5);
        p = query.add_points();
        p->set_x(std::nan(""));
        p->set_y(5);
        grpc::ClientContext context;
        v1::QueryHeightsResponse answer;
        EXPECT_TRUE(stub->QueryHeights(&context, query, &answer).ok());
    }
    {  // a dataset that is not served
        v1::QueryHeightsRequest query;
        query.add_points();
        query.add_datasets("nope");
        grpc::ClientContext context;
        v1::QueryHeightsResponse answer;
        EXPECT_EQ(stub->QueryHeights(&context, query, &answer).error_code(),
                  grpc::StatusCode::NOT_FOUND);
    }
    {
        v1::SamplePathRequest path;
        v1::Point2* v = path.add_vertices();
        v->set_x(10);
        v->set_y(10);
        v = path.add_vertices();
        v->set_x(100);
        v->set_y(100);
        path.set_spacing(10);
        grpc::ClientContext context;
        v1::SamplePathResponse answer;
        EXPECT_TRUE(stub->SamplePath(&context, path, &answer).ok());
        traffic.path_samples = answer.samples_size();
    }
    {  // a stream that answers one update, and one that names a dataset not served
        grpc::ClientContext context;
        auto stream = stub->Follow(&context);
        v1::FollowRequest request;
        *request.add_updates() = Update(1, 1, 10, 50);
        EXPECT_TRUE(stream->Write(request));
        v1::FollowResponse response;
        EXPECT_TRUE(stream->Read(&response));
        stream->WritesDone();
        EXPECT_TRUE(stream->Finish().ok());

        grpc::ClientContext refused_context;
        auto refused = stub->Follow(&refused_context);
        request.set_dataset("nope");
        refused->Write(request);
        refused->WritesDone();
        EXPECT_EQ(refused->Finish().error_code(), grpc::StatusCode::NOT_FOUND);
    }
    {
        auto admin = v1::TerrainAdmin::NewStub(testkit::ChannelTo(port));
        grpc::ClientContext context;
        context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
        v1::ReloadResponse response;
        traffic.reload = admin->Reload(&context, {}, &response);
    }
    return traffic;
}

std::unique_ptr<RunningServer> StartWithMetrics() {
    ServerConfig config;
    config.metrics_listen = "127.0.0.1:0";
    return Start(config);
}

// The scrape once both Follow streams have ended on the server (OnDone runs after the client
// sees the status).
std::string ScrapeAfter(int port) {
    return ScrapeUntil(port, [](const std::string& s) {
        return Sample(s, "terrain_streams") == 0 &&
               Sample(s, Handled(Rpc::kFollow, grpc::StatusCode::NOT_FOUND)) == 1;
    });
}

TEST(RpcMetricsTest, EveryRpcIsCountedByMethodAndCodeWithItsAnswersByStatus) {
    auto running = StartWithMetrics();
    const Traffic traffic = CallEveryRpc(running->port);
    const std::string scrape = ScrapeAfter(running->metrics_port);

    EXPECT_EQ(Sample(scrape, Series("grpc_server_started_total", Rpc::kGetTerrainInfo)), 1);
    EXPECT_EQ(Sample(scrape, Handled(Rpc::kGetTerrainInfo, grpc::StatusCode::OK)), 1);
    EXPECT_EQ(Sample(scrape, Series("grpc_server_started_total", Rpc::kQueryHeights)), 2);
    EXPECT_EQ(Sample(scrape, Handled(Rpc::kQueryHeights, grpc::StatusCode::OK)), 1);
    EXPECT_EQ(Sample(scrape, Handled(Rpc::kQueryHeights, grpc::StatusCode::NOT_FOUND)), 1);
    EXPECT_EQ(Sample(scrape, Handled(Rpc::kQueryHeights, grpc::StatusCode::INTERNAL)), 0);
    EXPECT_EQ(Sample(scrape, Series("grpc_server_handling_seconds_count", Rpc::kQueryHeights)), 2);
    EXPECT_GT(Sample(scrape, Series("grpc_server_handling_seconds_sum", Rpc::kQueryHeights)), 0);
    EXPECT_EQ(Sample(scrape, Series("grpc_server_handling_seconds_bucket", Rpc::kQueryHeights,
                                    ",le=\"+Inf\"")),
              2);
    EXPECT_EQ(Sample(scrape, Handled(Rpc::kSamplePath, grpc::StatusCode::OK)), 1);
    EXPECT_EQ(Sample(scrape, Series("grpc_server_started_total", Rpc::kFollow)), 2);
    EXPECT_EQ(Sample(scrape, Handled(Rpc::kFollow, grpc::StatusCode::OK)), 1);
    // A stream's lifetime is no latency: Follow has no handling histogram.
    EXPECT_TRUE(
        std::isnan(Sample(scrape, Series("grpc_server_handling_seconds_count", Rpc::kFollow))));
    EXPECT_EQ(Sample(scrape, Series("grpc_server_started_total", Rpc::kReload)), 1);
    EXPECT_EQ(Sample(scrape, Handled(Rpc::kReload, traffic.reload.error_code())), 1)
        << traffic.reload.error_message();

    // QueryHeights' answers by status (the refused call answered none), SamplePath's samples,
    // Follow's update.
    EXPECT_EQ(Sample(scrape, Results("QueryHeights", "ok")), 1);
    EXPECT_EQ(Sample(scrape, Results("QueryHeights", "outside")), 1);
    EXPECT_EQ(Sample(scrape, Results("QueryHeights", "invalid_position")), 1);
    EXPECT_EQ(Sample(scrape, Results("QueryHeights", "blocked")), 0);
    EXPECT_EQ(Sample(scrape, Results("QueryHeights", "nodata")), 0);
    ASSERT_GT(traffic.path_samples, 1);
    EXPECT_EQ(Sample(scrape, Results("SamplePath", "ok")), traffic.path_samples);
    EXPECT_EQ(Sample(scrape, Results("Follow", "ok")), 1);
    EXPECT_TRUE(std::isnan(Sample(scrape, Results("GetTerrainInfo", "ok"))));
    EXPECT_EQ(Sample(scrape, "terrain_query_points_total"), 3);
}

TEST(RpcMetricsTest, SessionMemoryIsTheSessionsAtTheirBudgetedSize) {
    auto running = StartWithMetrics();
    auto stub = testkit::StubFor(running->port);
    grpc::ClientContext context;
    auto stream = stub->Follow(&context);
    v1::FollowRequest request;
    for (uint64_t e = 1; e <= 5; ++e) *request.add_updates() = Update(e, 1, 10, 50);
    ASSERT_TRUE(stream->Write(request));
    v1::FollowResponse response;
    ASSERT_TRUE(stream->Read(&response));
    const std::string scrape = ScrapeUntil(running->metrics_port, [](const std::string& s) {
        return Sample(s, "terrain_sessions") == 5;
    });
    EXPECT_EQ(Sample(scrape, "terrain_session_bytes"), 5.0 * FollowStream::kSessionBytes);
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());
}

TEST(RpcMetricsTest, TheProcessBuildAndDatasetsAreThere) {
    auto running = StartWithMetrics();
    const std::string scrape = testkit::HttpGet(running->metrics_port, "/metrics");
    EXPECT_GT(Sample(scrape, "process_resident_memory_bytes"), 1e6);
    EXPECT_GE(Sample(scrape, "process_virtual_memory_bytes"),
              Sample(scrape, "process_resident_memory_bytes"));
    EXPECT_GT(Sample(scrape, "process_cpu_seconds_total"), 0);
    EXPECT_GT(Sample(scrape, "process_threads"), 1);
    const double open = Sample(scrape, "process_open_fds");
    EXPECT_GT(open, 2);  // stdio and the listening sockets at least
    EXPECT_LT(open, Sample(scrape, "process_max_fds"));
    const double now_s =
        std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    const double started_s = Sample(scrape, "process_start_time_seconds");
    EXPECT_LE(started_s, now_s + 1);
    EXPECT_GT(started_s, now_s - 24 * 3600);

    std::smatch build;
    ASSERT_TRUE(std::regex_search(
        scrape, build,
        std::regex("\nterrain_build_info\\{version=\"([^\"]+)\",build_type=\"[^\"]*\","
                   "compiler=\"[^\"]+\",grpc_version=\"([0-9.]+)\",protobuf_version=\"[0-9.]+\""
                   "\\} 1\n")))
        << scrape;
    EXPECT_EQ(build[2].str(), grpc::Version());

    const ServedTerrain& served = *running->service->catalogue().Get()->datasets.at("default");
    char pack_id[17];
    std::snprintf(pack_id, sizeof pack_id, "%016llx",
                  static_cast<unsigned long long>(served.pack_id));
    const std::string info = std::string("terrain_dataset_info{dataset=\"default\",pack_id=\"") +
                             pack_id + "\",layout=\"" + served.terrain.layout_name() +
                             "\",locator=\"nas\",default=\"true\"}";
    EXPECT_EQ(Sample(scrape, info), 1) << scrape;
    EXPECT_EQ(Sample(scrape, "terrain_dataset_triangles{dataset=\"default\"}"),
              served.terrain.surface_triangle_count());
    EXPECT_EQ(Sample(scrape, "terrain_dataset_version{dataset=\"default\"}"), 0) << scrape;
    EXPECT_EQ(Sample(scrape, "terrain_catalogue_generation"), 1);
}

// The metric names a PromQL expression reads: the server's own (terrain_, grpc_server_,
// process_), so Prometheus's own series (up, ...) and functions are not taken for them.
std::set<std::string> MetricNames(const std::string& expression) {
    static const std::regex kName("\\b(terrain|grpc_server|process)_[a-z0-9_]+\\b");
    std::set<std::string> names;
    for (auto it = std::sregex_iterator(expression.begin(), expression.end(), kName);
         it != std::sregex_iterator(); ++it) {
        names.insert(it->str());
    }
    return names;
}

TEST(DashboardTest, EveryMetricTheDashboardUsesIsOnALiveServer) {
    std::ifstream in(TERRAIN_DASHBOARD);
    ASSERT_TRUE(in) << TERRAIN_DASHBOARD;
    const nlohmann::json dashboard = nlohmann::json::parse(in);
    std::set<std::string> used;
    size_t expressions = 0;
    for (const nlohmann::json& panel : dashboard.at("panels")) {
        ASSERT_FALSE(panel.at("targets").empty()) << panel.at("title");
        for (const nlohmann::json& target : panel.at("targets")) {
            const std::set<std::string> names = MetricNames(target.at("expr").get<std::string>());
            EXPECT_FALSE(names.empty()) << target.at("expr");
            used.insert(names.begin(), names.end());
            ++expressions;
        }
    }
    EXPECT_GT(expressions, 20U);

    auto running = StartWithMetrics();
    (void)CallEveryRpc(running->port);
    const std::string scrape = ScrapeAfter(running->metrics_port);
    for (const std::string& name : used) {
        // A sample line of the series: "name{" or "name ".
        const bool there = scrape.find("\n" + name + "{") != std::string::npos ||
                           scrape.find("\n" + name + " ") != std::string::npos;
        EXPECT_TRUE(there) << name << " is on the dashboard but not in a scrape";
    }
    // And the other way: every family of the server's own is on the dashboard (prometheus-cpp's
    // exposer_* families describe the endpoint itself).
    static const std::regex kType("\n# TYPE ((?:terrain|grpc_server|process)_[a-z0-9_]+) ([a-z]+)");
    for (auto it = std::sregex_iterator(scrape.begin(), scrape.end(), kType);
         it != std::sregex_iterator(); ++it) {
        const std::string family = (*it)[1].str();
        const bool histogram = (*it)[2].str() == "histogram";
        const bool shown = histogram ? used.contains(family + "_bucket") : used.contains(family);
        EXPECT_TRUE(shown) << family << " is exported but not on the dashboard";
    }
}

}  // namespace
}  // namespace terrain::server
