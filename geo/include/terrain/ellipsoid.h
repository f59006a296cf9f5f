// The ellipsoid of a geographic CRS and its metric: what a degree of longitude or latitude
// measures at a latitude, so that normals, slopes and distances on geographic terrain are metric.
#pragma once

#include <string>

#include "terrain/types.h"

namespace terrain::geo {

struct Ellipsoid {
    double semi_major = 6378137.0;              // metres (WGS 84 by default)
    double inverse_flattening = 298.257223563;  // 0: a sphere

    [[nodiscard]] double flattening() const {
        return inverse_flattening == 0 ? 0 : 1 / inverse_flattening;
    }
    // Metres per degree of longitude (x) and of latitude (y) at `latitude` degrees: the parallel's
    // and the meridian's radius of curvature.
    [[nodiscard]] Vec2 MetresPerDegree(double latitude) const;
};

// The ellipsoid of the geodetic datum under `crs` (WKT, "EPSG:n" or a PROJ string), or WGS 84's
// when PROJ cannot tell. Throws FrameError when PROJ cannot read `crs`.
[[nodiscard]] Ellipsoid EllipsoidOf(const std::string& crs);

// A plane's upward unit normal `n` computed with plan coordinates in degrees (longitude, latitude)
// and heights in metres, as the normal of the same plane in metres (east, north, up) at
// `latitude`.
[[nodiscard]] Vec3 MetricNormal(Vec3 n, const Ellipsoid& ellipsoid, double latitude);

}  // namespace terrain::geo
