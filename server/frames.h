// A request's Frame (proto) as the geo module's FrameSpec and transform, with the gRPC status a
// frame that cannot be served gets.
#pragma once

#include <grpcpp/support/status.h>

#include "served_terrain.h"
#include "terrain/frame.h"
#include "terrain/v1/terrain.pb.h"

namespace terrain::server {

[[nodiscard]] geo::FrameSpec ToFrameSpec(const v1::Frame& frame);

// This thread's transform between `frame` and the served terrain's CRS into `transform`, or
// INVALID_ARGUMENT naming `field` and why (PROJ cannot read the frame, no conversion, the
// terrain's CRS unknown). `transform` is valid until the thread's next ResolveFrame.
[[nodiscard]] grpc::Status ResolveFrame(const ServedTerrain& served, const geo::FrameSpec& frame,
                                        const char* field, const geo::FrameTransform*& transform);

}  // namespace terrain::server
