// Every status the service sends, in one place. Per-update problems (NaN, outside, blocked) are
// LocateStatus values inside results and never end a call; only protocol faults and limits
// become a non-OK grpc::Status. gRPC itself sends RESOURCE_EXHAUSTED too (a message over the
// size limit), so ours say "terrain service:" to tell them apart.
#pragma once

#include <grpcpp/server_context.h>
#include <grpcpp/support/status.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "client_accounts.h"
#include "terrain/locator.h"
#include "terrain/v1/terrain.pb.h"

namespace terrain::server {

// The trailer that tells a client how long to wait before it tries again (gRPC's own name for
// it, from its retry design A6), on every refusal that waiting can cure.
inline constexpr const char* kRetryPushbackTrailer = "grpc-retry-pushback-ms";

[[nodiscard]] v1::LocateStatus ToProto(LocateStatus status);

// A FollowRequest or QueryHeightsRequest with more than max_batch_updates entries:
// INVALID_ARGUMENT (the limit is published in GetTerrainInfo, so the client broke the contract).
[[nodiscard]] grpc::Status BatchTooLarge(const char* what, size_t count, uint32_t limit);

// A Follow stream that would hold more than max_entities_per_stream sessions:
// RESOURCE_EXHAUSTED (the session table of the stream is full).
[[nodiscard]] grpc::Status TooManyEntities(size_t limit);

// A Follow stream opened while max_streams are open: RESOURCE_EXHAUSTED, ended at once.
[[nodiscard]] grpc::Status TooManyStreams(uint32_t limit);

// A limit of ClientAccounts: RESOURCE_EXHAUSTED naming the limit, its value and the client.
[[nodiscard]] grpc::Status Refused(const Refusal& refusal, const std::string& client);

// Adds kRetryPushbackTrailer to `context` when waiting can cure `refusal`.
void AddRetryHint(grpc::ServerContextBase& context, const Refusal& refusal);

// A request message that is not the proto it should be: INVALID_ARGUMENT.
[[nodiscard]] grpc::Status Unparsable(const char* type, size_t bytes);

// An answer over max_answer_bytes: RESOURCE_EXHAUSTED (ask for less).
[[nodiscard]] grpc::Status AnswerTooLarge(const char* rpc, size_t bytes, uint64_t limit);

// A Follow stream that sent nothing for idle_stream_seconds: UNAVAILABLE (open a new one).
[[nodiscard]] grpc::Status IdleStream(uint32_t seconds);

// SamplePath's own faults: INVALID_ARGUMENT naming the field.
[[nodiscard]] grpc::Status BadPath(const char* why);
// A path of `length` plan units at `spacing` would take more than `limit` samples.
[[nodiscard]] grpc::Status PathTooLong(double length, double spacing, uint32_t limit);

// OK when the served terrain's `version` has reached the client's floor `min_version`
// (`field`, e.g. "FollowRequest.min_terrain_version"); else UNAVAILABLE: this replica is behind
// the edit feed, and a retry (another replica, or this one a moment later) will be answered.
[[nodiscard]] grpc::Status VersionReached(uint64_t version, uint64_t min_version,
                                          const char* field);

}  // namespace terrain::server
