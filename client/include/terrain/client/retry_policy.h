// When a client tries again: one table for every client of the service (the C++ Follower and
// the Python package's follower follow it; tests/client/retry_cases.txt holds the cases both
// are tested against).
//
// Retried after a backoff: UNAVAILABLE, CANCELLED (by the server: a shutdown or a write
// timeout), ABORTED, UNKNOWN and INTERNAL (a proxy's broken upstream shows as these),
// DEADLINE_EXCEEDED; and RESOURCE_EXHAUSTED when the server sent the trailer
// grpc-retry-pushback-ms (a full server, a rate limit): then after at least that long. Every
// other status means the request itself is wrong (a limit of the request, a bad argument,
// credentials) and sending it again cannot succeed.
#pragma once

#include <grpcpp/support/status.h>
#include <grpcpp/support/string_ref.h>

#include <chrono>
#include <map>
#include <optional>

namespace terrain::client {

inline constexpr const char* kRetryPushbackTrailer = "grpc-retry-pushback-ms";

struct RetryAdvice {
    bool retry = false;
    std::chrono::milliseconds wait_at_least{0};  // the server's pushback, when it gave one
};

[[nodiscard]] RetryAdvice AdviseRetry(grpc::StatusCode code,
                                      std::optional<std::chrono::milliseconds> pushback);

// The pushback in a call's trailing metadata, if the server sent a valid one.
[[nodiscard]] std::optional<std::chrono::milliseconds> RetryPushback(
    const std::multimap<grpc::string_ref, grpc::string_ref>& trailers);

}  // namespace terrain::client
