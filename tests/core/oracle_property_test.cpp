// Property tests: every locator against the brute-force oracle on many random walks, at step
// lengths from 0.05 to 100 mean edge lengths, on regular grids, irregular meshes, meshes with
// holes and blocked areas, far-from-origin coordinates and real DEMs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "gdal_grid.h"
#include "terrain/core_locators.h"
#include "terrain/grid_locator.h"
#include "terrain/height_grid.h"
#include "terrain/predicates.h"
#include "test_meshes.h"

namespace terrain {
namespace {

using testing::CompareWithOracle;

constexpr double kStepRatios[] = {0.05, 0.1, 0.25, 1, 4, 16, 100};

// Walks of `walkers` x `steps` queries per step ratio, plus the special points, for every core
// locator except brute (the oracle itself, checked once on the special points).
void CheckAllLocators(const Terrain& terrain, const std::string& label, int walkers, int steps,
                      uint64_t seed) {
    const TriangleMesh& mesh = terrain.mesh;
    std::mt19937_64 rng(seed);
    for (const std::string& name : CoreLocatorNames()) {
        const auto locator = MakeCoreLocator(name, terrain);
        int mismatches = 0;
        if (name != "brute") {
            for (double ratio : kStepRatios) {
                for (int w = 0; w < walkers; ++w) {
                    const auto walk = testing::RandomWaypointWalk(
                        mesh.bounds(), ratio * mesh.mean_edge_length(), size_t(steps), rng);
                    mismatches +=
                        CompareWithOracle(*locator, walk, label + " R=" + std::to_string(ratio));
                }
            }
        }
        mismatches += CompareWithOracle(*locator, testing::SpecialPoints(mesh, 600, rng),
                                        label + " special points");
        EXPECT_EQ(mismatches, 0) << label << " " << name;
    }
    // nas walking every path, however long (the default sends long jumps to the index).
    NasLocator jumper(terrain, {.index_jump_edges = 0});
    for (double ratio : kStepRatios) {
        const auto walk = testing::RandomWaypointWalk(
            mesh.bounds(), ratio * mesh.mean_edge_length(), size_t(steps), rng);
        EXPECT_EQ(CompareWithOracle(jumper, walk, label + " walking R=" + std::to_string(ratio)),
                  0);
    }
}

class OracleProperty : public ::testing::TestWithParam<testing::MeshCase> {};

TEST_P(OracleProperty, EveryLocatorAgreesWithBruteForce) {
    const testing::MeshCase& c = GetParam();
    const Terrain terrain = Terrain::Make(testing::MustBuild(c.make()));
    CheckAllLocators(terrain, c.name, 8, 200, 42);
}

INSTANTIATE_TEST_SUITE_P(Meshes, OracleProperty, ::testing::ValuesIn(testing::OracleMeshCases()),
                         [](const auto& param_info) { return param_info.param.name; });

// The walk enters exactly the triangles whose inside the segment passes through, one test each.
TEST(WalkProperty, VisitsExactlyTheTrianglesTheSegmentCrosses) {
    const Terrain terrain =
        Terrain::Make(testing::MustBuild(testing::IrregularInput(30, 30, 10, 0, 0, 0.25, 31)));
    const TriangleMesh& mesh = terrain.mesh;
    NasLocator nas(terrain, {.index_jump_edges = 0});
    std::mt19937_64 rng(5);
    for (double ratio : kStepRatios) {
        const auto walk =
            testing::RandomWaypointWalk(mesh.bounds(), ratio * mesh.mean_edge_length(), 150, rng);
        Session session;
        for (const Vec2 p : walk) {
            const Session before = session;
            const LocateResult r = nas.Follow(session, p);
            ASSERT_EQ(r.status, LocateStatus::kOk);
            if (before.triangle == kNoTriangle) continue;
            const LatticePoint s = before.lattice, q = mesh.frame().Snap(p);
            // Brute force: triangles with an edge the segment crosses properly, or holding an end.
            uint32_t crossed = 0;
            for (TriangleId t = 0; t < mesh.triangle_count(); ++t) {
                bool meets = mesh.Contains(t, s) || mesh.Contains(t, q);
                for (int k = 0; k < 3 && !meets; ++k) {
                    const LatticePoint a = mesh.corner(t, k), b = mesh.corner(t, (k + 1) % 3);
                    meets = Orient(s, q, a) * Orient(s, q, b) < 0 &&
                            Orient(a, b, s) * Orient(a, b, q) < 0;
                }
                crossed += meets;
            }
            EXPECT_EQ(r.cost.walk_triangles + 1, crossed) << "R=" << ratio;
            EXPECT_EQ(r.cost.triangle_tests, r.cost.walk_triangles + 1);
        }
    }
}

// FollowBatch answers exactly as Follow does, entity by entity.
void ExpectBatchEqualsFollow(const Locator* locator, const std::string& label) {
    const TriangleMesh& mesh = locator->terrain().mesh;
    const std::string name(locator->name());
    constexpr size_t kWalkers = 150;  // more than one of the batch's chunks
    {
        for (double ratio : kStepRatios) {
            std::mt19937_64 rng(77);
            std::vector<std::vector<Vec2>> walks;
            for (size_t w = 0; w < kWalkers; ++w)
                walks.push_back(testing::RandomWaypointWalk(
                    mesh.bounds(), ratio * mesh.mean_edge_length(), 40, rng));
            walks[3][5] = {NAN, 1};                        // invalid
            walks[4][6] = {mesh.bounds().max_x + 1e3, 0};  // outside
            std::vector<Session> one(kWalkers), many(kWalkers);
            std::vector<Session*> pointers;
            for (Session& s : many) pointers.push_back(&s);
            // Reused from step to step, as the server reuses its answers.
            std::vector<LocateResult> batch(kWalkers);
            for (size_t step = 0; step < 40; ++step) {
                std::vector<Vec2> points;
                for (size_t w = 0; w < kWalkers; ++w) points.push_back(walks[w][step]);
                locator->FollowBatch(pointers, points, batch);
                for (size_t w = 0; w < kWalkers; ++w) {
                    const LocateResult a = locator->Follow(one[w], points[w]);
                    const LocateResult& b = batch[w];
                    const auto where = label + " " + name + " R=" + std::to_string(ratio);
                    ASSERT_EQ(a.status, b.status) << where;
                    ASSERT_EQ(a.triangle, b.triangle) << where;
                    ASSERT_TRUE(a.height == b.height ||
                                (std::isnan(a.height) && std::isnan(b.height)))
                        << where;
                    ASSERT_EQ(a.cost.triangle_tests, b.cost.triangle_tests) << where;
                    ASSERT_EQ(a.cost.walk_triangles, b.cost.walk_triangles) << where;
                    ASSERT_EQ(a.cost.turn_tests, b.cost.turn_tests) << where;
                    ASSERT_EQ(a.cost.node_tests, b.cost.node_tests) << where;
                    ASSERT_EQ(a.cost.zone, b.cost.zone) << where;
                    ASSERT_EQ(one[w].triangle, many[w].triangle) << where;
                    ASSERT_EQ(one[w].lattice, many[w].lattice) << where;
                }
            }
        }
    }
}

TEST(FollowBatch, AnswersExactlyAsFollow) {
    for (const char* mesh : {"irregular", "irregular_holes", "grid_blocked"}) {
        const Terrain terrain =
            Terrain::Make(testing::MustBuild(testing::OracleMeshCase(mesh).make()));
        for (const std::string& name : CoreLocatorNames()) {
            if (name != "brute")
                ExpectBatchEqualsFollow(MakeCoreLocator(name, terrain).get(), mesh);
        }
        // nas's batch of three passes runs on large meshes only: here on a small one too.
        const NasLocator passes(terrain, {.batch_prefetch_above_bytes = 0});
        ExpectBatchEqualsFollow(&passes, std::string(mesh) + ", three passes");
    }
}

TEST(FollowBatch, GridLayoutAnswersExactlyAsFollow) {
    // A raster with voids, in both layouts; nas-grid with and without its prefetching pass.
    HeightGrid grid{60, 50, 500000, 4000500, 10, -10, {}};
    std::mt19937_64 rng(3);
    for (uint32_t r = 0; r < grid.rows; ++r)
        for (uint32_t c = 0; c < grid.columns; ++c)
            grid.heights.push_back(
                rng() % 20 == 0 ? NAN
                                : float(testing::Hills(500000 + c * 10.0, 4000500 - r * 10.0)));
    Terrain terrain = Terrain::Make(testing::MustBuild(TriangulateGrid(grid)));
    terrain.grid = std::make_shared<const GridSurface>(GridSurface::Build(grid));
    ExpectBatchEqualsFollow(MakeCoreLocator("nas", terrain).get(), "voids");
    const NasGridLocator prefetching(terrain, {.prefetch_above_bytes = 0});
    const NasGridLocator plain(terrain, {.prefetch_above_bytes = -1});
    ExpectBatchEqualsFollow(&prefetching, "voids, prefetching");
    ExpectBatchEqualsFollow(&plain, "voids");
}

TEST(OracleRealDem, WhiteboxVermontUtm) {
    // 237 x 188 samples at 90 m, EPSG:26918: 88,264 triangles.
    const HeightGrid grid = testing::ReadWithGdal(testing::SharedTerrain("dem/whiteboxR_DEM.tif"));
    ASSERT_EQ(grid.columns, 237u);
    const Terrain terrain = Terrain::Make(testing::MustBuild(TriangulateGrid(grid)));
    EXPECT_EQ(terrain.mesh.triangle_count(), 236u * 187u * 2u);
    CheckAllLocators(terrain, "whitebox", 1, 60, 7);
}

TEST(OracleRealDem, KauaiSrtmWithVoids) {
    // A window of N22W160.hgt around real SRTM voids (nodata): holes in the mesh. Degrees.
    const std::string path = testing::SharedTerrain("dem/N22W160.hgt");
    const HeightGrid whole = testing::ReadWithGdal(path);
    size_t first_void = 0;
    while (first_void < whole.heights.size() && !std::isnan(whole.heights[first_void]))
        ++first_void;
    ASSERT_LT(first_void, whole.heights.size());
    const int col = std::clamp(int(first_void % whole.columns) - 55, 0, int(whole.columns) - 110);
    const int row = std::clamp(int(first_void / whole.columns) - 55, 0, int(whole.rows) - 110);
    const HeightGrid grid = testing::ReadWithGdal(path, col, row, 110, 110);
    size_t voids = 0;
    for (float h : grid.heights) voids += std::isnan(h);
    ASSERT_GT(voids, 0u) << "the window should hold SRTM voids";
    MeshInput input = TriangulateGrid(grid);
    const BuildResult built = BuildMesh(input);
    ASSERT_TRUE(built.ok()) << built.message;
    EXPECT_GT(built.report.border_edges, 4u * 109u);  // the voids add border
    const Terrain terrain = Terrain::Make(TriangleMesh(built.mesh));
    CheckAllLocators(terrain, "kauai", 2, 80, 8);
}

TEST(OracleRealDem, GridPointsGetTheRastersOwnValues) {
    const HeightGrid grid = testing::ReadWithGdal(
        testing::SharedTerrain("dem/topotoolbox_srtm_bigtujunga30m_utm11.tif"), 300, 200, 150, 120);
    const Terrain terrain = Terrain::Make(testing::MustBuild(TriangulateGrid(grid)));
    NasLocator nas(terrain);
    Session session;
    for (uint32_t r = 0; r < grid.rows; ++r) {
        for (uint32_t c = 0; c < grid.columns; ++c) {
            const uint32_t cc = r % 2 ? grid.columns - 1 - c : c;  // a serpentine walk
            const Vec2 p{grid.x0 + cc * grid.dx, grid.y0 + r * grid.dy};
            const LocateResult res = nas.Follow(session, p);
            ASSERT_EQ(res.status, LocateStatus::kOk) << cc << " " << r;
            ASSERT_EQ(res.height, double(grid.at(cc, r))) << "sample " << cc << ", " << r;
        }
    }
}

}  // namespace
}  // namespace terrain
