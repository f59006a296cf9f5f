#include "terrain/ellipsoid.h"

#include <cmath>

#include "proj_context.h"
#include "terrain/frame.h"

namespace terrain::geo {

Vec2 Ellipsoid::MetresPerDegree(double latitude) const {
    const double f = flattening();
    const double e2 = f * (2 - f);
    const double phi = latitude * (M_PI / 180.0);
    const double s = std::sin(phi);
    const double w = std::sqrt(1 - e2 * s * s);
    const double prime_vertical = semi_major / w;                 // N
    const double meridian = semi_major * (1 - e2) / (w * w * w);  // M
    return {prime_vertical * std::cos(phi) * (M_PI / 180.0), meridian * (M_PI / 180.0)};
}

Ellipsoid EllipsoidOf(const std::string& crs) {
    ProjContext& context = ThisThreadContext();
    ProjObject object = context.CreateCrs(crs);
    Ellipsoid ellipsoid;
    // The geodetic CRS under a projected or compound one, then its datum's ellipsoid.
    ProjObject geodetic{proj_crs_get_geodetic_crs(context.get(), object.get())};
    if (!geodetic) return ellipsoid;
    if (ProjObject found{proj_get_ellipsoid(context.get(), geodetic.get())}) {
        int computed = 0;
        double semi_minor = 0;
        proj_ellipsoid_get_parameters(context.get(), found.get(), &ellipsoid.semi_major,
                                      &semi_minor, &computed, &ellipsoid.inverse_flattening);
    }
    return ellipsoid;
}

Vec3 MetricNormal(Vec3 n, const Ellipsoid& ellipsoid, double latitude) {
    // The plane z = a lon + b lat + c has normal (-a, -b, 1) in degrees; in metres x = sx lon,
    // y = sy lat, so z = (a / sx) x + (b / sy) y + c.
    const Vec2 scale = ellipsoid.MetresPerDegree(latitude);
    const Vec3 m{n.x / scale.x, n.y / scale.y, n.z};
    const double length = std::sqrt(m.x * m.x + m.y * m.y + m.z * m.z);
    if (!(length > 0) || !std::isfinite(length)) return {0, 0, 1};
    return {m.x / length, m.y / length, m.z / length};
}

}  // namespace terrain::geo
