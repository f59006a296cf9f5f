// Every status the service sends, in one place. Per-update problems (NaN, outside, blocked) are
// LocateStatus values inside results and never end a call; only protocol faults become a
// non-OK grpc::Status. gRPC itself sends RESOURCE_EXHAUSTED too (a message over the size limit),
// so ours say "terrain service:" to tell them apart.
#pragma once

#include <grpcpp/support/status.h>

#include <cstddef>
#include <cstdint>

#include "terrain/locator.h"
#include "terrain/v1/terrain.pb.h"

namespace terrain::server {

[[nodiscard]] v1::LocateStatus ToProto(LocateStatus status);

// A FollowRequest or QueryHeightsRequest with more than max_batch_updates entries:
// INVALID_ARGUMENT (the limit is published in GetTerrainInfo, so the client broke the contract).
[[nodiscard]] grpc::Status BatchTooLarge(const char* what, size_t count, uint32_t limit);

// A Follow stream that would hold more than max_entities_per_stream sessions:
// RESOURCE_EXHAUSTED (the session table of the stream is full).
[[nodiscard]] grpc::Status TooManyEntities(size_t limit);

// A Follow stream opened while max_streams are open: RESOURCE_EXHAUSTED, ended at once.
[[nodiscard]] grpc::Status TooManyStreams(uint32_t limit);

// SamplePath's own faults: INVALID_ARGUMENT naming the field.
[[nodiscard]] grpc::Status BadPath(const char* why);
[[nodiscard]] grpc::Status PathTooLong(double samples, uint32_t limit);

}  // namespace terrain::server
