// Heights, normals and slopes, exact where they must be, at real coordinate magnitudes.
#include "terrain/surface.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "terrain/core_locators.h"
#include "test_meshes.h"

namespace terrain {
namespace {

TEST(Surface, ASessionsCopyOfItsTriangleGivesTheMeshsNormalBitForBit) {
    // At large eastings, where a different rounding would show: the normal from the session's
    // corners (what tf-server answers from) is SurfaceNormal's, double for double.
    const MeshInput in = testing::IrregularInput(30, 30, 36, 21530214, 6782504, 0.35, 4);
    const Terrain terrain = Terrain::Make(testing::MustBuild(in));
    NasLocator nas(terrain);
    std::mt19937_64 rng(8);
    Session s;
    int checked = 0;
    for (const Vec2 p : testing::RandomWaypointWalk(terrain.mesh.bounds(), 9, 3000, rng)) {
        const LocateResult r = nas.Follow(s, p);
        if (r.status != LocateStatus::kOk) continue;
        ASSERT_EQ(s.triangle, r.triangle);
        const Vec3 from_session = PlaneNormal(s.corner, s.z, terrain.mesh.frame().quantum);
        const Vec3 from_mesh = SurfaceNormal(terrain.mesh, r.triangle);
        ASSERT_EQ(from_session.x, from_mesh.x);
        ASSERT_EQ(from_session.y, from_mesh.y);
        ASSERT_EQ(from_session.z, from_mesh.z);
        ASSERT_EQ(SlopeOfNormal(from_session), SlopeRadians(terrain.mesh, r.triangle));
        ++checked;
    }
    EXPECT_GT(checked, 2900);
}

TEST(Surface, PlaneHeightsStayWithinAMicrometreAtLargeEastings) {
    // A tilted plane sampled by an irregular mesh at eastings over 2.1e7 m: every query's
    // height must match the plane itself, well under a millimetre.
    auto plane = [](double x, double y) {
        return 14.82 + 0.031 * (x - 21530214) - 0.017 * (y - 6782504);
    };
    MeshInput in = testing::IrregularInput(30, 30, 36, 21530214, 6782504, 0.35, 9);
    for (Vec3& p : in.points) p.z = plane(p.x, p.y);
    const Terrain terrain = Terrain::Make(testing::MustBuild(in));
    NasLocator nas(terrain);
    std::mt19937_64 rng(3);
    const auto walk = testing::RandomWaypointWalk(terrain.mesh.bounds(), 20, 2000, rng);
    Session s;
    double worst = 0;
    for (const Vec2 p : walk) {
        const LocateResult r = nas.Follow(s, p);
        ASSERT_EQ(r.status, LocateStatus::kOk);
        // The plane through float heights: float rounding of z (about 1e-6 m at 20 to 60 m)
        // dominates; the lattice (about 1 um here) adds less than 0.05 um of slope error.
        worst = std::max(worst, std::abs(r.height - plane(p.x, p.y)));
    }
    EXPECT_LT(worst, 1e-5);
    EXPECT_LE(terrain.mesh.frame().quantum, std::exp2(-19));
}

TEST(Surface, NormalAndSlopeOfAKnownPlane) {
    // z = 0.5 x: slope atan(0.5), normal (-0.5, 0, 1) / |.|
    MeshInput in = testing::GridInput(3, 3, 2, 100, 100, [](double x, double) { return 0.5 * x; });
    const TriangleMesh m = testing::MustBuild(in);
    for (TriangleId t = 0; t < m.triangle_count(); ++t) {
        const Vec3 n = SurfaceNormal(m, t);
        const double len = std::sqrt(1.25);
        EXPECT_NEAR(n.x, -0.5 / len, 1e-12);
        EXPECT_NEAR(n.y, 0, 1e-12);
        EXPECT_NEAR(n.z, 1 / len, 1e-12);
        EXPECT_NEAR(SlopeRadians(m, t), std::atan(0.5), 1e-12);
    }
}

TEST(Surface, HeightIsExactAtEveryVertexOfItsTriangles) {
    MeshInput in = testing::IrregularInput(10, 10, 7.3, 377000.123, 3807000.456, 0.3, 2);
    const TriangleMesh m = testing::MustBuild(in);
    for (TriangleId t = 0; t < m.triangle_count(); ++t)
        for (int k = 0; k < 3; ++k) {
            const MeshVertex& v = m.vertex(m.triangle(t)[static_cast<size_t>(k)]);
            EXPECT_EQ(HeightAt(m, t, m.frame().ToWorld(v.xy.x, v.xy.y)), double(v.z));
        }
    // And at the source positions of the points, which snap onto the vertices.
    const Terrain terrain = Terrain::Make(TriangleMesh(m));
    NasLocator nas(terrain);
    for (const Vec3& p : in.points)
        EXPECT_EQ(nas.Locate({p.x, p.y}).height, double(static_cast<float>(p.z)));
}

}  // namespace
}  // namespace terrain
