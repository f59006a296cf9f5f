// The unary RPCs' answers as plain functions of the request: parse, validate, call the core,
// map the status, fill the response. No gRPC call state, so the service, the tests and the fuzz
// target share them.
#pragma once

#include <grpcpp/support/status.h>

#include "catalogue.h"
#include "metrics.h"
#include "served_terrain.h"
#include "server_config.h"
#include "terrain/v1/terrain.pb.h"

namespace terrain::server {

// The catalogue's forms resolve the request's dataset names (NOT_FOUND for an unknown one); the
// ServedTerrain forms answer from that one terrain, whatever the request names.

[[nodiscard]] grpc::Status AnswerGetTerrainInfo(const Catalogue& catalogue,
                                                const ServerConfig& config,
                                                const v1::GetTerrainInfoRequest& request,
                                                v1::GetTerrainInfoResponse& response);
void AnswerGetTerrainInfo(const ServedTerrain& served, const ServerConfig& config,
                          v1::GetTerrainInfoResponse& response);

// The most datasets one QueryHeights may name.
inline constexpr int kMaxQueryDatasets = 16;

[[nodiscard]] grpc::Status AnswerQueryHeights(const Catalogue& catalogue,
                                              const ServerConfig& config,
                                              const v1::QueryHeightsRequest& request,
                                              v1::QueryHeightsResponse& response);
[[nodiscard]] grpc::Status AnswerQueryHeights(const ServedTerrain& served,
                                              const ServerConfig& config,
                                              const v1::QueryHeightsRequest& request,
                                              v1::QueryHeightsResponse& response);

[[nodiscard]] grpc::Status AnswerSamplePath(const Catalogue& catalogue, const ServerConfig& config,
                                            const v1::SamplePathRequest& request,
                                            v1::SamplePathResponse& response);
[[nodiscard]] grpc::Status AnswerSamplePath(const ServedTerrain& served, const ServerConfig& config,
                                            const v1::SamplePathRequest& request,
                                            v1::SamplePathResponse& response);

// An answer's results by status, for terrain_results_total (GetTerrainInfo has none).
[[nodiscard]] ResultCounts CountResults(const v1::QueryHeightsResponse& response);
[[nodiscard]] ResultCounts CountResults(const v1::SamplePathResponse& response);
[[nodiscard]] inline ResultCounts CountResults(const v1::GetTerrainInfoResponse& /*response*/) {
    return {};
}

// The most samples an answer of max_answer_bytes can carry (a PathSample serializes to at least
// this many bytes), checked before any is computed.
inline constexpr size_t kMinPathSampleBytes = 40;

}  // namespace terrain::server
