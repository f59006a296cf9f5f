#include "handlers.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "follow_stream.h"
#include "frames.h"
#include "ground_columns.h"
#include "status_mapping.h"
#include "terrain/body.h"
#include "terrain/geodesic_path.h"
#include "terrain/text_safety.h"

namespace terrain::server {
namespace {

// Proto string fields must be UTF-8 or every client fails to parse the message; a pack's
// strings are checked at build and open, this is the last line.
std::string Utf8(const std::string& text) {
    return IsValidUtf8(text) ? text : EscapeForMessage(text);
}

// The proto's fields of each shared struct, in one place each.
void FillCrs(const CrsInfo& crs, v1::GetTerrainInfoResponse& r) {
    r.set_crs_wkt(Utf8(crs.wkt));
    r.set_epsg(crs.epsg);
    r.set_crs_name(Utf8(crs.name));
    r.set_geographic(crs.geographic);
    r.set_horizontal_unit(Utf8(crs.horizontal_unit));
    r.set_vertical_unit(Utf8(crs.vertical_unit));
    r.set_vertical_datum(Utf8(crs.vertical_datum));
}

void FillSummary(const TerrainSummary& summary, v1::GetTerrainInfoResponse& r) {
    r.set_min_x(summary.bounds.min_x);
    r.set_min_y(summary.bounds.min_y);
    r.set_max_x(summary.bounds.max_x);
    r.set_max_y(summary.bounds.max_y);
    r.set_vertex_count(summary.vertex_count);
    r.set_triangle_count(summary.triangle_count);
    r.set_surface_triangle_count(summary.surface_triangle_count);
    r.set_mean_edge_length(summary.mean_edge_length);
    r.set_has_blocked(summary.has_blocked);
}

}  // namespace

void AnswerGetTerrainInfo(const ServedTerrain& served, const ServerConfig& config,
                          v1::GetTerrainInfoResponse& r) {
    const Terrain& terrain = served.terrain;
    const PackMetadata& meta = served.metadata;
    r.set_pack_id(served.pack_id);
    r.set_pack_format_version(served.pack_format_version);
    r.set_source_name(Utf8(meta.source_name));
    r.set_source_checksum(meta.source_checksum);
    FillCrs(meta.crs, r);
    FillSummary(terrain.summary(), r);
    // A mesh built without sharding has an empty shard list: it is one shard (so is a grid).
    r.set_shard_count(static_cast<uint32_t>(std::max<size_t>(terrain.mesh.shards().size(), 1)));
    r.set_layout(terrain.layout_name());
    r.set_terrain_version(served.terrain_version);
    r.set_locator(std::string(served.locator_name()));
    r.set_max_batch_updates(config.max_batch_updates);
    r.set_max_entities_per_stream(config.max_entities_per_stream);
    r.set_max_message_bytes(config.max_message_bytes);
    r.set_idle_session_seconds(config.idle_session_seconds);
    r.set_max_path_samples(config.max_path_samples);
    r.set_max_body_contacts(Footprint::kMaxContacts);
    r.set_max_body_extent(config.max_body_extent);
    r.set_session_bytes(static_cast<uint32_t>(FollowStream::kSessionBytes));
    const ClientLimits& l = config.limits;
    r.set_idle_stream_seconds(config.idle_stream_seconds);
    r.set_max_client_streams(l.max_client_streams);
    r.set_max_client_session_bytes(l.max_client_session_bytes);
    r.set_max_client_updates_per_second(l.max_client_updates_per_second);
    r.set_max_client_unary_calls(l.max_client_unary_calls);
    r.set_max_answer_bytes(l.max_answer_bytes);
}

namespace {

struct NamedTerrain {
    const ServedTerrain* served;
    const std::string* name;  // null: do not name it in the results
};

// A request's points, whichever shape they came in: rows (Point2) or columns.
class PointRows {
  public:
    explicit PointRows(const v1::QueryHeightsRequest& request)
        : request_(request), columnar_(request.has_columns()) {}
    [[nodiscard]] bool columnar() const { return columnar_; }
    [[nodiscard]] size_t size() const {
        return static_cast<size_t>(columnar_ ? request_.columns().x_size()
                                             : request_.points_size());
    }
    [[nodiscard]] Vec2 at(int i) const {
        if (columnar_) return {request_.columns().x(i), request_.columns().y(i)};
        return {request_.points(i).x(), request_.points(i).y()};
    }
    // INVALID_ARGUMENT for both shapes at once, or columns of different lengths.
    [[nodiscard]] grpc::Status CheckShape() const {
        if (!columnar_) return grpc::Status::OK;
        if (request_.points_size() != 0) {
            return {grpc::StatusCode::INVALID_ARGUMENT,
                    "QueryHeightsRequest: both points and columns are set; send one shape"};
        }
        const v1::PointColumns& columns = request_.columns();
        if (columns.y_size() != columns.x_size()) {
            return {grpc::StatusCode::INVALID_ARGUMENT,
                    "QueryHeightsRequest.columns: " + std::to_string(columns.x_size()) +
                        " x values and " + std::to_string(columns.y_size()) + " y values"};
        }
        return grpc::Status::OK;
    }

  private:
    const v1::QueryHeightsRequest& request_;
    const bool columnar_;
};

// Each point by the first dataset with ground there, else by the first dataset's answer.
grpc::Status QueryDatasets(const std::vector<NamedTerrain>& datasets, const ServerConfig& config,
                           const v1::QueryHeightsRequest& request,
                           v1::QueryHeightsResponse& response) {
    const PointRows rows(request);
    const size_t count = rows.size();
    if (count > config.max_batch_updates) {
        return BatchTooLarge(
            rows.columnar() ? "QueryHeightsRequest.columns" : "QueryHeightsRequest.points", count,
            config.max_batch_updates);
    }
    if (grpc::Status status = rows.CheckShape(); !status.ok()) return status;
    if (grpc::Status status =
            VersionReached(datasets.front().served->terrain_version, request.min_terrain_version(),
                           "QueryHeightsRequest.min_terrain_version");
        !status.ok()) {
        return status;
    }
    response.set_terrain_version(datasets.front().served->terrain_version);
    const geo::FrameSpec spec = ToFrameSpec(request.frame());
    std::optional<GroundColumnsWriter> columns;
    const bool named = datasets.front().name != nullptr;  // the answers name their dataset
    if (rows.columnar()) {
        v1::GroundColumns& out = *response.mutable_columns();
        columns.emplace(out, count, request.with_normals());
        if (named) {
            out.mutable_dataset_index()->Resize(static_cast<int>(count), 0);
            for (const NamedTerrain& d : datasets) out.add_dataset_pack_id(d.served->pack_id);
        } else {
            out.set_pack_id(datasets.front().served->pack_id);
        }
    } else {
        response.mutable_results()->Reserve(static_cast<int>(count));
        for (size_t i = 0; i < count; ++i) response.add_results();
    }
    // The points each dataset is asked (those no earlier one had ground at), their fresh
    // sessions and answers: located together, so that their memory reads overlap.
    std::vector<size_t> asked(count);
    for (size_t i = 0; i < count; ++i) asked[i] = i;
    std::vector<Vec2> points;
    std::vector<Session> sessions;
    std::vector<Session*> session_of;
    std::vector<LocateResult> located;
    for (size_t d = 0; d < datasets.size() && !asked.empty(); ++d) {
        const ServedTerrain& served = *datasets[d].served;
        const geo::FrameTransform* frame = nullptr;
        if (grpc::Status status = ResolveFrame(served, spec, "QueryHeightsRequest.frame", frame);
            !status.ok()) {
            return status;
        }
        // This dataset's CRS may differ from the previous one's: convert the points afresh.
        points.clear();
        for (const size_t i : asked) points.push_back(rows.at(static_cast<int>(i)));
        frame->ToSource(points);
        sessions.assign(asked.size(), Session{});
        session_of.resize(asked.size());
        for (size_t k = 0; k < asked.size(); ++k) session_of[k] = &sessions[k];
        located.resize(asked.size());
        served.FollowBatch(session_of, points, located);
        size_t still = 0;  // asked points without ground yet, compacted to the front
        for (size_t k = 0; k < asked.size(); ++k) {
            const size_t i = asked[k];
            // Ground answers; where no dataset has any, the first dataset's answer stands (its
            // OUTSIDE or INVALID_POSITION).
            const bool ground = HasGround(located[k]);
            if (!ground) asked[still++] = i;
            if (!ground && d > 0) continue;
            if (columns) {
                columns->Set(i, served, located[k], &sessions[k], frame->height_offset());
                if (named)
                    response.mutable_columns()->set_dataset_index(static_cast<int>(i),
                                                                  static_cast<uint32_t>(d));
                continue;
            }
            v1::HeightResult& r = *response.mutable_results(static_cast<int>(i));
            r.Clear();
            FillGround(served, located[k], r, &sessions[k], frame->height_offset());
            if (named) r.set_dataset(*datasets[d].name);
        }
        asked.resize(still);
    }
    return grpc::Status::OK;
}

}  // namespace

grpc::Status AnswerGetTerrainInfo(const Catalogue& catalogue, const ServerConfig& config,
                                  const v1::GetTerrainInfoRequest& request,
                                  v1::GetTerrainInfoResponse& response) {
    std::shared_ptr<const ServedTerrain> served;
    if (grpc::Status status =
            catalogue.Lookup(request.dataset(), "GetTerrainInfoRequest.dataset", served);
        !status.ok()) {
        return status;
    }
    AnswerGetTerrainInfo(*served, config, response);
    response.set_dataset(request.dataset().empty() ? catalogue.default_name : request.dataset());
    response.set_catalogue_generation(catalogue.generation);
    for (const auto& [name, dataset] : catalogue.datasets) {
        v1::DatasetSummary& summary = *response.add_datasets();
        summary.set_name(name);
        summary.set_pack_id(dataset->pack_id);
        summary.set_source_name(Utf8(dataset->metadata.source_name));
        summary.set_epsg(dataset->metadata.crs.epsg);
        summary.set_crs_name(Utf8(dataset->metadata.crs.name));
        summary.set_geographic(dataset->metadata.crs.geographic);
        summary.set_is_default(name == catalogue.default_name);
    }
    return grpc::Status::OK;
}

grpc::Status AnswerQueryHeights(const Catalogue& catalogue, const ServerConfig& config,
                                const v1::QueryHeightsRequest& request,
                                v1::QueryHeightsResponse& response) {
    if (request.datasets_size() > kMaxQueryDatasets) {
        return {grpc::StatusCode::INVALID_ARGUMENT,
                "QueryHeightsRequest.datasets: " + std::to_string(request.datasets_size()) +
                    " datasets, over the limit of " + std::to_string(kMaxQueryDatasets)};
    }
    std::vector<std::shared_ptr<const ServedTerrain>> held;  // alive for the call
    std::vector<NamedTerrain> datasets;
    if (request.datasets().empty()) {
        held.push_back(catalogue.Find(""));
        datasets.push_back({held.back().get(), nullptr});
    }
    for (const std::string& name : request.datasets()) {
        std::shared_ptr<const ServedTerrain> served;
        if (grpc::Status status = catalogue.Lookup(name, "QueryHeightsRequest.datasets", served);
            !status.ok()) {
            return status;
        }
        held.push_back(std::move(served));
        datasets.push_back({held.back().get(), request.datasets_size() > 1 ? &name : nullptr});
    }
    return QueryDatasets(datasets, config, request, response);
}

grpc::Status AnswerQueryHeights(const ServedTerrain& served, const ServerConfig& config,
                                const v1::QueryHeightsRequest& request,
                                v1::QueryHeightsResponse& response) {
    return QueryDatasets({{&served, nullptr}}, config, request, response);
}

grpc::Status AnswerSamplePath(const Catalogue& catalogue, const ServerConfig& config,
                              const v1::SamplePathRequest& request,
                              v1::SamplePathResponse& response) {
    std::shared_ptr<const ServedTerrain> served;
    if (grpc::Status status =
            catalogue.Lookup(request.dataset(), "SamplePathRequest.dataset", served);
        !status.ok()) {
        return status;
    }
    return AnswerSamplePath(*served, config, request, response);
}

grpc::Status AnswerSamplePath(const ServedTerrain& served, const ServerConfig& config,
                              const v1::SamplePathRequest& request,
                              v1::SamplePathResponse& response) {
    if (grpc::Status status = VersionReached(served.terrain_version, request.min_terrain_version(),
                                             "SamplePathRequest.min_terrain_version");
        !status.ok()) {
        return status;
    }
    const auto& vertices = request.vertices();
    if (vertices.empty()) return BadPath("vertices is empty");
    if (static_cast<size_t>(vertices.size()) > config.max_path_samples) {
        return BadPath("more vertices than max_path_samples");
    }
    const double spacing = request.spacing();
    if (!std::isfinite(spacing) || spacing <= 0) return BadPath("spacing must be finite and > 0");
    const geo::FrameTransform* frame = nullptr;
    if (grpc::Status status =
            ResolveFrame(served, ToFrameSpec(request.frame()), "SamplePathRequest.frame", frame);
        !status.ok()) {
        return status;
    }
    // Geodesics in a geographic frame (lengths in metres), straight lines in a projected one.
    const bool geodesic = frame->geographic();
    std::vector<Vec2> points;
    points.reserve(static_cast<size_t>(vertices.size()));
    for (const v1::Point2& v : vertices) {
        if (!std::isfinite(v.x()) || !std::isfinite(v.y())) {
            return BadPath("a vertex has a NaN or infinite coordinate");
        }
        if (geodesic && std::abs(v.y()) > 90) {
            return BadPath("a vertex's latitude is beyond +-90 degrees");
        }
        points.push_back({v.x(), v.y()});
    }
    const geo::PathWalk path(points, geodesic, frame->ellipsoid());
    const double length = path.length();
    const double samples = path.MaxSamples(spacing);
    if (!std::isfinite(length) || samples > config.max_path_samples) {
        return PathTooLong(length, spacing, config.max_path_samples);
    }
    if (samples * kMinPathSampleBytes > static_cast<double>(config.limits.max_answer_bytes)) {
        return AnswerTooLarge("SamplePath", static_cast<size_t>(samples * kMinPathSampleBytes),
                              config.limits.max_answer_bytes);
    }
    response.set_length(length);
    response.set_terrain_version(served.terrain_version);

    // One session walks the path's stops (PathWalk: the samples, and the interior vertices so
    // that the blocked rule follows the polyline). Positions are in the request's frame and
    // converted one by one: the walk ends at the first blocked triangle, reported where it
    // stopped.
    const Locator& locator = *served.locator;
    const double height_offset = frame->height_offset();
    Session walker;
    geo::PathStop last{points.front(), 0, true};
    const bool walked = path.Walk(spacing, [&](const geo::PathStop& stop) {
        Vec2 source = stop.position;
        frame->ToSource({&source, 1});
        const LocateResult located = served.WithLoneSample(locator.Follow(walker, source));
        const bool blocked = located.status == LocateStatus::kBlocked;
        if (stop.sample || blocked) {
            v1::PathSample& sample = *response.add_samples();
            const Vec2 at = blocked ? frame->FromSource(located.position) : stop.position;
            sample.set_distance(blocked ? last.distance + path.Distance(last.position, at)
                                        : stop.distance);
            sample.mutable_position()->set_x(at.x);
            sample.mutable_position()->set_y(at.y);
            sample.set_status(served.StatusOf(located));
            sample.set_height(HasGround(located) ? located.height - height_offset : std::nan(""));
            if (located.triangle != kNoTriangle) {
                sample.mutable_triangle()->set_pack_id(served.pack_id);
                sample.mutable_triangle()->set_triangle(located.triangle);
            }
        }
        last = stop;
        return !blocked;
    });
    response.set_blocked(!walked);
    return grpc::Status::OK;
}

ResultCounts CountResults(const v1::QueryHeightsResponse& response) {
    ResultCounts counts;
    for (const v1::HeightResult& result : response.results()) counts.Add(result.status());
    for (const int status : response.columns().status()) {
        counts.Add(static_cast<v1::LocateStatus>(status));
    }
    return counts;
}

ResultCounts CountResults(const v1::SamplePathResponse& response) {
    ResultCounts counts;
    for (const v1::PathSample& sample : response.samples()) counts.Add(sample.status());
    return counts;
}

}  // namespace terrain::server
