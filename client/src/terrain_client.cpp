#include "terrain/client/terrain_client.h"

#include <grpcpp/client_context.h>

#include <algorithm>
#include <utility>

#include "grpc/health/v1/health.grpc.pb.h"
#include "terrain/client/channel.h"

namespace terrain::client {
namespace {

void Prepare(grpc::ClientContext& context, const CallOptions& options) {
    context.set_deadline(std::chrono::system_clock::now() + options.timeout);
    context.set_wait_for_ready(options.wait_for_ready);
}

void Check(const char* rpc, const grpc::Status& status) {
    if (!status.ok()) throw ClientError(rpc, status);
}

void Fill(v1::Point2& out, const Point& p) {
    out.set_x(p.x);
    out.set_y(p.y);
}

}  // namespace

const char* ToString(HealthStatus status) {
    switch (status) {
        case HealthStatus::kUnknown:
            return "UNKNOWN";
        case HealthStatus::kServing:
            return "SERVING";
        case HealthStatus::kNotServing:
            return "NOT_SERVING";
        case HealthStatus::kServiceUnknown:
            return "SERVICE_UNKNOWN";
    }
    return "UNKNOWN";
}

TerrainClient::TerrainClient(const std::string& target) : TerrainClient(MakeChannel(target)) {}

TerrainClient::TerrainClient(std::shared_ptr<grpc::Channel> channel)
    : channel_(std::move(channel)),
      stub_(v1::TerrainService::NewStub(channel_)),
      admin_(v1::TerrainAdmin::NewStub(channel_)) {}

v1::GetTerrainInfoResponse TerrainClient::Info(const CallOptions& options) const {
    grpc::ClientContext context;
    Prepare(context, options);
    v1::GetTerrainInfoRequest request;
    if (!options.datasets.empty()) request.set_dataset(options.datasets.front());
    v1::GetTerrainInfoResponse response;
    Check("GetTerrainInfo", stub_->GetTerrainInfo(&context, request, &response));
    return response;
}

v1::QueryHeightsResponse TerrainClient::Query(v1::QueryHeightsRequest& request,
                                              const CallOptions& options) const {
    if (options.frame.kind_case() != v1::Frame::KIND_NOT_SET)
        *request.mutable_frame() = options.frame;
    for (const std::string& name : options.datasets) request.add_datasets(name);
    request.set_min_terrain_version(VersionFloor(options));
    grpc::ClientContext context;
    Prepare(context, options);
    v1::QueryHeightsResponse response;
    Check("QueryHeights", stub_->QueryHeights(&context, request, &response));
    Answered(options, response.terrain_version());
    return response;
}

uint64_t TerrainClient::VersionFloor(const CallOptions& options) const {
    const std::string& dataset = options.datasets.empty() ? "" : options.datasets.front();
    std::lock_guard lock(versions_mutex_);
    const auto it = versions_.find(dataset);
    return std::max(options.min_terrain_version, it == versions_.end() ? 0 : it->second);
}

void TerrainClient::Answered(const CallOptions& options, uint64_t version) const {
    const std::string& dataset = options.datasets.empty() ? "" : options.datasets.front();
    std::lock_guard lock(versions_mutex_);
    uint64_t& seen = versions_[dataset];
    seen = std::max(seen, version);
}

v1::QueryHeightsResponse TerrainClient::QueryHeights(std::span<const Point> points,
                                                     const CallOptions& options) const {
    v1::QueryHeightsRequest request;
    request.mutable_points()->Reserve(static_cast<int>(points.size()));
    for (const Point& p : points) Fill(*request.add_points(), p);
    return Query(request, options);
}

v1::GroundColumns TerrainClient::QueryHeightColumns(std::span<const double> x,
                                                    std::span<const double> y,
                                                    const CallOptions& options,
                                                    bool with_normals) const {
    v1::QueryHeightsRequest request;
    v1::PointColumns& columns = *request.mutable_columns();
    columns.mutable_x()->Add(x.begin(), x.end());
    columns.mutable_y()->Add(y.begin(), y.end());
    request.set_with_normals(with_normals);
    v1::QueryHeightsResponse response = Query(request, options);
    return std::move(*response.mutable_columns());
}

v1::SamplePathResponse TerrainClient::SamplePath(std::span<const Point> polyline, double spacing,
                                                 const CallOptions& options) const {
    v1::SamplePathRequest request;
    for (const Point& p : polyline) Fill(*request.add_vertices(), p);
    request.set_spacing(spacing);
    if (options.frame.kind_case() != v1::Frame::KIND_NOT_SET)
        *request.mutable_frame() = options.frame;
    if (!options.datasets.empty()) request.set_dataset(options.datasets.front());
    request.set_min_terrain_version(VersionFloor(options));
    grpc::ClientContext context;
    Prepare(context, options);
    v1::SamplePathResponse response;
    Check("SamplePath", stub_->SamplePath(&context, request, &response));
    Answered(options, response.terrain_version());
    return response;
}

v1::ReloadResponse TerrainClient::Reload(const CallOptions& options) const {
    grpc::ClientContext context;
    Prepare(context, options);
    v1::ReloadResponse response;
    Check("Reload", admin_->Reload(&context, {}, &response));
    return response;
}

v1::EditTerrainResponse TerrainClient::EditTerrain(const v1::EditTerrainRequest& request,
                                                   const CallOptions& options) const {
    grpc::ClientContext context;
    Prepare(context, options);
    v1::EditTerrainResponse response;
    Check("EditTerrain", admin_->EditTerrain(&context, request, &response));
    return response;
}

HealthStatus TerrainClient::Health(const std::string& service, const CallOptions& options) const {
    grpc::health::v1::HealthCheckRequest request;
    request.set_service(service);
    grpc::ClientContext context;
    Prepare(context, options);
    grpc::health::v1::HealthCheckResponse response;
    Check("Health/Check",
          grpc::health::v1::Health::NewStub(channel_)->Check(&context, request, &response));
    switch (response.status()) {
        case grpc::health::v1::HealthCheckResponse::SERVING:
            return HealthStatus::kServing;
        case grpc::health::v1::HealthCheckResponse::NOT_SERVING:
            return HealthStatus::kNotServing;
        case grpc::health::v1::HealthCheckResponse::SERVICE_UNKNOWN:
            return HealthStatus::kServiceUnknown;
        default:
            return HealthStatus::kUnknown;
    }
}

}  // namespace terrain::client
