#include <cmath>
#include <cstdio>
#include <utility>

#include "terrain/frame.h"

namespace terrain::geo {

FrameSpec FrameSpec::Crs(std::string crs) {
    FrameSpec spec;
    spec.kind = Kind::kCrs;
    spec.crs = std::move(crs);
    return spec;
}

FrameSpec FrameSpec::Local(double longitude, double latitude, double height) {
    FrameSpec spec;
    spec.kind = Kind::kLocal;
    spec.longitude = longitude;
    spec.latitude = latitude;
    spec.height = height;
    return spec;
}

std::string FrameSpec::Key() const {
    switch (kind) {
        case Kind::kSource:
            return "source";
        case Kind::kCrs:
            return crs;
        case Kind::kLocal: {
            char text[96];
            std::snprintf(text, sizeof text, "local(%.17g, %.17g, %.17g)", longitude, latitude,
                          height);
            return text;
        }
    }
    return "source";
}

void FrameSpec::Validate() const {
    if (kind == Kind::kCrs) {
        if (crs.empty()) throw FrameError("frame.crs is empty");
        if (crs.size() > kMaxFrameCrsBytes) {
            throw FrameError("frame.crs is " + std::to_string(crs.size()) +
                             " bytes, over the limit of " + std::to_string(kMaxFrameCrsBytes));
        }
    }
    if (kind == Kind::kLocal) {
        if (!std::isfinite(longitude) || !std::isfinite(latitude) || !std::isfinite(height) ||
            std::abs(latitude) > 90 || std::abs(longitude) > 360) {
            throw FrameError(
                "frame.local's origin must be finite, latitude in [-90, 90] and longitude in "
                "[-360, 360] degrees");
        }
    }
}

}  // namespace terrain::geo
