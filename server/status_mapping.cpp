#include "status_mapping.h"

#include <spdlog/spdlog.h>

#include "terrain/text_safety.h"

namespace terrain::server {
namespace {

// Client errors are logged at debug only, so a bad client cannot flood the log.
grpc::Status Make(grpc::StatusCode code, const std::string& message) {
    spdlog::debug("{}", message);
    return {code, message};
}

}  // namespace

v1::LocateStatus ToProto(LocateStatus status) {
    switch (status) {
        case LocateStatus::kOk:
            return v1::LOCATE_STATUS_OK;
        case LocateStatus::kOutside:
            return v1::LOCATE_STATUS_OUTSIDE;
        case LocateStatus::kBlocked:
            return v1::LOCATE_STATUS_BLOCKED;
        case LocateStatus::kInvalidPosition:
            return v1::LOCATE_STATUS_INVALID_POSITION;
    }
    return v1::LOCATE_STATUS_UNSPECIFIED;
}

grpc::Status BatchTooLarge(const char* what, size_t count, uint32_t limit) {
    return Make(
        grpc::StatusCode::INVALID_ARGUMENT,
        fmt::format("terrain service: {} carries {} entries; the limit is max_batch_updates = {}",
                    what, count, limit));
}

grpc::Status TooManyEntities(size_t limit) {
    return Make(grpc::StatusCode::RESOURCE_EXHAUSTED,
                fmt::format("terrain service: the stream would follow more than "
                            "max_entities_per_stream = {} entities; release some or open "
                            "another stream",
                            limit));
}

grpc::Status TooManyStreams(uint32_t limit) {
    return Make(grpc::StatusCode::RESOURCE_EXHAUSTED,
                fmt::format("terrain service: the server already serves max_streams = {} Follow "
                            "streams; retry later or use another server",
                            limit));
}

grpc::Status Refused(const Refusal& refusal, const std::string& raw_client) {
    const std::string client = EscapeForMessage(raw_client);
    const char* name = LimitName(refusal.limit);
    const uint64_t v = refusal.value;
    std::string what;
    switch (refusal.limit) {
        case Limit::kClientStreams:
            what = fmt::format(
                "client '{}' already has {} = {} Follow streams open; close one "
                "or retry later",
                client, name, v);
            break;
        case Limit::kSessions:
            what = fmt::format(
                "the server's entity sessions fill {} = {} bytes; retry later or "
                "use another server",
                name, v);
            break;
        case Limit::kClientSessions:
            what = fmt::format(
                "client '{}' holds {} = {} bytes of entity sessions; release "
                "entities it no longer follows",
                client, name, v);
            break;
        case Limit::kClientUpdatesPerSecond:
            what = fmt::format(
                "client '{}' sends more than {} = {} updates per second; slow "
                "down (retry after {} ms)",
                client, name, v, refusal.retry_after.count());
            break;
        case Limit::kUpdatesPerSecond:
            what = fmt::format(
                "the server takes at most {} = {} updates per second from all "
                "clients; retry after {} ms",
                name, v, refusal.retry_after.count());
            break;
        case Limit::kClientUnaryCalls:
            what = fmt::format(
                "client '{}' has {} = {} calls in progress (an answer it has not "
                "read counts); wait for them",
                client, name, v);
            break;
        case Limit::kUnaryCalls:
            what = fmt::format("the server has {} = {} calls in progress; retry later", name, v);
            break;
        case Limit::kClientPendingBytes:
            what = fmt::format(
                "answers to client '{}' that it has not read yet reach {} = {} "
                "bytes; read them first",
                client, name, v);
            break;
        case Limit::kPendingBytes:
            what = fmt::format(
                "answers not yet read by their clients reach {} = {} bytes; "
                "retry later",
                name, v);
            break;
        default:
            what = fmt::format("client '{}' reached {} = {}", client, name, v);
            break;
    }
    return Make(grpc::StatusCode::RESOURCE_EXHAUSTED, "terrain service: " + what);
}

void AddRetryHint(grpc::ServerContextBase& context, const Refusal& refusal) {
    if (!refusal.retry_later) return;
    context.AddTrailingMetadata(kRetryPushbackTrailer,
                                std::to_string(std::max<int64_t>(refusal.retry_after.count(), 1)));
}

grpc::Status Unparsable(const char* type, size_t bytes) {
    return Make(
        grpc::StatusCode::INVALID_ARGUMENT,
        fmt::format("terrain service: a {}-byte message does not parse as {}", bytes, type));
}

grpc::Status AnswerTooLarge(const char* rpc, size_t bytes, uint64_t limit) {
    return Make(grpc::StatusCode::RESOURCE_EXHAUSTED,
                fmt::format("terrain service: the {} answer would take {} bytes; the limit is "
                            "max_answer_bytes = {}; ask for fewer points (or a coarser spacing)",
                            rpc, bytes, limit));
}

grpc::Status IdleStream(uint32_t seconds) {
    return Make(grpc::StatusCode::UNAVAILABLE,
                fmt::format("terrain service: the stream sent nothing for idle_stream_seconds = "
                            "{} s and was closed; open a new one to go on",
                            seconds));
}

grpc::Status BadPath(const char* why) {
    return Make(grpc::StatusCode::INVALID_ARGUMENT,
                fmt::format("terrain service: SamplePath: {}", why));
}

grpc::Status PathTooLong(double length, double spacing, uint32_t limit) {
    return Make(grpc::StatusCode::INVALID_ARGUMENT,
                fmt::format("terrain service: SamplePath: the path is {:.6g} plan units long; "
                            "at spacing {:.6g} that is more than max_path_samples = {} samples; "
                            "use a coarser spacing or a shorter path",
                            length, spacing, limit));
}

grpc::Status VersionReached(uint64_t version, uint64_t min_version, const char* field) {
    if (version >= min_version) return grpc::Status::OK;
    return Make(grpc::StatusCode::UNAVAILABLE,
                fmt::format("terrain service: {}: this replica serves terrain version {}, older "
                            "than the version {} the client has seen; it is catching up with "
                            "the edit feed: retry (another replica, or this one shortly)",
                            field, version, min_version));
}

}  // namespace terrain::server
