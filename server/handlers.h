// The unary RPCs' answers as plain functions of the request: parse, validate, call the core,
// map the status, fill the response. No gRPC call state, so the service, the tests and the fuzz
// target share them.
#pragma once

#include <grpcpp/support/status.h>

#include "served_terrain.h"
#include "server_config.h"
#include "terrain/v1/terrain.pb.h"

namespace terrain::server {

void AnswerGetTerrainInfo(const ServedTerrain& served, const ServerConfig& config,
                          v1::GetTerrainInfoResponse& response);

[[nodiscard]] grpc::Status AnswerQueryHeights(const ServedTerrain& served,
                                              const ServerConfig& config,
                                              const v1::QueryHeightsRequest& request,
                                              v1::QueryHeightsResponse& response);

[[nodiscard]] grpc::Status AnswerSamplePath(const ServedTerrain& served,
                                            const ServerConfig& config,
                                            const v1::SamplePathRequest& request,
                                            v1::SamplePathResponse& response);

// The most samples an answer of max_answer_bytes can carry (a PathSample serializes to at least
// this many bytes), checked before any is computed.
inline constexpr size_t kMinPathSampleBytes = 40;

}  // namespace terrain::server
