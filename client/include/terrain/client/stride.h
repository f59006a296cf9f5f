// Slope-adaptive stepping for walkers driven through the service: the core's SlopeAdaptiveStride
// (core/include/terrain/stride.h, the paper's section 3.1.1) without the core, which the client
// package does not carry. The slope comes from the last answer (EntityResult.slope_degrees), so a
// walker shortens its next step on steep ground and skips fewer triangles between updates.
// tests/client checks that both give the same strides.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>

#include "terrain/v1/terrain.pb.h"

namespace terrain::client {

struct StrideOptions {
    double base_stride = 1;     // stride on flat ground, in source-CRS plan units
    double min_fraction = 0.2;  // the stride never shrinks below this fraction of the base
};

// The plan stride on a slope of `slope_degrees`: base * cos(slope), so that the distance walked
// along the surface stays the base stride, and never below min_fraction * base.
[[nodiscard]] inline double SlopeAdaptiveStride(double slope_degrees,
                                                const StrideOptions& options) {
    const double radians = slope_degrees * (std::numbers::pi / 180.0);
    return options.base_stride * std::max(options.min_fraction, std::cos(radians));
}

// The stride to take after `last`: from its slope when it stands on a triangle (OK, or BLOCKED on
// an allowed one), else the base stride.
[[nodiscard]] inline double NextStride(const v1::EntityResult& last, const StrideOptions& options) {
    return SlopeAdaptiveStride(last.has_triangle() ? last.slope_degrees() : 0.0, options);
}

}  // namespace terrain::client
