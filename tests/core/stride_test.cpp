// Slope-adaptive stepping.
#include "terrain/stride.h"

#include <gtest/gtest.h>

#include <cmath>

#include "terrain/core_locators.h"
#include "test_meshes.h"

namespace terrain {
namespace {

TEST(Stride, ShortensWithTheCosineOfTheSlopeDownToAFloor) {
    const StrideOptions o{.base_stride = 2, .min_fraction = 0.25};
    EXPECT_DOUBLE_EQ(SlopeAdaptiveStride(0, o), 2);
    EXPECT_DOUBLE_EQ(SlopeAdaptiveStride(M_PI / 3, o), 1);  // cos 60 deg = 0.5
    EXPECT_DOUBLE_EQ(SlopeAdaptiveStride(1.5, o), 0.5);     // floor
}

TEST(Stride, SamplesSteepGroundMoreOften) {
    // Flat for x < 50, a 60-degree slope beyond.
    auto h = [](double x, double) { return x < 50 ? 0.0 : (x - 50) * std::sqrt(3.0); };
    const Terrain terrain =
        Terrain::Make(testing::MustBuild(testing::GridInput(100, 4, 1, 0, 0, h)));
    NasLocator nas(terrain);
    const StrideOptions o{.base_stride = 2, .min_fraction = 0.1};
    const auto flat = AdaptiveSamples(nas, {{1, 2}, {41, 2}}, o);
    const auto steep = AdaptiveSamples(nas, {{55, 2}, {95, 2}}, o);
    EXPECT_EQ(flat.size(), 21u);  // 40 / 2 + the end
    // 40 / 1 + the end, give or take the last one: the slope comes from float heights.
    EXPECT_NEAR(double(steep.size()), 41, 1);
    EXPECT_DOUBLE_EQ(steep.back().x, 95);
    for (size_t i = 1; i < steep.size(); ++i) EXPECT_LE(steep[i].x - steep[i - 1].x, 1 + 1e-5);
    EXPECT_TRUE(AdaptiveSamples(nas, {}, o).empty());
    EXPECT_TRUE(AdaptiveSamples(nas, {{1, 1}, {2, 2}}, {.base_stride = 0}).empty());
}

}  // namespace
}  // namespace terrain
