// The terrain the service answers from: immutable once built, shared by every stream and call.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "server_config.h"
#include "status_mapping.h"
#include "terrain/ellipsoid.h"
#include "terrain/frame.h"
#include "terrain/locator.h"
#include "terrain/pack.h"
#include "terrain/surface.h"
#include "terrain/v1/terrain.pb.h"

namespace terrain::server {

struct DatasetEdits;  // terrain_edits.h

struct ServedTerrain {
    Terrain terrain;
    // Names this terrain build in TriangleRefs: the pack's id, or TerrainChecksum for a terrain
    // built in memory at start (deterministic, so a restart on the same input keeps its hints).
    uint64_t pack_id = 0;
    uint32_t pack_format_version = 0;  // 0: not from a pack
    std::string source_path;           // the pack folder or input it was loaded from
    PackMetadata metadata;             // set by SetMetadata
    // What frames convert to (pack id, WKT, geographic) and, on a geographic terrain, the
    // ellipsoid that makes its normals metric. Derived from `metadata` by SetMetadata.
    geo::SourceCrs source_crs;
    std::optional<geo::Ellipsoid> ellipsoid;
    std::optional<Bounds> footprint;   // a raster's extent: no ground inside it is NODATA
    std::unique_ptr<Locator> locator;  // over `terrain`, so a ServedTerrain never moves
    // --locator null: Follow and QueryHeights answer without terrain work (see kNullLocator);
    // `locator` is then nas, for SamplePath.
    bool null_answers = false;
    // Edits (TerrainAdmin.EditTerrain): this terrain's version (0: the pack as built), the
    // version at which each triangle last changed (null before the first edit), and the
    // dataset's edit log and applied ids, shared by all its versions (null: edits refused).
    uint64_t terrain_version = 0;
    std::shared_ptr<const std::vector<uint32_t>> changed_at;
    std::shared_ptr<DatasetEdits> edits;

    // Whether triangle t changed after version `since` (a session or hint of that version on
    // it is stale).
    [[nodiscard]] bool ChangedSince(TriangleId t, uint64_t since) const {
        return changed_at && t < changed_at->size() && (*changed_at)[t] > since;
    }

    [[nodiscard]] std::string_view locator_name() const {
        return null_answers ? std::string_view(kNullLocator) : locator->name();
    }
    // Records `metadata` and what follows from it (after pack_id is final).
    void SetMetadata(PackMetadata metadata);

    // The status a result carries: NODATA for a point without ground inside the footprint.
    [[nodiscard]] v1::LocateStatus StatusOf(const LocateResult& located) const {
        if (located.status == LocateStatus::kOutside && footprint) {
            const Vec2 p = located.position;
            if (p.x >= footprint->min_x && p.x <= footprint->max_x && p.y >= footprint->min_y &&
                p.y <= footprint->max_y) {
                return v1::LOCATE_STATUS_NODATA;
            }
        }
        return ToProto(located.status);
    }

    // The answer to an entity at p: the locator's, or the null service's fixed one.
    [[nodiscard]] LocateResult Follow(Session& session, Vec2 p) const {
        if (null_answers) return {LocateStatus::kOk, 0, p, 0.0, {}};
        return WithLoneSample(locator->Follow(session, p));
    }

    // Follow of many entities at once (the locator's FollowBatch: the same answers, their memory
    // reads overlapped). The sessions must be distinct.
    void FollowBatch(std::span<Session* const> sessions, std::span<const Vec2> points,
                     std::span<LocateResult> results) const {
        if (null_answers) {
            for (size_t i = 0; i < points.size(); ++i) {
                results[i] = {LocateStatus::kOk, 0, points[i], 0.0, {}};
            }
            return;
        }
        locator->FollowBatch(sessions, points, results);
        for (LocateResult& result : results) result = WithLoneSample(result);
    }

    // A point without ground that is a lone sample (a valid raster sample no triangle touches)
    // answers the sample's height: kOk with no triangle. Only off the ground, so the hot path
    // pays nothing.
    [[nodiscard]] LocateResult WithLoneSample(LocateResult located) const {
        if (located.status != LocateStatus::kOutside || metadata.lone_samples.samples.empty()) {
            return located;
        }
        if (const std::optional<float> h = metadata.lone_samples.HeightAt(located.position)) {
            located.status = LocateStatus::kOk;
            located.height = *h;
        }
        return located;
    }
};

// Whether a result has a height: on a triangle (a BLOCKED stop too) or on a lone sample.
[[nodiscard]] inline bool HasGround(const LocateResult& located) {
    return located.triangle != kNoTriangle || located.status == LocateStatus::kOk;
}

// XXH3-64 of the mesh's vertex, triangle and attribute tables (in memory, in id order), or of
// the grid layout's samples and placement for a terrain held as a grid alone.
[[nodiscard]] uint64_t TerrainChecksum(const Terrain& terrain);

// `terrain` with the locator `locator_name` and `pack_id`, or TerrainChecksum when it has none
// (a pack already names itself: its tables are not read again to name it). On a terrain held as
// a grid alone "nas" is "nas-grid" (the same search on that layout); another mesh locator is
// refused. Throws std::runtime_error for an unknown or refused locator.
[[nodiscard]] std::unique_ptr<ServedTerrain> MakeServedTerrain(
    Terrain terrain, const std::string& locator_name, std::optional<uint64_t> pack_id = {});

struct DatasetSource;

// One dataset (a pack, an input prepared now, or the bundled default terrain), logging each
// stage. Throws (PackError, LoadError, std::runtime_error) with a message naming the file.
[[nodiscard]] std::unique_ptr<ServedTerrain> LoadServedTerrain(const DatasetSource& source,
                                                               const std::string& locator);
// The first dataset `config` names (tests and benchmarks that serve one terrain).
[[nodiscard]] std::unique_ptr<ServedTerrain> LoadServedTerrain(const ServerConfig& config);

// The ground part of a result, shared by HeightResult and EntityResult (same field names).
// A lone sample has no triangle: no normal, and a NaN slope.
// `session`: the one the answer came from, when there is one; while it stands on the answer's
// triangle its copy of the corners gives the normal, sparing the mesh reads (cache misses on a
// large terrain with many entities). The same doubles either way. `height_offset`: the request
// frame's (subtracted from the height).
// The upward unit normal of `located.triangle` (which must be one), metric on a geographic
// terrain; from the session's copy of the corners while it stands there (see FillGround).
[[nodiscard]] inline Vec3 GroundNormal(const ServedTerrain& served, const LocateResult& located,
                                       const Session* session) {
    const Terrain& terrain = served.terrain;
    Vec3 n;
    if (session != nullptr && session->triangle == located.triangle) {
        n = PlaneNormal(session->corner, session->z, terrain.frame().quantum);
    } else {
        const Terrain::Corners corners = terrain.CornersOf(located.triangle);
        n = PlaneNormal(corners.xy, corners.z, terrain.frame().quantum);
    }
    // Degrees in plan against metres in height: the same plane in metres east, north and up.
    if (served.ellipsoid) n = geo::MetricNormal(n, *served.ellipsoid, located.position.y);
    return n;
}

template <typename Result>
void FillGround(const ServedTerrain& served, const LocateResult& located, Result& out,
                const Session* session = nullptr, double height_offset = 0) {
    out.set_status(served.StatusOf(located));
    out.set_tests(located.cost.triangle_tests);
    out.set_height(HasGround(located) ? located.height - height_offset : std::nan(""));
    if (located.triangle == kNoTriangle) {
        // No surface: OUTSIDE or NODATA (slope 0), or a lone sample (a height, slope unknown).
        if (located.status == LocateStatus::kOk) out.set_slope_degrees(std::nan(""));
        return;
    }
    v1::TriangleRef& ref = *out.mutable_triangle();
    ref.set_pack_id(served.pack_id);
    ref.set_triangle(located.triangle);
    ref.set_terrain_version(served.terrain_version);
    const Vec3 n = GroundNormal(served, located, session);
    v1::Vector3& normal = *out.mutable_normal();
    normal.set_x(n.x);
    normal.set_y(n.y);
    normal.set_z(n.z);
    out.set_slope_degrees(SlopeOfNormal(n) * (180.0 / M_PI));
}

}  // namespace terrain::server
