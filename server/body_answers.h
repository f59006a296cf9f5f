// Bodies on the wire: a Follow update's footprint checked and made a terrain::Body, its contacts
// placed in the stream's frame (metres turned into degrees on a geographic frame) and converted
// to the source CRS, and the body's answer written into an EntityResult.
#pragma once

#include <grpcpp/support/status.h>

#include <span>
#include <vector>

#include "served_terrain.h"
#include "terrain/body.h"
#include "terrain/frame.h"
#include "terrain/v1/terrain.pb.h"

namespace terrain::server {

// `proto` as a footprint into `out`, or INVALID_ARGUMENT naming `field` and what is wrong (too
// many contacts, too far, two contacts, an origin it would tip over, a disk on a geographic
// terrain).
[[nodiscard]] grpc::Status ReadFootprint(const v1::Footprint& proto, const ServedTerrain& served,
                                         double max_extent, const std::string& field,
                                         Footprint& out);

// Sessions' worth of memory (FollowStream::kSessionBytes each) a body holds beyond its entity's.
[[nodiscard]] uint32_t BodyExtraUnits(const Body& body, size_t session_bytes);

// Where a body's contacts stand (a disk: its centre), in the stream's frame (`in_frame`) and in
// the source CRS (`in_source`). `frame` is null in the source CRS. Offsets are metres: on a
// geographic frame they become degrees at the origin's latitude.
void PlaceContacts(const Footprint& footprint, Vec2 origin, double heading,
                   const geo::FrameTransform* frame, const ServedTerrain& served,
                   std::vector<Vec2>& in_frame, std::vector<Vec2>& in_source);

// The body's answer into `result` (its ground fields and BodyResult), and into `summary` what
// the metrics count: the body's status and all its contacts' tests.
void FillBody(const ServedTerrain& served, const BodyAnswer& answer, std::span<const Vec2> in_frame,
              const geo::FrameTransform* frame, double height_offset, uint32_t extra_units,
              v1::EntityResult& result, LocateResult& summary);

}  // namespace terrain::server
