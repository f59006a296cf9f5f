// BuildMesh: tables of hand-built meshes, repairs counted, every invalid input named.
#include "terrain/mesh_builder.h"

#include <gtest/gtest.h>

#include <cmath>

#include "terrain/topology.h"
#include "test_meshes.h"

namespace terrain {
namespace {

using testing::GridInput;

MeshInput Square() {
    // 3---2
    // | / |
    // 0---1
    MeshInput in;
    in.points = {{0, 0, 1}, {10, 0, 2}, {10, 10, 3}, {0, 10, 4}};
    in.triangles = {{0, 1, 2}, {0, 2, 3}};
    return in;
}

TEST(BuildMesh, TwoTrianglesShareOneEdge) {
    const BuildResult r = BuildMesh(Square(), {.reorder = false});
    ASSERT_TRUE(r.ok()) << r.message;
    const TriangleMesh& m = r.mesh;
    EXPECT_EQ(m.triangle_count(), 2u);
    EXPECT_EQ(m.vertex_count(), 4u);
    EXPECT_EQ(r.report.border_edges, 4u);
    EXPECT_EQ(r.report.components, 1u);
    // Triangle 0 = (0, 1, 2): edge 2 (v2 -> v0) is the diagonal, shared with triangle 1.
    EXPECT_EQ(m.neighbors(0)[0], kNoTriangle);
    EXPECT_EQ(m.neighbors(0)[1], kNoTriangle);
    EXPECT_EQ(m.neighbors(0)[2], 1u);
    EXPECT_EQ(m.neighbors(1)[0], 0u);
    EXPECT_EQ(m.EdgeTowards(1, 0), 0);
    EXPECT_EQ(m.EdgeTowards(0, 1), 2);
    EXPECT_DOUBLE_EQ(m.mean_edge_length(), (4 * 10 + 2 * std::sqrt(200.0)) / 6);
    EXPECT_DOUBLE_EQ(m.bounds().max_x, 10);
}

TEST(BuildMesh, TurnsClockwiseTrianglesAndCountsThem) {
    MeshInput in = Square();
    in.triangles = {{0, 2, 1}, {0, 3, 2}};  // both clockwise
    const BuildResult r = BuildMesh(in);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_EQ(r.report.flipped_orientation, 2u);
    EXPECT_EQ(r.report.border_edges, 4u);
    for (TriangleId t = 0; t < r.mesh.triangle_count(); ++t)
        EXPECT_GT(DoubleArea(r.mesh.corner(t, 0), r.mesh.corner(t, 1), r.mesh.corner(t, 2)), 0);
}

TEST(BuildMesh, RemovesDegenerateTrianglesAndCountsThem) {
    MeshInput in = Square();
    in.points.push_back({5, 5, 2});     // on the diagonal
    in.triangles.push_back({0, 2, 4});  // collinear
    in.triangles.push_back({1, 1, 3});  // repeated point
    const BuildResult r = BuildMesh(in);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_EQ(r.report.removed_degenerate, 2u);
    EXPECT_EQ(r.report.unused_points, 1u);
    EXPECT_EQ(r.mesh.triangle_count(), 2u);
}

TEST(BuildMesh, MergesDuplicatePointsAndCountsThem) {
    MeshInput in = Square();
    in.points.push_back({10, 10, 3});  // a copy of point 2
    in.triangles[1] = {0, 4, 3};
    const BuildResult r = BuildMesh(in);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_EQ(r.report.merged_duplicate_points, 1u);
    EXPECT_EQ(r.mesh.vertex_count(), 4u);
    EXPECT_EQ(r.report.border_edges, 4u);  // the copy joined the two triangles
}

TEST(BuildMesh, RejectsTwoHeightsAtOnePosition) {
    MeshInput in = Square();
    in.points.push_back({10, 10, 99});
    in.triangles[1] = {0, 4, 3};
    const BuildResult r = BuildMesh(in);
    EXPECT_EQ(r.error, BuildError::kConflictingHeights);
    EXPECT_NE(r.message.find("heights 3"), std::string::npos) << r.message;
}

TEST(BuildMesh, RejectsAnEdgeSharedByThreeTriangles) {
    MeshInput in = Square();
    in.points.push_back({20, 5, 0});
    in.points.push_back({5, -10, 0});
    in.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 2, 4}};  // three triangles on edge 0-2
    const BuildResult r = BuildMesh(in);
    EXPECT_EQ(r.error, BuildError::kNonManifoldEdge) << r.message;
    EXPECT_NE(r.message.find("shared by 3 triangles"), std::string::npos) << r.message;
}

TEST(BuildMesh, RejectsTrianglesFoldedOverASharedEdge) {
    MeshInput in = Square();
    in.points.push_back({8, 2, 0});
    in.triangles = {{0, 1, 2}, {0, 4, 2}};  // both right of the diagonal 0-2
    const BuildResult r = BuildMesh(in);
    EXPECT_EQ(r.error, BuildError::kOverlap) << r.message;
}

TEST(BuildMesh, RejectsAFanThatWindsTwice) {
    // Five triangles around the origin, each spanning 144 degrees: a closed, manifold fan
    // that covers the plane around the centre twice.
    MeshInput in;
    in.points.push_back({0, 0, 0});
    for (int i = 0; i < 5; ++i) {
        const double a = i * 144.0 * M_PI / 180;
        in.points.push_back({10 * std::cos(a), 10 * std::sin(a), 1});
    }
    for (uint32_t i = 0; i < 5; ++i) in.triangles.push_back({0, 1 + i, 1 + (i + 1) % 5});
    const BuildResult r = BuildMesh(in);
    EXPECT_EQ(r.error, BuildError::kOverlap) << r.message;
    EXPECT_NE(r.message.find("2 times"), std::string::npos) << r.message;
}

TEST(BuildMesh, RejectsPiecesWhoseBordersCross) {
    MeshInput in;
    in.points = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {2, 2, 0}, {12, 2, 0}, {2, 12, 0}};
    in.triangles = {{0, 1, 2}, {3, 4, 5}};
    const BuildResult r = BuildMesh(in);
    EXPECT_EQ(r.error, BuildError::kOverlap) << r.message;
    EXPECT_NE(r.message.find("crosses itself"), std::string::npos) << r.message;
}

TEST(BuildMesh, RejectsAPieceLyingInsideAnother) {
    MeshInput in;
    in.points = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {1, 1, 0}, {3, 1, 0}, {1, 3, 0}};
    in.triangles = {{0, 1, 2}, {3, 4, 5}};
    const BuildResult r = BuildMesh(in);
    EXPECT_EQ(r.error, BuildError::kOverlap) << r.message;
    EXPECT_NE(r.message.find("over each other"), std::string::npos) << r.message;
}

TEST(BuildMesh, AcceptsSeparatePiecesAndPiecesTouchingAtAPoint) {
    MeshInput in;
    in.points = {{0, 0, 0},   {10, 0, 0},  {0, 10, 0},  {10, 10, 0}, {20, 10, 0},
                 {10, 20, 0}, {50, 50, 0}, {60, 50, 0}, {50, 60, 0}};
    in.triangles = {{0, 1, 2}, {1, 3, 2}, {3, 4, 5}, {6, 7, 8}};
    const BuildResult r = BuildMesh(in);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_EQ(r.report.components, 3u);
}

TEST(BuildMesh, NamesEveryOtherFault) {
    MeshInput empty;
    EXPECT_EQ(BuildMesh(empty).error, BuildError::kEmptyInput);

    MeshInput nan = Square();
    nan.points[1].z = NAN;
    const BuildResult r1 = BuildMesh(nan);
    EXPECT_EQ(r1.error, BuildError::kNonFinitePoint);
    EXPECT_NE(r1.message.find("point 1"), std::string::npos) << r1.message;

    MeshInput inf = Square();
    inf.points[2].x = INFINITY;
    EXPECT_EQ(BuildMesh(inf).error, BuildError::kNonFinitePoint);

    MeshInput range = Square();
    range.triangles[0][2] = 7;
    const BuildResult r2 = BuildMesh(range);
    EXPECT_EQ(r2.error, BuildError::kIndexOutOfRange);
    EXPECT_NE(r2.message.find("names point 7 of 4"), std::string::npos) << r2.message;

    MeshInput attrs = Square();
    attrs.attributes.resize(3);
    EXPECT_EQ(BuildMesh(attrs).error, BuildError::kBadAttributes);

    MeshInput flat = Square();
    flat.triangles = {{0, 0, 1}};
    EXPECT_EQ(BuildMesh(flat).error, BuildError::kEmptyInput);
}

TEST(BuildMesh, KeepsAttributesWithTheirTrianglesThroughReordering) {
    MeshInput in = GridInput(12, 9, 5, 0, 0, [](double x, double y) { return x + y; });
    in.attributes.resize(in.triangles.size());
    for (size_t i = 0; i < in.triangles.size(); ++i)
        in.attributes[i] = TriangleAttributes::Make(i % 7 == 0, static_cast<uint8_t>(i % 100));
    const BuildResult r = BuildMesh(in);
    ASSERT_TRUE(r.ok()) << r.message;
    ASSERT_EQ(r.report.input_triangle.size(), in.triangles.size());
    for (TriangleId t = 0; t < r.mesh.triangle_count(); ++t) {
        const uint32_t i = r.report.input_triangle[t];
        EXPECT_EQ(r.mesh.attributes(t).bits, in.attributes[i].bits);
        // Same corners (as positions), in some rotation or mirrored by a winding flip.
        double sx = 0, sx_in = 0;
        for (int k = 0; k < 3; ++k) {
            sx += r.mesh.frame().ToWorld(r.mesh.corner(t, k).x, 0).x;
            sx_in += in.points[in.triangles[i][static_cast<size_t>(k)]].x;
        }
        EXPECT_NEAR(sx, sx_in, 1e-6);
    }
    EXPECT_TRUE(r.mesh.has_blocked());
}

TEST(BuildMesh, ReachesEveryTriangleAroundAVertexByTurning) {
    const BuildResult r = BuildMesh(GridInput(4, 4, 1, 0, 0, [](double, double) { return 0.0; }));
    ASSERT_TRUE(r.ok());
    const TriangleMesh& m = r.mesh;
    for (TriangleId t = 0; t < m.triangle_count(); ++t) {
        for (int k = 0; k < 3; ++k) {
            const uint32_t v = m.triangle(t)[static_cast<size_t>(k)];
            size_t expected = 0;
            for (TriangleId u = 0; u < m.triangle_count(); ++u) expected += CornerOf(m, u, v) >= 0;
            size_t seen = 0;
            ForEachAroundVertex(m, t, k, [&](TriangleId u, int j) {
                EXPECT_EQ(m.triangle(u)[static_cast<size_t>(j)], v);
                ++seen;
            });
            EXPECT_EQ(seen, expected);
        }
    }
}

}  // namespace
// Found by fuzzing (a GeoTIFF with pixels of denormal size): a footprint far narrower than any
// lattice quantum must merge its points, not overflow the snapping arithmetic (1 / quantum).
TEST(BuildMesh, AFootprintOfDenormalWidthMergesItsPointsWithoutOverflow) {
    MeshInput tiny = Square();
    for (Vec3& p : tiny.points) {
        p.x *= 1e-310;
        p.y *= 1e-310;
    }
    const BuildResult r = BuildMesh(tiny);
    // Every point merges into one plan position (the UBSan build of this test caught the
    // overflow before): a clear refusal, the heights conflicting there.
    EXPECT_FALSE(r.ok());
    EXPECT_NE(r.message.find("share the plan position"), std::string::npos) << r.message;
}

}  // namespace terrain
