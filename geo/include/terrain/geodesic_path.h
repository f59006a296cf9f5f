// A polyline's segments as a path is walked: straight lines in a projected frame (lengths in its
// units), geodesics on the ellipsoid in a geographic one (lengths in metres, positions in degrees).
#pragma once

#include <geodesic.h>

#include <cmath>
#include <span>
#include <vector>

#include "terrain/ellipsoid.h"
#include "terrain/types.h"

namespace terrain::geo {

class PathSegment {
  public:
    // `geodesic`: a and b are (longitude, latitude) degrees on `ellipsoid`.
    PathSegment(Vec2 a, Vec2 b, bool geodesic, const Ellipsoid& ellipsoid);

    [[nodiscard]] double length() const { return length_; }
    // The point `distance` along the segment from a (0 <= distance <= length()).
    [[nodiscard]] Vec2 At(double distance) const;

  private:
    Vec2 a_, b_;
    bool geodesic_;
    double length_ = 0;
    geod_geodesic earth_{};
    geod_geodesicline line_{};
};

// The path's length between two points: plan distance, or the geodesic's metres.
[[nodiscard]] double PathDistance(Vec2 a, Vec2 b, bool geodesic, const Ellipsoid& ellipsoid);

// One stop of a walk along a polyline (PathWalk::Walk).
struct PathStop {
    Vec2 position;    // in the polyline's frame
    double distance;  // along the polyline from its first vertex
    // A sample: the first vertex, every `spacing` along the polyline, the last vertex. Not one:
    // an interior vertex, visited so that a walker follows the polyline round its corners
    // rather than the chord between two samples.
    bool sample;
};

// A polyline as SamplePath walks it: its segments (as PathSegment), their total length, and the
// stops of a walk at a spacing.
class PathWalk {
  public:
    // At least one vertex, every coordinate finite (latitudes within +-90 when `geodesic`).
    PathWalk(std::span<const Vec2> vertices, bool geodesic, const Ellipsoid& ellipsoid);

    [[nodiscard]] double length() const { return length_; }
    // The most samples a walk at `spacing` (> 0) visits: both ends and one per spacing.
    [[nodiscard]] double MaxSamples(double spacing) const {
        return std::floor(length_ / spacing) + 2;
    }
    // The distance from `a` to `b` along a straight piece of the path (the walk's frame).
    [[nodiscard]] double Distance(Vec2 a, Vec2 b) const {
        return PathDistance(a, b, geodesic_, ellipsoid_);
    }

    // Visits the stops in order: the first vertex; then, segment by segment, the samples strictly
    // inside it and its end vertex (a sample when it is the last one). A sample that falls on an
    // interior vertex is visited after it, as the next segment's first. Stops as soon as
    // `visit(const PathStop&)` returns false; returns whether every stop was visited.
    template <typename Visit>
    bool Walk(double spacing, Visit&& visit) const {
        if (vertices_.empty()) return true;
        if (!visit(PathStop{vertices_.front(), 0, true})) return false;
        double segment_start = 0;  // the distance at the segment's first vertex
        double next_sample = spacing;
        for (size_t i = 0; i < segments_.size(); ++i) {
            const PathSegment& segment = segments_[i];
            for (; next_sample < segment_start + segment.length(); next_sample += spacing) {
                if (!visit(PathStop{segment.At(next_sample - segment_start), next_sample, true})) {
                    return false;
                }
            }
            segment_start += segment.length();
            if (!visit(PathStop{vertices_[i + 1], segment_start, i + 1 == segments_.size()})) {
                return false;
            }
        }
        return true;
    }

  private:
    std::vector<Vec2> vertices_;
    std::vector<PathSegment> segments_;
    bool geodesic_;
    Ellipsoid ellipsoid_;
    double length_ = 0;
};

}  // namespace terrain::geo
