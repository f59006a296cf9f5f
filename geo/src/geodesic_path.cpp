#include "terrain/geodesic_path.h"

#include <cmath>

namespace terrain::geo {

PathSegment::PathSegment(Vec2 a, Vec2 b, bool geodesic, const Ellipsoid& ellipsoid)
    : a_(a), b_(b), geodesic_(geodesic) {
    if (!geodesic_) {
        length_ = std::hypot(b.x - a.x, b.y - a.y);
        return;
    }
    geod_init(&earth_, ellipsoid.semi_major, ellipsoid.flattening());
    geod_inverseline(&line_, &earth_, a.y, a.x, b.y, b.x, 0);
    length_ = line_.s13;
}

Vec2 PathSegment::At(double distance) const {
    if (!geodesic_) {
        const double f = length_ > 0 ? distance / length_ : 0;
        return {a_.x + f * (b_.x - a_.x), a_.y + f * (b_.y - a_.y)};
    }
    double latitude = 0, longitude = 0;
    geod_position(&line_, distance, &latitude, &longitude, nullptr);
    // geod_position unrolls nothing: longitudes stay in [-180, 180]. Keep the segment's side of
    // the antimeridian, as its ends give it.
    while (longitude - a_.x > 180) longitude -= 360;
    while (longitude - a_.x < -180) longitude += 360;
    return {longitude, latitude};
}

double PathDistance(Vec2 a, Vec2 b, bool geodesic, const Ellipsoid& ellipsoid) {
    return PathSegment(a, b, geodesic, ellipsoid).length();
}

PathWalk::PathWalk(std::span<const Vec2> vertices, bool geodesic, const Ellipsoid& ellipsoid)
    : vertices_(vertices.begin(), vertices.end()), geodesic_(geodesic), ellipsoid_(ellipsoid) {
    segments_.reserve(vertices_.empty() ? 0 : vertices_.size() - 1);
    for (size_t i = 1; i < vertices_.size(); ++i) {
        segments_.emplace_back(vertices_[i - 1], vertices_[i], geodesic_, ellipsoid_);
        length_ += segments_.back().length();
    }
}

}  // namespace terrain::geo
