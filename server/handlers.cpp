#include "handlers.h"

#include <algorithm>
#include <cmath>

#include "follow_stream.h"
#include "status_mapping.h"
#include "terrain/text_safety.h"

namespace terrain::server {
namespace {

// Proto string fields must be UTF-8 or every client fails to parse the message; a pack's
// strings are checked at build and open, this is the last line.
std::string Utf8(const std::string& text) {
    return IsValidUtf8(text) ? text : EscapeForMessage(text);
}

}  // namespace

void AnswerGetTerrainInfo(const ServedTerrain& served, const ServerConfig& config,
                          v1::GetTerrainInfoResponse& r) {
    const TriangleMesh& mesh = served.terrain.mesh;
    const PackMetadata& meta = served.metadata;
    r.set_pack_id(served.pack_id);
    r.set_pack_format_version(served.pack_format_version);
    r.set_source_name(Utf8(meta.source_name));
    r.set_source_checksum(meta.source_checksum);
    r.set_crs_wkt(Utf8(meta.crs_wkt));
    r.set_epsg(meta.epsg);
    r.set_crs_name(Utf8(meta.crs_name));
    r.set_geographic(meta.geographic);
    r.set_horizontal_unit(Utf8(meta.horizontal_unit));
    r.set_vertical_unit(Utf8(meta.vertical_unit));
    r.set_min_x(mesh.bounds().min_x);
    r.set_min_y(mesh.bounds().min_y);
    r.set_max_x(mesh.bounds().max_x);
    r.set_max_y(mesh.bounds().max_y);
    r.set_vertex_count(mesh.vertex_count());
    r.set_triangle_count(mesh.triangle_count());
    r.set_surface_triangle_count(mesh.surface_triangle_count());
    // A mesh built without sharding has an empty shard list: it is one shard.
    r.set_shard_count(static_cast<uint32_t>(std::max<size_t>(mesh.shards().size(), 1)));
    r.set_mean_edge_length(mesh.mean_edge_length());
    r.set_has_blocked(mesh.has_blocked());
    r.set_locator(std::string(served.locator_name()));
    r.set_max_batch_updates(config.max_batch_updates);
    r.set_max_entities_per_stream(config.max_entities_per_stream);
    r.set_max_message_bytes(config.max_message_bytes);
    r.set_idle_session_seconds(config.idle_session_seconds);
    r.set_max_path_samples(config.max_path_samples);
    r.set_session_bytes(static_cast<uint32_t>(FollowStream::kSessionBytes));
    const ClientLimits& l = config.limits;
    r.set_idle_stream_seconds(config.idle_stream_seconds);
    r.set_max_client_streams(l.max_client_streams);
    r.set_max_client_session_bytes(l.max_client_session_bytes);
    r.set_max_client_updates_per_second(l.max_client_updates_per_second);
    r.set_max_client_unary_calls(l.max_client_unary_calls);
    r.set_max_answer_bytes(l.max_answer_bytes);
}

grpc::Status AnswerQueryHeights(const ServedTerrain& served, const ServerConfig& config,
                                const v1::QueryHeightsRequest& request,
                                v1::QueryHeightsResponse& response) {
    const auto count = static_cast<size_t>(request.points_size());
    if (count > config.max_batch_updates) {
        return BatchTooLarge("QueryHeightsRequest.points", count, config.max_batch_updates);
    }
    response.mutable_results()->Reserve(request.points_size());
    for (const v1::Point2& p : request.points()) {
        Session fresh;
        FillGround(served, served.Follow(fresh, {p.x(), p.y()}), *response.add_results(), &fresh);
    }
    return grpc::Status::OK;
}

grpc::Status AnswerSamplePath(const ServedTerrain& served, const ServerConfig& config,
                              const v1::SamplePathRequest& request,
                              v1::SamplePathResponse& response) {
    const auto& vertices = request.vertices();
    if (vertices.empty()) return BadPath("vertices is empty");
    if (static_cast<size_t>(vertices.size()) > config.max_path_samples) {
        return BadPath("more vertices than max_path_samples");
    }
    const double spacing = request.spacing();
    if (!std::isfinite(spacing) || spacing <= 0) return BadPath("spacing must be finite and > 0");
    double length = 0;
    for (int i = 0; i < vertices.size(); ++i) {
        if (!std::isfinite(vertices[i].x()) || !std::isfinite(vertices[i].y())) {
            return BadPath("a vertex has a NaN or infinite coordinate");
        }
        if (i > 0) {
            length += std::hypot(vertices[i].x() - vertices[i - 1].x(),
                                 vertices[i].y() - vertices[i - 1].y());
        }
    }
    const double samples = std::floor(length / spacing) + 2;
    if (!std::isfinite(length) || samples > config.max_path_samples) {
        return PathTooLong(length, spacing, config.max_path_samples);
    }
    if (samples * kMinPathSampleBytes > static_cast<double>(config.limits.max_answer_bytes)) {
        return AnswerTooLarge("SamplePath", static_cast<size_t>(samples * kMinPathSampleBytes),
                              config.limits.max_answer_bytes);
    }
    response.set_length(length);

    // One walker along the polyline: every sample, and every interior vertex too (so that the
    // blocked rule follows the polyline and not the chord between two samples across a corner;
    // a vertex is reported only when the walk stops there).
    const Locator& locator = *served.locator;
    Session walker;
    Vec2 last{vertices[0].x(), vertices[0].y()};
    double last_distance = 0;
    // Returns false when the walk stopped at a blocked triangle.
    auto visit = [&](Vec2 p, double distance, bool report) {
        const LocateResult located = locator.Follow(walker, p);
        const bool blocked = located.status == LocateStatus::kBlocked;
        if (report || blocked) {
            v1::PathSample& sample = *response.add_samples();
            const Vec2 at = blocked ? located.position : p;
            sample.set_distance(blocked ? last_distance + std::hypot(at.x - last.x, at.y - last.y)
                                        : distance);
            sample.mutable_position()->set_x(at.x);
            sample.mutable_position()->set_y(at.y);
            sample.set_status(ToProto(located.status));
            const bool ground = located.triangle != kNoTriangle;
            sample.set_height(ground ? located.height : std::nan(""));
            if (ground) {
                sample.mutable_triangle()->set_pack_id(served.pack_id);
                sample.mutable_triangle()->set_triangle(located.triangle);
            }
        }
        last = p;
        last_distance = distance;
        return !blocked;
    };

    double segment_start = 0;  // distance at vertices[i - 1]
    double next_sample = 0;
    if (!visit(last, 0, true)) {
        response.set_blocked(true);
        return grpc::Status::OK;
    }
    next_sample = spacing;
    for (int i = 1; i < vertices.size(); ++i) {
        const Vec2 a{vertices[i - 1].x(), vertices[i - 1].y()};
        const Vec2 b{vertices[i].x(), vertices[i].y()};
        const double segment = std::hypot(b.x - a.x, b.y - a.y);
        // Samples strictly inside the segment, then its end vertex.
        while (next_sample < segment_start + segment) {
            const double f = (next_sample - segment_start) / segment;
            if (!visit({a.x + f * (b.x - a.x), a.y + f * (b.y - a.y)}, next_sample, true)) {
                response.set_blocked(true);
                return grpc::Status::OK;
            }
            next_sample += spacing;
        }
        segment_start += segment;
        const bool end = i + 1 == vertices.size();
        if (!visit(b, segment_start, end)) {
            response.set_blocked(true);
            return grpc::Status::OK;
        }
    }
    return grpc::Status::OK;
}

}  // namespace terrain::server
