#include "frames.h"

#include <string>

namespace terrain::server {

geo::FrameSpec ToFrameSpec(const v1::Frame& frame) {
    switch (frame.kind_case()) {
        case v1::Frame::kCrs:
            return geo::FrameSpec::Crs(frame.crs());
        case v1::Frame::kLocal:
            return geo::FrameSpec::Local(frame.local().longitude(), frame.local().latitude(),
                                         frame.local().height());
        case v1::Frame::KIND_NOT_SET:
            break;
    }
    return geo::FrameSpec::Source();
}

grpc::Status ResolveFrame(const ServedTerrain& served, const geo::FrameSpec& frame,
                          const char* field, const geo::FrameTransform*& transform) {
    try {
        transform = &geo::TransformFor(served.source_crs, frame);
        return grpc::Status::OK;
    } catch (const geo::FrameError& error) {
        return {grpc::StatusCode::INVALID_ARGUMENT, std::string(field) + ": " + error.what()};
    }
}

}  // namespace terrain::server
