#include "status_mapping.h"

#include <spdlog/spdlog.h>

namespace terrain::server {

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

// Client errors are logged at debug only, so a bad client cannot flood the log.
grpc::Status BatchTooLarge(const char* what, size_t count, uint32_t limit) {
    const std::string message =
        fmt::format("terrain service: {} carries {} entries; the limit is max_batch_updates = {}",
                    what, count, limit);
    spdlog::debug("{}", message);
    return {grpc::StatusCode::INVALID_ARGUMENT, message};
}

grpc::Status TooManyEntities(size_t limit) {
    const std::string message = fmt::format(
        "terrain service: the stream would follow more than max_entities_per_stream = {} "
        "entities; release some or open another stream",
        limit);
    spdlog::debug("{}", message);
    return {grpc::StatusCode::RESOURCE_EXHAUSTED, message};
}

grpc::Status TooManyStreams(uint32_t limit) {
    const std::string message = fmt::format(
        "terrain service: the server already serves max_streams = {} Follow streams; retry "
        "later or use another server",
        limit);
    spdlog::debug("{}", message);
    return {grpc::StatusCode::RESOURCE_EXHAUSTED, message};
}

grpc::Status BadPath(const char* why) {
    const std::string message = fmt::format("terrain service: SamplePath: {}", why);
    spdlog::debug("{}", message);
    return {grpc::StatusCode::INVALID_ARGUMENT, message};
}

grpc::Status PathTooLong(double samples, uint32_t limit) {
    const std::string message = fmt::format(
        "terrain service: SamplePath would take {:.0f} samples; the limit is max_path_samples = {}",
        samples, limit);
    spdlog::debug("{}", message);
    return {grpc::StatusCode::INVALID_ARGUMENT, message};
}

}  // namespace terrain::server
