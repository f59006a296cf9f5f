// The neighbour tables against a naive quadratic construction, and the mesh invariants.
#include <gtest/gtest.h>

#include "terrain/mesh_builder.h"
#include "test_meshes.h"

namespace terrain {
namespace {

void ExpectTablesMatchNaive(const TriangleMesh& m) {
    int64_t area2 = 0;
    for (TriangleId t = 0; t < m.triangle_count(); ++t) {
        const LatticePoint a = m.corner(t, 0), b = m.corner(t, 1), c = m.corner(t, 2);
        EXPECT_GT(DoubleArea(a, b, c), 0) << "triangle " << t << " is not counter-clockwise";
        area2 += DoubleArea(a, b, c);
        for (int k = 0; k < 3; ++k) {
            const uint32_t va = m.triangle(t)[static_cast<size_t>(k)];
            const uint32_t vb = m.triangle(t)[static_cast<size_t>((k + 1) % 3)];
            TriangleId naive = kNoTriangle;
            for (TriangleId u = 0; u < m.triangle_count(); ++u) {
                if (u == t) continue;
                for (int j = 0; j < 3; ++j)
                    if (m.triangle(u)[static_cast<size_t>(j)] == vb &&
                        m.triangle(u)[static_cast<size_t>((j + 1) % 3)] == va)
                        naive = u;
            }
            const TriangleId n = m.neighbors(t)[static_cast<size_t>(k)];
            ASSERT_EQ(n, naive) << "triangle " << t << " edge " << k;
            if (n != kNoTriangle) {
                const int back = m.EdgeTowards(n, t);
                ASSERT_GE(back, 0);
                // Symmetric: n lists t across the same edge, reversed.
                EXPECT_EQ(m.triangle(n)[static_cast<size_t>(back)], vb);
                EXPECT_EQ(m.triangle(n)[static_cast<size_t>((back + 1) % 3)], va);
            }
        }
    }
    EXPECT_GT(area2, 0);
}

TEST(NeighborTables, MatchNaiveConstructionOnRegularGrids) {
    const TriangleMesh m = testing::MustBuild(
        testing::GridInput(9, 7, 3, 100, 200, [](double x, double y) { return x * y; }));
    ExpectTablesMatchNaive(m);
}

TEST(NeighborTables, MatchNaiveConstructionOnIrregularMeshes) {
    for (uint64_t seed = 1; seed <= 5; ++seed) {
        const TriangleMesh m =
            testing::MustBuild(testing::IrregularInput(8, 8, 10, 0, 0, 0.35, seed));
        ExpectTablesMatchNaive(m);
    }
}

TEST(NeighborTables, MatchNaiveConstructionWithHoles) {
    for (uint64_t seed = 1; seed <= 5; ++seed) {
        MeshInput in = testing::IrregularInput(10, 8, 10, 0, 0, 0.3, seed);
        testing::PunchHoles(in, 0.2, seed);
        const TriangleMesh m = testing::MustBuild(in);
        ExpectTablesMatchNaive(m);
    }
}

TEST(NeighborTables, AreaOfARegularGridIsItsExtent) {
    const TriangleMesh m = testing::MustBuild(testing::GridInput(
        16, 16, 1, 0, 0, [](double, double) { return 0.0; }, 3));
    int64_t area2 = 0;
    for (TriangleId t = 0; t < m.triangle_count(); ++t)
        area2 += DoubleArea(m.corner(t, 0), m.corner(t, 1), m.corner(t, 2));
    const double q = m.frame().quantum;
    EXPECT_DOUBLE_EQ(double(area2) * q * q / 2, 256.0);
}

}  // namespace
}  // namespace terrain
