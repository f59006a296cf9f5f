#include "terrain/client/retry_policy.h"

#include <charconv>
#include <string_view>

namespace terrain::client {

RetryAdvice AdviseRetry(grpc::StatusCode code, std::optional<std::chrono::milliseconds> pushback) {
    switch (code) {
        case grpc::StatusCode::UNAVAILABLE:
        case grpc::StatusCode::CANCELLED:
        case grpc::StatusCode::ABORTED:
        case grpc::StatusCode::UNKNOWN:
        case grpc::StatusCode::INTERNAL:
        case grpc::StatusCode::DEADLINE_EXCEEDED:
            return {true, pushback.value_or(std::chrono::milliseconds(0))};
        case grpc::StatusCode::RESOURCE_EXHAUSTED:
            if (pushback) return {true, *pushback};
            return {};
        default:
            return {};
    }
}

std::optional<std::chrono::milliseconds> RetryPushback(
    const std::multimap<grpc::string_ref, grpc::string_ref>& trailers) {
    const auto it = trailers.find(kRetryPushbackTrailer);
    if (it == trailers.end()) return std::nullopt;
    const std::string_view text(it->second.data(), it->second.size());
    int64_t ms = 0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), ms);
    // gRPC's retry design: a negative or malformed pushback means "do not retry".
    if (error != std::errc() || end != text.data() + text.size() || ms < 0) return std::nullopt;
    return std::chrono::milliseconds(ms);
}

}  // namespace terrain::client
