// terrain::tools: the random-waypoint walk and the synthetic terrains every benchmark, load test
// and property test is built on.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "terrain/mesh_builder.h"
#include "terrain/tools/random_waypoint.h"
#include "terrain/tools/synthetic_terrain.h"

namespace terrain {
namespace {

TEST(RandomWaypointWalkerTest, StepsAtMostTheStepAndStaysInTheBox) {
    const Bounds box{1000, 2000, 1100, 2050};
    tools::RandomWaypointWalker walker(box, 9);
    Vec2 was = walker.position();
    bool moved_full_steps = false, reached_a_target = false;
    for (int i = 0; i < 100'000; ++i) {
        const Vec2 at = walker.Step(0.7);
        EXPECT_EQ(at.x, walker.position().x);
        const double moved = std::hypot(at.x - was.x, at.y - was.y);
        EXPECT_LE(moved, 0.7 + 1e-9);
        moved_full_steps = moved_full_steps || std::abs(moved - 0.7) < 1e-9;
        reached_a_target = reached_a_target || moved < 0.7 - 1e-9;
        was = at;
        ASSERT_TRUE(at.x >= box.min_x && at.x <= box.max_x && at.y >= box.min_y &&
                    at.y <= box.max_y);
    }
    EXPECT_TRUE(moved_full_steps);
    EXPECT_TRUE(reached_a_target);
    // Same seed, same walk; another seed, another.
    tools::RandomWaypointWalker again(box, 9), other(box, 10);
    EXPECT_EQ(again.position().x, tools::RandomWaypointWalker(box, 9).position().x);
    EXPECT_NE(again.position().x, other.position().x);
}

TEST(RandomWaypointWalkerTest, ABatchWalkInterleavesItsWalkersFromTheirStarts) {
    const Bounds box{0, 0, 100, 100};
    const tools::Walk walk = tools::RandomWaypoints(box, 2.0, 4, 40, 7);
    ASSERT_EQ(walk.starts.size(), 4U);
    ASSERT_EQ(walk.queries.size(), 40U);
    std::vector<tools::RandomWaypointWalker> walkers = tools::RandomWaypointWalkers(box, 4, 7);
    for (size_t w = 0; w < 4; ++w) EXPECT_EQ(walk.starts[w].x, walkers[w].position().x);
    for (size_t i = 0; i < walk.queries.size(); ++i) {
        const Vec2 expected = walkers[i % 4].Step(2.0);
        EXPECT_EQ(walk.queries[i].x, expected.x) << i;
        EXPECT_EQ(walk.queries[i].y, expected.y) << i;
    }
    // Walkers of one seed are not copies of each other.
    EXPECT_NE(walk.starts[0].x, walk.starts[1].x);
}

TEST(GridShapeTest, HoldsTheCountExactlyWhereItFactorsAndStaysNearFourThirds) {
    uint32_t nx = 0, ny = 0;
    tools::GridShape(972, nx, ny);  // the paper's smallest terrain: 2 x 27 x 18
    EXPECT_EQ(2 * nx * ny, 972U);
    EXPECT_EQ(nx, 27U);
    EXPECT_EQ(ny, 18U);
    for (const uint64_t triangles : {13'346ULL, 1'000'000ULL, 16'000'000ULL}) {
        tools::GridShape(triangles, nx, ny);
        EXPECT_NEAR(2.0 * nx * ny, double(triangles), 0.001 * double(triangles)) << triangles;
        EXPECT_GE(double(nx) / ny, 1.0) << triangles;
        EXPECT_LE(double(nx) / ny, 3.0) << triangles;
    }
}

TEST(GridMeshTest, RegularAndJitteredGridsBuildWithTheirHeights) {
    auto height = [](double x, double y) { return 0.5 * x - 0.25 * y; };
    const MeshInput regular = tools::GridMesh(4, 3, 10, {100, 200}, height);
    ASSERT_EQ(regular.points.size(), 20U);
    ASSERT_EQ(regular.triangles.size(), 24U);
    EXPECT_EQ(regular.points[6].x, 110);  // row 1, column 1
    EXPECT_EQ(regular.points[6].y, 210);
    EXPECT_EQ(regular.points[6].z, height(110, 210));
    // Without a seed every cell is split on the same diagonal; with one, on both kinds.
    const MeshInput mixed = tools::GridMesh(4, 3, 10, {100, 200}, height, 5);
    size_t other_diagonal = 0;
    for (size_t t = 0; t < mixed.triangles.size(); t += 2) {
        other_diagonal += mixed.triangles[t] != regular.triangles[t];
    }
    EXPECT_GT(other_diagonal, 0U);
    EXPECT_LT(other_diagonal, 12U);

    const MeshInput jittered = tools::JitteredGridMesh(4, 3, 10, {100, 200}, 0.25, height, 5);
    EXPECT_EQ(jittered.triangles, mixed.triangles);
    for (size_t i = 0; i < jittered.points.size(); ++i) {
        const Vec3& p = jittered.points[i];
        const Vec3& q = regular.points[i];
        EXPECT_LE(std::abs(p.x - q.x), 2.5);
        EXPECT_LE(std::abs(p.y - q.y), 2.5);
        EXPECT_EQ(p.z, height(p.x, p.y));
        const bool border = i % 5 == 0 || i % 5 == 4 || i < 5 || i >= 15;
        if (border) {
            EXPECT_TRUE(p.x == q.x && p.y == q.y) << i;  // the footprint stays
        }
    }
    EXPECT_NE(jittered.points[6].x, regular.points[6].x);
    for (const MeshInput* input : {&regular, &mixed, &jittered}) {
        const BuildResult built = BuildMesh(*input);
        ASSERT_TRUE(built.ok()) << built.message;
        EXPECT_EQ(built.mesh.triangle_count(), 24U);
    }
}

}  // namespace
}  // namespace terrain
