// Locators on small hand-built meshes: answers, tie-breaks and exact cost records.
#include <gtest/gtest.h>

#include <cmath>

#include "terrain/core_locators.h"
#include "terrain/mesh_builder.h"
#include "terrain/surface.h"
#include "test_meshes.h"

namespace terrain {
namespace {

// A square cut into four triangles around its centre c:
//   3-------2
//   | \ T2/ |
//   |T3 c T1|
//   | / T0\ |
//   0-------1
MeshInput FourTriangles() {
    MeshInput in;
    in.points = {{0, 0, 0}, {10, 0, 10}, {10, 10, 20}, {0, 10, 10}, {5, 5, 5}};
    in.triangles = {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
    return in;
}

class FourTrianglesTest : public ::testing::Test {
  protected:
    void SetUp() override { Rebuild(FourTriangles()); }
    void Rebuild(const MeshInput& in) {
        terrain_ = std::make_unique<Terrain>(Terrain::Make(testing::MustBuild(in)));
        BruteForceLocator brute(*terrain_);
        for (int i = 0; i < 4; ++i) {
            const Vec2 centre[4] = {{5, 2}, {8, 5}, {5, 8}, {2, 5}};
            tri_[i] = brute.Locate(centre[i]).triangle;
        }
    }
    // A session standing at p in its triangle.
    Session At(Vec2 p) const {
        Session s;
        EXPECT_EQ(BruteForceLocator(*terrain_).Follow(s, p).status, LocateStatus::kOk);
        return s;
    }
    std::unique_ptr<Terrain> terrain_;
    TriangleId tri_[4] = {};
};

TEST_F(FourTrianglesTest, SameTriangleCostsOneTest) {
    for (const auto& loc :
         {MakeCoreLocator("nas", *terrain_), MakeCoreLocator("nas-zones", *terrain_)}) {
        Session s = At({5, 2});
        const LocateResult r = loc->Follow(s, {6, 1});
        EXPECT_EQ(r.status, LocateStatus::kOk);
        EXPECT_EQ(r.triangle, tri_[0]);
        EXPECT_EQ(r.cost.triangle_tests, 1u) << loc->name();
        EXPECT_EQ(r.cost.zone, Zone::kLastTriangle);
        EXPECT_EQ(r.cost.walk_triangles, 0u);
        EXPECT_DOUBLE_EQ(r.height, 6.0);  // the plane of T0 is z = x
    }
}

TEST_F(FourTrianglesTest, EdgeNeighbourCostsTwoTestsOnTheWalk) {
    NasLocator nas(*terrain_, {.index_jump_edges = 0});
    Session s = At({5, 2});
    const LocateResult r = nas.Follow(s, {8, 4});  // in T1
    EXPECT_EQ(r.triangle, tri_[1]);
    EXPECT_EQ(r.cost.triangle_tests, 2u);
    EXPECT_EQ(r.cost.walk_triangles, 1u);
    EXPECT_EQ(r.cost.turn_tests, 0u);
    EXPECT_EQ(r.cost.zone, Zone::kPath);
    EXPECT_EQ(s.triangle, tri_[1]);
}

TEST_F(FourTrianglesTest, PaperOrderTestsEdgeNeighboursInTableOrder) {
    NasZonesLocator zones(*terrain_);
    Session s = At({5, 2});
    const LocateResult r = zones.Follow(s, {8, 4});  // in T1, an edge-neighbour of T0
    EXPECT_EQ(r.cost.zone, Zone::kEdgeNeighbor);
    // Zone 1, then the edge-neighbours in table order up to and including T1 (T0's bottom
    // edge has none, and a missing neighbour costs nothing).
    uint32_t expected = 1;
    for (TriangleId n : terrain_->mesh.neighbors(tri_[0])) {
        if (n == kNoTriangle) continue;
        ++expected;
        if (n == tri_[1]) break;
    }
    EXPECT_EQ(r.cost.triangle_tests, expected);
}

TEST_F(FourTrianglesTest, VertexNeighbourIsZoneThree) {
    NasZonesLocator zones(*terrain_);
    Session s = At({5, 2});
    const LocateResult r = zones.Follow(s, {5, 9});  // in T2: shares only the centre with T0
    EXPECT_EQ(r.triangle, tri_[2]);
    EXPECT_EQ(r.cost.zone, Zone::kVertexNeighbor);
    EXPECT_EQ(r.cost.triangle_tests, 4u);  // T0, T1, T3, T2
}

TEST_F(FourTrianglesTest, WalkCrossesOnlyTheTrianglesOnThePath) {
    NasLocator nas(*terrain_, {.index_jump_edges = 0});
    Session s = At({4.5, 1});
    // From (4.5, 1) to (6, 9): leaves T0 at (5.21, 4.79), right of the centre, through T1.
    const LocateResult r = nas.Follow(s, {6, 9});
    EXPECT_EQ(r.triangle, tri_[2]);
    EXPECT_EQ(r.cost.triangle_tests, 3u);  // T0, T1, T2
    EXPECT_EQ(r.cost.walk_triangles, 2u);
    EXPECT_EQ(r.cost.turn_tests, 1u);  // in T0 the target is beyond both edges at the centre
}

TEST_F(FourTrianglesTest, VerticesAndSharedEdgesBelongToExactlyOneTriangle) {
    const TriangleMesh& m = terrain_->mesh;
    for (const Vec2 p :
         {Vec2{5, 5}, Vec2{7.5, 2.5}, Vec2{2.5, 7.5}, Vec2{7.5, 7.5}, Vec2{2.5, 2.5}}) {
        EXPECT_EQ(testing::AllContaining(m, m.frame().Snap(p)).size(), 1u) << p.x << " " << p.y;
    }
    // On the border: every point of the closed square has a triangle.
    for (const Vec2 p :
         {Vec2{0, 0}, Vec2{10, 0}, Vec2{10, 10}, Vec2{0, 10}, Vec2{5, 0}, Vec2{10, 3}})
        EXPECT_FALSE(testing::AllContaining(m, m.frame().Snap(p)).empty()) << p.x << " " << p.y;
    NasLocator nas(*terrain_);
    const LocateResult corner = nas.Locate({10, 10});
    EXPECT_EQ(corner.status, LocateStatus::kOk);
    EXPECT_EQ(corner.height, 20.0);  // a vertex: its own height, exactly
    EXPECT_EQ(nas.Locate({5, 5}).height, 5.0);
}

TEST_F(FourTrianglesTest, OutsideAndInvalidPositions) {
    for (const auto& name : CoreLocatorNames()) {
        const auto loc = MakeCoreLocator(name, *terrain_);
        Session s = At({5, 2});
        const Session before = s;
        EXPECT_EQ(loc->Follow(s, {10.001, 5}).status, LocateStatus::kOutside) << name;
        EXPECT_EQ(loc->Follow(s, {-1e300, 5}).status, LocateStatus::kOutside) << name;
        EXPECT_EQ(loc->Follow(s, {NAN, 5}).status, LocateStatus::kInvalidPosition) << name;
        EXPECT_EQ(loc->Follow(s, {5, INFINITY}).status, LocateStatus::kInvalidPosition) << name;
        EXPECT_TRUE(std::isnan(loc->Follow(s, {NAN, 5}).height));
        EXPECT_EQ(s.triangle, before.triangle) << "an unanswered query keeps the session";
        EXPECT_EQ(s.lattice, before.lattice);
    }
}

TEST_F(FourTrianglesTest, BlockedTriangleStopsTheWalkAtItsEdge) {
    MeshInput in = FourTriangles();
    in.attributes.assign(4, {});
    in.attributes[1] = TriangleAttributes::Make(true, 0);  // T1, the right one
    Rebuild(in);
    for (const auto& name : CoreLocatorNames()) {
        const auto loc = MakeCoreLocator(name, *terrain_);
        Session s = At({4.5, 1});
        const LocateResult r = loc->Follow(s, {6, 9});  // the straight path crosses T1
        EXPECT_EQ(r.status, LocateStatus::kBlocked) << name;
        EXPECT_EQ(r.triangle, tri_[0]) << name;
        // Stopped where the path, x = 4.5 + 1.5 (y - 1) / 8, meets the edge of T0 and T1 from
        // (10, 0) to (5, 5), on the line x + y = 10.
        const double y = (10 - 4.5 + 1.5 / 8) / (1 + 1.5 / 8);
        EXPECT_NEAR(r.position.y, y, 1e-9) << name;
        EXPECT_NEAR(r.position.x + r.position.y, 10, 1e-9) << name;
        EXPECT_NEAR(r.height, HeightAt(terrain_->mesh, tri_[0], r.position), 1e-12);
        EXPECT_EQ(s.triangle, tri_[0]) << "the session stays on the last allowed triangle";
        // Into the blocked triangle itself, and then away from it again.
        EXPECT_EQ(loc->Follow(s, {8, 5}).status, LocateStatus::kBlocked) << name;
        EXPECT_EQ(loc->Follow(s, {3, 1}).status, LocateStatus::kOk) << name;
        // Around it: through T3 and T2 is allowed.
        EXPECT_EQ(loc->Follow(s, {1, 5}).status, LocateStatus::kOk) << name;
        EXPECT_EQ(loc->Follow(s, {5, 9}).status, LocateStatus::kOk) << name;
        // A first query on a blocked triangle has no allowed triangle to report.
        const LocateResult first = loc->Locate({8, 5});
        EXPECT_EQ(first.status, LocateStatus::kBlocked);
        EXPECT_EQ(first.triangle, kNoTriangle);
    }
}

TEST(Locate, PathThatLeavesAConcaveFootprintFallsBackToTheIndex) {
    // An L-shaped footprint: a walk from one arm's tip to the other's crosses the notch.
    MeshInput in = testing::GridInput(10, 10, 1, 0, 0, [](double x, double y) { return x - y; });
    std::vector<std::array<uint32_t, 3>> kept;
    for (const auto& t : in.triangles) {
        const Vec3 &a = in.points[t[0]], &b = in.points[t[1]], &c = in.points[t[2]];
        const double cx = (a.x + b.x + c.x) / 3, cy = (a.y + b.y + c.y) / 3;
        if (!(cx > 3 && cy > 3)) kept.push_back(t);
    }
    in.triangles = kept;
    const Terrain terrain = Terrain::Make(testing::MustBuild(in));
    NasLocator nas(terrain, {.index_jump_edges = 0});
    Session s;
    ASSERT_EQ(nas.Follow(s, {9.5, 1.5}).status, LocateStatus::kOk);
    const LocateResult r = nas.Follow(s, {1.5, 9.5});
    EXPECT_EQ(r.status, LocateStatus::kOk);
    EXPECT_EQ(r.cost.zone, Zone::kIndex);
    EXPECT_DOUBLE_EQ(r.height, 1.5 - 9.5);
    EXPECT_EQ(nas.Follow(s, {6, 6}).status, LocateStatus::kOutside);  // in the notch
}

TEST(Locate, LongJumpsCanGoToTheIndex) {
    const Terrain terrain = Terrain::Make(testing::MustBuild(
        testing::GridInput(50, 50, 1, 0, 0, [](double x, double y) { return x + 2 * y; })));
    NasLocator walker(terrain, {.index_jump_edges = 0}), jumper(terrain, {.index_jump_edges = 4});
    Session a, b;
    (void)walker.Follow(a, {1, 1});
    (void)jumper.Follow(b, {1, 1});
    const LocateResult ra = walker.Follow(a, {40, 40}), rb = jumper.Follow(b, {40, 40});
    EXPECT_EQ(ra.triangle, rb.triangle);
    EXPECT_EQ(ra.cost.zone, Zone::kPath);
    EXPECT_EQ(rb.cost.zone, Zone::kIndex);
    EXPECT_GT(ra.cost.triangle_tests, 50u);
    EXPECT_LT(rb.cost.triangle_tests, 10u);
    // A long move costs what the index alone does: the last triangle is not tested first.
    const GridIndexLocator index(terrain);
    EXPECT_EQ(rb.cost.triangle_tests, index.Locate({40, 40}).cost.triangle_tests);
    EXPECT_EQ(rb.cost.node_tests, index.Locate({40, 40}).cost.node_tests);
    // A short move still walks.
    EXPECT_EQ(jumper.Follow(b, {40.5, 40.2}).cost.zone, Zone::kLastTriangle);
}

TEST(Locate, OneTriangleMesh) {
    MeshInput in;
    in.points = {{0, 0, 1}, {4, 0, 1}, {0, 4, 5}};
    in.triangles = {{0, 1, 2}};
    const Terrain terrain = Terrain::Make(testing::MustBuild(in));
    for (const auto& name : CoreLocatorNames()) {
        const auto loc = MakeCoreLocator(name, terrain);
        EXPECT_EQ(loc->Locate({1, 1}).status, LocateStatus::kOk) << name;
        EXPECT_DOUBLE_EQ(loc->Locate({1, 1}).height, 2.0) << name;
        EXPECT_EQ(loc->Locate({3, 3}).status, LocateStatus::kOutside) << name;
        EXPECT_EQ(loc->Locate({2, 2}).status, LocateStatus::kOk) << name;  // on the border
    }
}

}  // namespace
}  // namespace terrain
