// Slope-adaptive stepping (the paper's section 3.1.1): sample more often on steep ground, as a
// walker's stride shortens on a slope, so that fewer triangles are skipped between samples.
#pragma once

#include <vector>

#include "terrain/locator.h"

namespace terrain {

struct StrideOptions {
    double base_stride = 1;     // stride on flat ground, in source-CRS units
    double min_fraction = 0.2;  // the stride never shrinks below this fraction of the base
};

// The plan stride on a slope of `slope_radians`: base * cos(slope), so that the distance
// walked along the surface stays the base stride, and never below min_fraction * base.
[[nodiscard]] double SlopeAdaptiveStride(double slope_radians, const StrideOptions& options);

// Sample positions along the polyline `path`, each stride chosen from the slope of the
// triangle under the previous sample (the base stride where that is off the terrain). Includes
// the first and last points of the path. [Limit: 10^7 samples]
[[nodiscard]] std::vector<Vec2> AdaptiveSamples(const Locator& locator,
                                                const std::vector<Vec2>& path,
                                                const StrideOptions& options);

}  // namespace terrain
