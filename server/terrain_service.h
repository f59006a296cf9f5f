// TerrainServiceImpl: terrain.v1.TerrainService on gRPC's callback API. Unary calls answer
// inline through the default reactor; each Follow stream gets its own FollowReactor.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>

#include "metrics.h"
#include "served_terrain.h"
#include "server_config.h"
#include "terrain/v1/terrain.grpc.pb.h"

namespace terrain::server {

class TerrainServiceImpl final : public v1::TerrainService::CallbackService {
  public:
    TerrainServiceImpl(std::shared_ptr<const ServedTerrain> served, ServerConfig config);

    // The service's counters, for the metrics endpoint (and tests).
    [[nodiscard]] const Metrics& metrics() const { return metrics_; }

    grpc::ServerUnaryReactor* GetTerrainInfo(grpc::CallbackServerContext* context,
                                             const v1::GetTerrainInfoRequest* request,
                                             v1::GetTerrainInfoResponse* response) override;
    grpc::ServerUnaryReactor* QueryHeights(grpc::CallbackServerContext* context,
                                           const v1::QueryHeightsRequest* request,
                                           v1::QueryHeightsResponse* response) override;
    grpc::ServerBidiReactor<v1::FollowRequest, v1::FollowResponse>* Follow(
        grpc::CallbackServerContext* context) override;
    grpc::ServerUnaryReactor* SamplePath(grpc::CallbackServerContext* context,
                                         const v1::SamplePathRequest* request,
                                         v1::SamplePathResponse* response) override;

  private:
    // Handlers: parse, validate, call the core, map the status, fill the response.
    [[nodiscard]] grpc::Status AnswerQueryHeights(const v1::QueryHeightsRequest& request,
                                                  v1::QueryHeightsResponse& response) const;
    [[nodiscard]] grpc::Status AnswerSamplePath(const v1::SamplePathRequest& request,
                                                v1::SamplePathResponse& response) const;

    const std::shared_ptr<const ServedTerrain> served_;
    const ServerConfig config_;
    mutable Metrics metrics_;  // atomics: counted from const handlers too
};

}  // namespace terrain::server
