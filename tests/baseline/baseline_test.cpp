// The baselines behind terrain::Locator: QOTA and QOTA with locality against the brute-force
// oracle (exactly, as the core's locators), their cost records, Embree against the oracle with
// a stated float32 tolerance, the factory, and the memory each one takes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <ostream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "terrain/bullet_locators.h"
#include "terrain/cgal_locator.h"
#include "terrain/embree_locator.h"
#include "terrain/grid_cell_locator.h"
#include "terrain/grid_surface.h"
#include "terrain/height_grid.h"
#include "terrain/locators.h"
#include "terrain/predicates.h"
#include "terrain/qota_locators.h"
#include "terrain/surface.h"
#include "terrain/topology.h"
#include "test_meshes.h"

namespace terrain {
namespace {

using testing::CompareWithOracle;

constexpr double kStepRatios[] = {0.05, 0.25, 1, 4, 16, 100};  // step / mean edge length

using testing::MeshCase;
using testing::OracleMeshCase;

// ---------------------------------------------------------------------------------------------
// QOTA, QOTA with locality and CGAL's hinted locate: exact, like every core locator.

class ExactBaselineOracle : public ::testing::TestWithParam<MeshCase> {};

TEST_P(ExactBaselineOracle, AgreesWithBruteForceAtEveryStepLength) {
    const MeshCase& c = GetParam();
    const Terrain terrain = Terrain::Make(testing::MustBuild(c.make()));
    const TriangleMesh& mesh = terrain.mesh;
    std::mt19937_64 rng(42);
    for (const char* name : {"qota", "qota-local", "cgal"}) {
        const auto locator = MakeLocator(name, terrain);
        ASSERT_NE(locator, nullptr);
        int mismatches = 0;
        for (double ratio : kStepRatios) {
            for (int w = 0; w < 8; ++w) {
                const auto walk = testing::RandomWaypointWalk(
                    mesh.bounds(), ratio * mesh.mean_edge_length(), 200, rng);
                mismatches +=
                    CompareWithOracle(*locator, walk, c.name + " R=" + std::to_string(ratio));
            }
        }
        mismatches += CompareWithOracle(*locator, testing::SpecialPoints(mesh, 600, rng),
                                        c.name + " special points");
        EXPECT_EQ(mismatches, 0) << c.name << " " << name;
    }
}

INSTANTIATE_TEST_SUITE_P(Meshes, ExactBaselineOracle,
                         ::testing::ValuesIn(testing::OracleMeshCases()),
                         [](const auto& param_info) { return param_info.param.name; });

// A 3 x 3 grid of unit cells from (0, 0), kept in input order (cell (r, c) holds triangles
// 2(3r + c), below its diagonal, and 2(3r + c) + 1, above it), so every count can be worked out
// by hand. Its lattice: quantum 2^-28 m about the centre (1.5, 1.5), vertex x in
// [-1.5, 1.5] * 2^28, so the root square has side 2^30 from -1.5 * 2^28 and splits at
// -1.5 * 2^28 + 2^29, which is world x = y = 2. 18 triangles > 8: the root splits once; each
// quadrant meets the boxes of 2 x 2 cells (the cells at x in [1, 2] reach x = 2, which the upper
// quadrant holds), 8 triangles, and stays a leaf.
TriangleMesh HandGrid(bool drop_last) {
    MeshInput input = testing::GridInput(3, 3, 1, 0, 0, [](double, double) { return 0.0; });
    if (drop_last) input.triangles.pop_back();  // triangle 17: a hole in the top-right cell
    BuildResult built = BuildMesh(input, {.reorder = false});
    if (!built.ok()) throw std::runtime_error(built.message);
    return std::move(built.mesh);
}

TEST(QotaCost, HandBuiltGridHasExactCounts) {
    const Terrain terrain = Terrain::Make(HandGrid(false));
    const TriangleMesh& mesh = terrain.mesh;
    ASSERT_EQ(mesh.triangle_count(), 18u);
    // Input order kept: triangle 8 is cell (1, 1)'s lower one, (1, 1) (2, 1) (2, 2).
    ASSERT_EQ(mesh.frame().ToWorld(mesh.corner(8, 0).x, mesh.corner(8, 0).y).x, 1.0);
    ASSERT_EQ(mesh.frame().ToWorld(mesh.corner(8, 1).x, mesh.corner(8, 1).y).x, 2.0);

    QotaLocator qota(terrain);
    EXPECT_EQ(qota.tree().node_count(), 5u);
    EXPECT_EQ(qota.tree().leaf_count(), 4u);
    EXPECT_EQ(qota.tree().item_count(), 32u);
    EXPECT_EQ(qota.tree().depth(), 1u);

    // Leaves: [0 1 2 3 6 7 8 9] bottom left, [6 7 8 9 12 13 14 15] top left and
    // [8 9 10 11 14 15 16 17] top right; a query tests up to its triangle's position.
    struct Expect {
        Vec2 p;
        TriangleId triangle;
        uint32_t triangle_tests;
    };
    for (const Expect& e :
         {Expect{{0.7, 0.2}, 0, 1}, Expect{{0.2, 0.7}, 1, 2}, Expect{{1.7, 1.2}, 8, 7},
          Expect{{2.5, 2.6}, 17, 8}, Expect{{2.2, 2.9}, 17, 8}, Expect{{1.5, 2.4}, 14, 7}}) {
        const LocateResult r = qota.Locate(e.p);
        EXPECT_EQ(r.status, LocateStatus::kOk) << e.p.x << ", " << e.p.y;
        EXPECT_EQ(r.triangle, e.triangle) << e.p.x << ", " << e.p.y;
        EXPECT_EQ(r.cost.node_tests, 2u) << "the root and one leaf";
        EXPECT_EQ(r.cost.triangle_tests, e.triangle_tests) << e.p.x << ", " << e.p.y;
        EXPECT_EQ(r.cost.zone, Zone::kIndex);
    }

    // QOTA with locality: the first query as QOTA, then the last triangle, then the tree.
    QotaLocator local(terrain, {.locality = true});
    Session session;
    LocateResult r = local.Follow(session, {0.7, 0.2});
    EXPECT_EQ(r.triangle, 0u);
    EXPECT_EQ(r.cost.node_tests, 2u);
    EXPECT_EQ(r.cost.triangle_tests, 1u);
    EXPECT_EQ(r.cost.zone, Zone::kIndex);
    r = local.Follow(session, {0.8, 0.1});  // still triangle 0
    EXPECT_EQ(r.triangle, 0u);
    EXPECT_EQ(r.cost.node_tests, 0u);
    EXPECT_EQ(r.cost.triangle_tests, 1u);
    EXPECT_EQ(r.cost.zone, Zone::kLastTriangle);
    r = local.Follow(session, {1.7, 1.2});  // the last triangle, then 7 in the leaf
    EXPECT_EQ(r.triangle, 8u);
    EXPECT_EQ(r.cost.node_tests, 2u);
    EXPECT_EQ(r.cost.triangle_tests, 8u);
    EXPECT_EQ(r.cost.zone, Zone::kIndex);
}

TEST(QotaCost, HoleTestsTheWholeLeaf) {
    const Terrain terrain = Terrain::Make(HandGrid(true));
    QotaLocator qota(terrain);
    // 17 triangles still split the root; the top-right leaf lists 8 9 10 11 14 15 16, none of
    // which holds the point.
    const LocateResult r = qota.Locate({2.5, 2.6});
    EXPECT_EQ(r.status, LocateStatus::kOutside);
    EXPECT_EQ(r.cost.node_tests, 2u);
    EXPECT_EQ(r.cost.triangle_tests, 7u);
}

TEST(QotaCost, LocalityTestsFewerTrianglesOnSmallSteps) {
    const Terrain terrain =
        Terrain::Make(testing::MustBuild(testing::IrregularInput(60, 60, 10, 0, 0, 0.25, 17)));
    const TriangleMesh& mesh = terrain.mesh;
    std::mt19937_64 rng(3);
    const auto walk =
        testing::RandomWaypointWalk(mesh.bounds(), 0.05 * mesh.mean_edge_length(), 4000, rng);
    QotaLocator qota(terrain);
    QotaLocator local(terrain, {.locality = true});
    Session s1, s2;
    uint64_t qota_tests = 0, qota_nodes = 0, local_tests = 0, local_nodes = 0, last_hits = 0;
    for (const Vec2 p : walk) {
        const LocateResult a = qota.Follow(s1, p), b = local.Follow(s2, p);
        ASSERT_EQ(a.status, LocateStatus::kOk);
        ASSERT_EQ(b.triangle, a.triangle);
        EXPECT_GT(a.cost.node_tests, 0u);
        EXPECT_GT(a.cost.triangle_tests, 0u);
        EXPECT_EQ(a.cost.zone, Zone::kIndex);
        qota_tests += a.cost.triangle_tests;
        qota_nodes += a.cost.node_tests;
        local_tests += b.cost.triangle_tests;
        local_nodes += b.cost.node_tests;
        last_hits += b.cost.zone == Zone::kLastTriangle;
    }
    const double n = double(walk.size());
    std::printf(
        "qota: %.2f triangle tests, %.2f node tests per query; qota-local: %.2f, %.2f "
        "(%.1f%% in the last triangle); tree depth %u, %u nodes\n",
        double(qota_tests) / n, double(qota_nodes) / n, double(local_tests) / n,
        double(local_nodes) / n, 100.0 * double(last_hits) / n, qota.tree().depth(),
        qota.tree().node_count());
    EXPECT_LT(local_tests, qota_tests);
    EXPECT_LT(local_tests + local_nodes, qota_tests + qota_nodes);
    EXPECT_GT(last_hits, walk.size() / 2);
}

// ---------------------------------------------------------------------------------------------
// The ray casters (Embree, Bullet's heightfield and BVH mesh) against the oracle, with a
// tolerance for float32.
//
// They intersect float32 rays with float32 triangles, so they cannot apply the lattice's exact
// tie-break: exactly on a shared edge or vertex they may return the neighbouring triangle, and on
// (or a rounding error off) the footprint's border they may miss or hit. The coordinates are
// local metres of magnitude up to half the extent, so rounding moves them by about 2^-24 (6e-8)
// of the extent, and the intersection arithmetic adds a few such steps. The rule, with
// tol = 1e-5 * extent (over 100 times the rounding, still far below an edge length):
//   - exact: the caster's triangle E is one of the oracle's (AllContaining);
//   - tolerated: the oracle has T, the caster returns E != T sharing a vertex with T, q lies
//     within tol of E, and their planes agree at q within 1e-3 m;
//   - tolerated: the oracle has T, the caster misses, and q lies within tol of a border edge of
//     T;
//   - tolerated: the oracle has none, the caster returns E, and q lies within tol of E;
//   - anything else is a disagreement beyond tolerance.
// Distances are in local metres, from the lattice point q (what both answered for).

double SegmentDistance(double px, double py, double ax, double ay, double bx, double by) {
    const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
    const double s = len2 > 0 ? std::clamp(((px - ax) * dx + (py - ay) * dy) / len2, 0.0, 1.0) : 0;
    return std::hypot(px - (ax + s * dx), py - (ay + s * dy));
}

// Distance in local metres from q to the boundary of triangle t, or to those of its edges that
// are on the footprint's border (infinite if it has none).
double BoundaryDistance(const TriangleMesh& mesh, TriangleId t, LatticePoint q,
                        bool border_only = false) {
    const double u = mesh.frame().quantum;
    double d = INFINITY;
    for (int k = 0; k < 3; ++k) {
        if (border_only && mesh.neighbors(t)[static_cast<size_t>(k)] != kNoTriangle) continue;
        const LatticePoint a = mesh.corner(t, k), b = mesh.corner(t, (k + 1) % 3);
        d = std::min(d, SegmentDistance(q.x * u, q.y * u, a.x * u, a.y * u, b.x * u, b.y * u));
    }
    return d;
}

// Distance in local metres from q to the closed triangle t (0 inside).
double TriangleDistance(const TriangleMesh& mesh, TriangleId t, LatticePoint q) {
    bool inside = true;
    for (int k = 0; k < 3; ++k)
        inside = inside && Orient(mesh.corner(t, k), mesh.corner(t, (k + 1) % 3), q) >= 0;
    return inside ? 0 : BoundaryDistance(mesh, t, q);
}

struct FloatTally {
    int exact = 0;
    int tolerated_neighbour = 0;  // another triangle at a shared edge or vertex
    int tolerated_miss = 0;       // a miss on the footprint's border
    int tolerated_hit = 0;        // a hit just outside the footprint
    int beyond = 0;
    double max_tolerated_distance = 0;  // local metres
    [[nodiscard]] int total() const {
        return exact + tolerated_neighbour + tolerated_miss + tolerated_hit + beyond;
    }
    [[nodiscard]] int tolerated() const {
        return tolerated_neighbour + tolerated_miss + tolerated_hit;
    }
};

void CheckFloatCaster(const Locator& caster, const std::vector<Vec2>& points,
                      const std::string& label, FloatTally& tally) {
    const TriangleMesh& mesh = caster.terrain().mesh;
    const LatticeFrame& f = mesh.frame();
    const Bounds& b = mesh.bounds();
    const double tol = 1e-5 * std::max(b.width(), b.height());
    Session session;
    for (const Vec2 p : points) {
        const LocateResult r = caster.Follow(session, p);
        const bool in_range = p.x >= b.min_x - f.quantum && p.x <= b.max_x + f.quantum &&
                              p.y >= b.min_y - f.quantum && p.y <= b.max_y + f.quantum;
        const LatticePoint q = in_range ? f.Snap(p) : LatticePoint{};
        const std::vector<TriangleId> truth =
            in_range ? testing::AllContaining(mesh, q) : std::vector<TriangleId>{};
        const TriangleId e = r.status == LocateStatus::kOk ? r.triangle : kNoTriangle;
        ASSERT_TRUE(r.status == LocateStatus::kOk || r.status == LocateStatus::kOutside);
        std::string fault;
        if (e != kNoTriangle && !truth.empty()) {
            // The height Follow reports (E's plane at q) against the oracle's at p: 1e-3 m.
            const double z = HeightAt(mesh, truth.front(), p);
            if (!(std::abs(r.height - z) <= 1e-3))
                fault = "height " + std::to_string(r.height) + ", oracle " + std::to_string(z);
        }
        auto tolerate = [&](int& count, double d) {
            ++count;
            tally.max_tolerated_distance = std::max(tally.max_tolerated_distance, d);
        };
        if (!fault.empty()) {
            // beyond tolerance already
        } else if (e == kNoTriangle ? truth.empty()
                                    : std::find(truth.begin(), truth.end(), e) != truth.end()) {
            ++tally.exact;
        } else if (e != kNoTriangle && !truth.empty()) {
            const TriangleId t = truth.front();
            const double d = TriangleDistance(mesh, e, q);
            if (ShareVertex(mesh, e, t) && d <= tol)
                tolerate(tally.tolerated_neighbour, d);
            else
                fault = "triangle " + std::to_string(e) + ", oracle " + std::to_string(t);
        } else if (e == kNoTriangle) {
            const double d = BoundaryDistance(mesh, truth.front(), q, /*border_only=*/true);
            if (d <= tol)
                tolerate(tally.tolerated_miss, d);
            else
                fault = "miss, oracle " + std::to_string(truth.front()) + " " + std::to_string(d) +
                        " m from the border";
        } else {
            const double d = TriangleDistance(mesh, e, q);
            if (d <= tol)
                tolerate(tally.tolerated_hit, d);
            else
                fault = "hit " + std::to_string(e) + " " + std::to_string(d) + " m outside";
        }
        if (!fault.empty()) {
            ++tally.beyond;
            if (tally.beyond <= 5)
                ADD_FAILURE() << label << " at (" << p.x << ", " << p.y << "): " << fault;
        }
    }
}

struct CasterCase {
    std::string locator;
    MeshCase mesh;
    // What gtest prints for the parameter (its bytes otherwise).
    friend void PrintTo(const CasterCase& c, std::ostream* out) {
        *out << c.locator << " on " << c.mesh.name;
    }
};

class FloatCasterOracle : public ::testing::TestWithParam<CasterCase> {};

TEST_P(FloatCasterOracle, AgreesWithBruteForceWithinFloatTolerance) {
    const MeshCase& c = GetParam().mesh;
    const Terrain terrain = Terrain::Make(testing::MustBuild(c.make()));
    const TriangleMesh& mesh = terrain.mesh;
    const auto caster = MakeLocator(GetParam().locator, terrain);
    ASSERT_NE(caster, nullptr);
    std::mt19937_64 rng(43);

    FloatTally walks;
    for (double ratio : kStepRatios) {
        for (int w = 0; w < 4; ++w) {
            const auto walk = testing::RandomWaypointWalk(
                mesh.bounds(), ratio * mesh.mean_edge_length(), 250, rng);
            CheckFloatCaster(*caster, walk, c.name + " R=" + std::to_string(ratio), walks);
        }
    }
    EXPECT_EQ(walks.beyond, 0);
    EXPECT_GE(walks.exact, 0.999 * walks.total()) << "exact answers on random walks";

    // Vertices and edges, exactly: where the tolerance is for.
    FloatTally special;
    CheckFloatCaster(*caster, testing::SpecialPoints(mesh, 2000, rng), c.name + " special",
                     special);
    EXPECT_EQ(special.beyond, 0);
    std::printf(
        "%s on %s (tol %.3g m): walks %d exact of %d, %d tolerated (%d neighbour, %d miss, %d "
        "hit); special points %d exact of %d, %d tolerated (%d neighbour, %d miss, %d "
        "hit), farthest tolerated %.3g m\n",
        GetParam().locator.c_str(), c.name.c_str(),
        1e-5 * std::max(mesh.bounds().width(), mesh.bounds().height()), walks.exact, walks.total(),
        walks.tolerated(), walks.tolerated_neighbour, walks.tolerated_miss, walks.tolerated_hit,
        special.exact, special.total(), special.tolerated(), special.tolerated_neighbour,
        special.tolerated_miss, special.tolerated_hit,
        std::max(walks.max_tolerated_distance, special.max_tolerated_distance));
}

// The casters have no blocked rule of their own to compare exactly (a neighbouring triangle on
// a shared edge can change the outcome), so only the meshes without blocked triangles; Bullet's
// heightfield holds complete grids only.
std::vector<CasterCase> CasterCases() {
    std::vector<CasterCase> cases;
    for (const char* locator : {"embree", "bullet-mesh"}) {
        for (const char* mesh : {"grid", "irregular", "irregular_far_east", "grid_holes"})
            cases.push_back({locator, OracleMeshCase(mesh)});
    }
    cases.push_back({"bullet-heightfield", OracleMeshCase("grid")});
    return cases;
}

INSTANTIATE_TEST_SUITE_P(Meshes, FloatCasterOracle, ::testing::ValuesIn(CasterCases()),
                         [](const auto& param_info) {
                             std::string name =
                                 param_info.param.locator + "_" + param_info.param.mesh.name;
                             std::replace(name.begin(), name.end(), '-', '_');
                             return name;
                         });

TEST(BulletLocatorTest, TheHeightfieldTakesBothRowOrdersAndRefusesWhatIsNotACompleteGrid) {
    // Rows north to south (a raster's order) and south to north: either diagonal in Bullet's
    // terms, both answered as the oracle does.
    for (const double dy : {-10.0, 10.0}) {
        HeightGrid grid{12, 9, 500000, 4e6, 10, dy, {}};
        for (uint32_t i = 0; i < grid.columns * grid.rows; ++i)
            grid.heights.push_back(float(100 + (i * 37) % 23));
        const Terrain terrain = Terrain::Make(testing::MustBuild(TriangulateGrid(grid)));
        const BulletHeightfieldLocator bullet(terrain);
        EXPECT_GT(bullet.MemoryBytes(), 0u);
        std::mt19937_64 rng(7);
        FloatTally special, walk;
        CheckFloatCaster(bullet, testing::SpecialPoints(terrain.mesh, 500, rng), "special",
                         special);
        CheckFloatCaster(bullet, testing::RandomWaypointWalk(terrain.mesh.bounds(), 3, 500, rng),
                         "walk", walk);
        EXPECT_EQ(special.beyond + walk.beyond, 0) << dy;
        EXPECT_GE(walk.exact, 0.998 * walk.total()) << dy;
    }
    const Terrain tin =
        Terrain::Make(testing::MustBuild(testing::IrregularInput(20, 20, 10, 0, 0, 0.25, 3)));
    try {
        (void)BulletHeightfieldLocator(tin);
        ADD_FAILURE() << "a TIN became a heightfield";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("complete regular grid only"), std::string::npos)
            << e.what();
    }
    const Terrain holes = Terrain::Make(testing::MustBuild(OracleMeshCase("grid_holes").make()));
    EXPECT_THROW((void)BulletHeightfieldLocator(holes), std::runtime_error);
    // The mesh BVH in parts (Bullet's index holds 2^21 triangles a part; 16M needs 16 of 2^20):
    // here parts of 100 triangles, answers as exact as in one part.
    const BulletMeshLocator parts(tin, 100);
    std::mt19937_64 rng(9);
    FloatTally walk;
    CheckFloatCaster(parts, testing::RandomWaypointWalk(tin.mesh.bounds(), 5, 2000, rng), "parts",
                     walk);
    EXPECT_EQ(walk.beyond, 0);
    EXPECT_GE(walk.exact, 0.998 * walk.total());
    EXPECT_GT(tin.mesh.triangle_count(), 300u);
    const Terrain empty{};
    EXPECT_THROW((void)BulletMeshLocator(empty), std::runtime_error);
    EXPECT_THROW((void)CgalLocator(empty), std::runtime_error);
}

TEST(EmbreeLocatorTest, ReportsMemoryAndCosts) {
    const Terrain terrain =
        Terrain::Make(testing::MustBuild(testing::IrregularInput(20, 20, 10, 0, 0, 0.25, 3)));
    const EmbreeLocator embree(terrain);
    EXPECT_GT(embree.MemoryBytes(), 0u);
    EXPECT_GE(embree.peak_bytes(), embree.MemoryBytes());
    const LocateResult r = embree.Locate({100, 100});
    ASSERT_EQ(r.status, LocateStatus::kOk);
    EXPECT_EQ(r.cost.zone, Zone::kIndex);
    EXPECT_EQ(r.cost.node_tests, 0u);
    EXPECT_EQ(r.cost.triangle_tests, 0u);
}

TEST(EmbreeLocatorTest, RejectsAnEmptyMesh) {
    const Terrain empty{};
    EXPECT_THROW(EmbreeLocator{empty}, std::runtime_error);
}

// ---------------------------------------------------------------------------------------------
// The factory, and the memory table.

// grid-cell, the O(1) floor: the oracle's heights within rounding at random points and on the
// samples themselves, both row orders; what it cannot hold is refused.
TEST(GridCellLocatorTest, AnswersTheOraclesHeightsAndRefusesVoidsAndTins) {
    for (const double dy : {-10.0, 10.0}) {
        HeightGrid grid{33, 27, 500000, dy < 0 ? 4000260.0 : 4000000.0, 10, dy, {}};
        for (uint32_t r = 0; r < grid.rows; ++r)
            for (uint32_t c = 0; c < grid.columns; ++c)
                grid.heights.push_back(static_cast<float>(
                    testing::Hills(grid.x0 + c * grid.dx, grid.y0 + r * grid.dy)));
        Terrain terrain = Terrain::Make(testing::MustBuild(TriangulateGrid(grid)));
        terrain.grid = std::make_shared<const GridSurface>(GridSurface::Build(grid));
        const GridCellLocator cell(terrain);
        const auto brute = MakeLocator("brute", terrain);
        std::mt19937_64 rng(21);
        const Bounds b = terrain.mesh.bounds();
        std::uniform_real_distribution<double> ux(b.min_x - 5, b.max_x + 5),
            uy(b.min_y - 5, b.max_y + 5);
        for (int i = 0; i < 3000; ++i) {
            // Every tenth point a sample: the raster's own value.
            const Vec2 p = i % 10 == 0 ? Vec2{grid.x0 + (i % 33) * 10.0, grid.y0 + (i % 27) * dy}
                                       : Vec2{ux(rng), uy(rng)};
            const LocateResult want = brute->Locate(p), got = cell.Locate(p);
            ASSERT_EQ(got.status, want.status) << p.x << ", " << p.y;
            if (want.status == LocateStatus::kOk) {
                EXPECT_NEAR(got.height, want.height, 1e-9 * (1 + std::abs(want.height)));
                EXPECT_TRUE(terrain.grid->Exists(got.triangle));
            }
        }
    }
    HeightGrid holed{8, 8, 0, 80, 10, -10, std::vector<float>(64, 1.0f)};
    holed.heights[20] = NAN;
    Terrain with_void = Terrain::Make(testing::MustBuild(TriangulateGrid(holed)));
    with_void.grid = std::make_shared<const GridSurface>(GridSurface::Build(holed));
    EXPECT_THROW(GridCellLocator{with_void}, std::invalid_argument);
    const Terrain tin =
        Terrain::Make(testing::MustBuild(testing::OracleMeshCase("irregular").make()));
    EXPECT_THROW(GridCellLocator{tin}, std::invalid_argument);
}

TEST(Locators, FactoryKnowsEveryName) {
    // A raster (11 x 11 samples, 10 m apart) in both layouts, so that nas-grid is made too.
    HeightGrid grid{11, 11, 0, 0, 10, 10, {}};
    for (uint32_t r = 0; r < grid.rows; ++r)
        for (uint32_t c = 0; c < grid.columns; ++c)
            grid.heights.push_back(static_cast<float>(testing::Hills(c * 10.0, r * 10.0)));
    Terrain terrain = Terrain::Make(testing::MustBuild(TriangulateGrid(grid)));
    terrain.grid = std::make_shared<const GridSurface>(GridSurface::Build(grid));
    const std::vector<std::string> names = AllLocatorNames();
    EXPECT_EQ(names, (std::vector<std::string>{"nas", "nas-grid", "nas-zones", "qota", "qota-local",
                                               "embree", "bullet-mesh", "bullet-heightfield",
                                               "cgal", "grid-index", "grid-cell", "brute"}));
    const double expected = MakeLocator("brute", terrain)->Locate({42, 57}).height;
    for (const std::string& name : names) {
        const auto locator = MakeLocator(name, terrain);
        ASSERT_NE(locator, nullptr) << name;
        EXPECT_EQ(locator->name(), name);
        const LocateResult r = locator->Locate({42, 57});
        EXPECT_EQ(r.status, LocateStatus::kOk) << name;
        // Mesh locators answer a mesh triangle; nas-grid and grid-cell the grid layout's, with
        // the same height.
        if (name != "nas-grid" && name != "grid-cell") {
            EXPECT_NEAR(r.height, HeightAt(terrain.mesh, r.triangle, Vec2{42, 57}), 1e-9) << name;
        }
        EXPECT_NEAR(r.height, expected, 1e-4) << name;  // ray casters cast in float
    }
    EXPECT_EQ(MakeLocator("nope", terrain), nullptr);
}

TEST(Locators, MemoryPerTriangleOnA13kTriangleGrid) {
    // 82 x 81 cells: 13,284 triangles, near the paper's 13,346.
    const Terrain terrain = Terrain::Make(
        testing::MustBuild(testing::GridInput(82, 81, 10, 500000, 4e6, testing::Hills)));
    const double n = terrain.mesh.triangle_count();
    const QotaLocator qota(terrain);
    const EmbreeLocator embree(terrain);
    const BulletHeightfieldLocator heightfield(terrain);
    const BulletMeshLocator bullet_mesh(terrain);
    const CgalLocator cgal(terrain);
    EXPECT_GT(cgal.MemoryBytes(), 50 * size_t(n));  // CGAL's vertex and face records
    EXPECT_GT(qota.MemoryBytes(), 0u);
    EXPECT_GT(embree.MemoryBytes(), 0u);
    // Bullet's heights are a float per sample (2 bytes a triangle), our id table 4 more.
    EXPECT_NEAR(double(heightfield.MemoryBytes()) / n, 6.0, 0.5);
    EXPECT_GT(bullet_mesh.MemoryBytes(), 24 * size_t(n));  // its arrays, then the BVH
    std::printf("bullet-heightfield %.1f, bullet-mesh %.1f, cgal %.1f bytes per triangle\n",
                double(heightfield.MemoryBytes()) / n, double(bullet_mesh.MemoryBytes()) / n,
                double(cgal.MemoryBytes()) / n);
    std::printf(
        "%u triangles; bytes per triangle: mesh %.1f, grid index %.1f, qota %.1f "
        "(%u nodes, %u leaf entries, depth %u), embree committed %.1f, embree peak %.1f "
        "(committed %zu, peak %zu bytes)\n",
        terrain.mesh.triangle_count(), double(terrain.mesh.MemoryBytes()) / n,
        double(terrain.index.MemoryBytes()) / n, double(qota.MemoryBytes()) / n,
        qota.tree().node_count(), qota.tree().item_count(), qota.tree().depth(),
        double(embree.MemoryBytes()) / n, double(embree.peak_bytes()) / n, embree.MemoryBytes(),
        embree.peak_bytes());
}

}  // namespace
}  // namespace terrain
