// A polyline's segments as a path is walked: straight lines in a projected frame (lengths in its
// units), geodesics on the ellipsoid in a geographic one (lengths in metres, positions in degrees).
#pragma once

#include <geodesic.h>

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

}  // namespace terrain::geo
