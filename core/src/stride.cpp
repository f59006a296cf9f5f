#include "terrain/stride.h"

#include <algorithm>
#include <cmath>

#include "terrain/surface.h"

namespace terrain {

double SlopeAdaptiveStride(double slope_radians, const StrideOptions& options) {
    return options.base_stride * std::max(options.min_fraction, std::cos(slope_radians));
}

std::vector<Vec2> AdaptiveSamples(const Locator& locator, const std::vector<Vec2>& path,
                                  const StrideOptions& options) {
    constexpr size_t kMaxSamples = 10'000'000;
    std::vector<Vec2> samples;
    if (path.empty() || !(options.base_stride > 0) || !(options.min_fraction > 0)) return samples;
    Session session;
    samples.push_back(path.front());
    for (size_t i = 1; i < path.size() && samples.size() < kMaxSamples; ++i) {
        const Vec2 a = path[i - 1], b = path[i];
        const double length = std::hypot(b.x - a.x, b.y - a.y);
        double along = 0;
        while (samples.size() < kMaxSamples) {
            const LocateResult here = locator.Follow(session, samples.back());
            const double slope = here.status == LocateStatus::kOk
                                     ? SlopeRadians(locator.terrain().mesh, here.triangle)
                                     : 0.0;
            along += SlopeAdaptiveStride(slope, options);
            if (along >= length) break;
            const double s = along / length;
            samples.push_back({a.x + s * (b.x - a.x), a.y + s * (b.y - a.y)});
        }
        samples.push_back(b);
    }
    return samples;
}

}  // namespace terrain
