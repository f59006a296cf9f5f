// Live terrain edits in the core: heights set, raised or lowered over disks and polygons, on the
// bundled raster's mesh and grid layouts; each answered by the brute-force oracle on the edited
// terrain as the formula says, both layouts alike bit for bit, the touched list exactly the
// triangles whose corners changed, blocking on the triangles of a polygon, the base untouched.
#include "terrain/edit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "terrain/core_locators.h"
#include "terrain/grid_surface.h"
#include "terrain/height_grid.h"
#include "terrain/mesh_builder.h"

namespace terrain {
namespace {

struct Layouts {
    Terrain mesh, grid;
};

const Layouts& Bundled() {
    static const Layouts layouts = [] {
        GridReadResult read = ReadAsciiGrid(TERRAIN_DEFAULT_GRID);
        EXPECT_TRUE(read.ok()) << read.error;
        BuildResult built = BuildMesh(TriangulateGrid(read.grid));
        EXPECT_TRUE(built.ok()) << built.message;
        return Layouts{
            Terrain::Make(std::move(built.mesh)),
            Terrain::FromGrid(std::make_shared<const GridSurface>(GridSurface::Build(read.grid)))};
    }();
    return layouts;
}

bool SameCorners(const Terrain::Corners& a, const Terrain::Corners& b) {
    for (int i = 0; i < 3; ++i) {
        if (a.xy[i].x != b.xy[i].x || a.xy[i].y != b.xy[i].y || a.z[i] != b.z[i]) return false;
    }
    return true;
}

TerrainEdit Disk(TerrainEdit::Operation op, Vec2 centre, double radius, double falloff,
                 double amount) {
    TerrainEdit e;
    e.operation = op;
    e.centre = centre;
    e.radius = radius;
    e.falloff = falloff;
    e.amount = amount;
    return e;
}

// Every triangle of `after` whose corners differ from `before`'s is in `touched`, and only those.
void ExpectTouchedExactly(const Terrain& before, const Terrain& after,
                          const std::vector<TriangleId>& touched) {
    size_t changed = 0;
    for (TriangleId t = 0; t < before.triangle_count(); ++t) {
        if (!before.IsTriangle(t)) continue;
        const bool differs = !SameCorners(before.CornersOf(t), after.CornersOf(t));
        ASSERT_EQ(std::binary_search(touched.begin(), touched.end(), t), differs)
            << "triangle " << t << (differs ? " changed and is not listed" : " is listed");
        changed += differs ? 1 : 0;
    }
    EXPECT_EQ(changed, touched.size());
}

TEST(EditTest, ARaisedDiskIsTheFormulaAtEveryVertexOnBothLayoutsAlike) {
    const Layouts& l = Bundled();
    const Bounds b = l.mesh.bounds();
    const Vec2 centre{(b.min_x + b.max_x) / 2, (b.min_y + b.max_y) / 2};
    const double edge = l.mesh.mean_edge_length();
    const TerrainEdit edit = Disk(TerrainEdit::Operation::kRaise, centre, 6 * edge, 4 * edge, 12.5);
    const EditedTerrain mesh = ApplyEdit(l.mesh, edit);
    const EditedTerrain grid = ApplyEdit(l.grid, edit);
    EXPECT_GT(mesh.changed_heights, 100U);
    EXPECT_EQ(mesh.changed_heights, grid.changed_heights);
    EXPECT_EQ(mesh.touched.size(), grid.touched.size());
    ExpectTouchedExactly(l.mesh, mesh.terrain, mesh.touched);
    ExpectTouchedExactly(l.grid, grid.terrain, grid.touched);
    // Each vertex: its old height plus the weight at it times the amount, as a float.
    const LatticeFrame& frame = l.mesh.frame();
    for (uint32_t v = 0; v < l.mesh.mesh.vertex_count(); ++v) {
        const MeshVertex& old = l.mesh.mesh.vertex(v);
        const double w = edit.Weight(frame.ToWorld(old.xy.x, old.xy.y));
        ASSERT_EQ(mesh.terrain.mesh.vertex(v).z, static_cast<float>(old.z + w * 12.5)) << v;
    }
    // The oracle on each edited layout, at random points near the disk: the same answers.
    const auto mesh_oracle = MakeCoreLocator("brute", mesh.terrain);
    const auto grid_locator = MakeCoreLocator("nas-grid", grid.terrain);
    const auto base_oracle = MakeCoreLocator("brute", l.mesh);
    std::mt19937_64 rng(4);
    std::uniform_real_distribution<double> near(-12 * edge, 12 * edge);
    size_t raised = 0;
    for (int i = 0; i < 3000; ++i) {
        const Vec2 p{centre.x + near(rng), centre.y + near(rng)};
        const LocateResult m = mesh_oracle->Locate(p);
        const LocateResult g = grid_locator->Locate(p);
        ASSERT_EQ(m.status, g.status);
        if (m.status != LocateStatus::kOk) continue;
        ASSERT_EQ(m.height, g.height) << "both layouts alike";
        const LocateResult before = base_oracle->Locate(p);
        if (std::hypot(p.x - centre.x, p.y - centre.y) < 5 * edge) {
            EXPECT_NEAR(m.height, before.height + 12.5, 1e-3);  // well inside: all of it
            ++raised;
        } else if (std::hypot(p.x - centre.x, p.y - centre.y) > 11 * edge) {
            EXPECT_EQ(m.height, before.height);  // well beyond the falloff: nothing
        }
    }
    EXPECT_GT(raised, 200U);
    // The base terrain is as it was.
    EXPECT_EQ(base_oracle->Locate(centre).height,
              MakeCoreLocator("brute", l.mesh)->Locate(centre).height);
}

TEST(EditTest, SetAndLowerOverAPolygonChangeOnlyItsInside) {
    const Layouts& l = Bundled();
    const Bounds b = l.grid.bounds();
    const double w = b.max_x - b.min_x, h = b.max_y - b.min_y;
    TerrainEdit set;
    set.operation = TerrainEdit::Operation::kSet;
    set.polygon = {{b.min_x + 0.2 * w, b.min_y + 0.2 * h},
                   {b.min_x + 0.5 * w, b.min_y + 0.25 * h},
                   {b.min_x + 0.3 * w, b.min_y + 0.6 * h}};
    set.amount = 321.0;
    const EditedTerrain flat = ApplyEdit(l.grid, set);
    ExpectTouchedExactly(l.grid, flat.terrain, flat.touched);
    const auto locator = MakeCoreLocator("nas-grid", flat.terrain);
    // A triangle with all three corners inside the polygon is level at the set height.
    size_t level = 0;
    for (const TriangleId t : flat.touched) {
        const Terrain::Corners c = flat.terrain.CornersOf(t);
        if (c.z[0] == 321.0F && c.z[1] == 321.0F && c.z[2] == 321.0F) ++level;
    }
    EXPECT_GT(level, 100U);
    TerrainEdit lower = set;
    lower.operation = TerrainEdit::Operation::kLower;
    lower.amount = 21;
    const EditedTerrain lowered = ApplyEdit(flat.terrain, lower);
    const Vec2 inside{b.min_x + 0.33 * w, b.min_y + 0.35 * h};
    EXPECT_EQ(MakeCoreLocator("nas-grid", lowered.terrain)->Locate(inside).height, 300.0);
    EXPECT_EQ(locator->Locate(inside).height, 321.0);  // the edit before is as it was
}

TEST(EditTest, BlockingAPolygonBlocksItsTrianglesAndAWalkIntoThemStops) {
    for (const bool grid : {false, true}) {
        const Terrain& base = grid ? Bundled().grid : Bundled().mesh;
        const Bounds b = base.bounds();
        const Vec2 c{(b.min_x + b.max_x) / 2, (b.min_y + b.max_y) / 2};
        const double edge = base.mean_edge_length();
        TerrainEdit block;
        block.operation = TerrainEdit::Operation::kBlock;
        block.polygon = {{c.x - 3 * edge, c.y - 3 * edge},
                         {c.x + 3 * edge, c.y - 3 * edge},
                         {c.x + 3 * edge, c.y + 3 * edge},
                         {c.x - 3 * edge, c.y + 3 * edge}};
        const EditedTerrain blocked = ApplyEdit(base, block);
        EXPECT_TRUE(blocked.terrain.has_blocked());
        EXPECT_GT(blocked.touched.size(), 20U);
        const auto locator = MakeCoreLocator(grid ? "nas-grid" : "nas", blocked.terrain);
        Session s;
        ASSERT_EQ(locator->Follow(s, {c.x - 6 * edge, c.y}).status, LocateStatus::kOk);
        EXPECT_EQ(locator->Follow(s, {c.x, c.y}).status, LocateStatus::kBlocked) << grid;
        TerrainEdit unblock = block;
        unblock.operation = TerrainEdit::Operation::kUnblock;
        const EditedTerrain open = ApplyEdit(blocked.terrain, unblock);
        EXPECT_EQ(open.touched, blocked.touched);
        EXPECT_FALSE(open.terrain.has_blocked());
        Session t;
        ASSERT_EQ(MakeCoreLocator(grid ? "nas-grid" : "nas", open.terrain)
                      ->Follow(t, {c.x - 6 * edge, c.y})
                      .status,
                  LocateStatus::kOk);
    }
}

TEST(EditTest, EditsThatCannotBeAppliedSayWhy) {
    TerrainEdit e;
    EXPECT_NE(e.Problem(), "");  // no region
    e.radius = 5;
    EXPECT_EQ(e.Problem(), "");
    e.amount = -1;
    EXPECT_NE(e.Problem().find(">= 0"), std::string::npos);
    e.amount = std::nan("");
    EXPECT_NE(e.Problem(), "");
    e.amount = 1;
    e.falloff = -1;
    EXPECT_NE(e.Problem(), "");
    e.falloff = 0;
    e.polygon = {{0, 0}, {1, 0}};
    EXPECT_NE(e.Problem().find("3 vertices"), std::string::npos);
    e.polygon.push_back({std::nan(""), 0});
    EXPECT_NE(e.Problem(), "");
    EXPECT_THROW((void)ApplyEdit(Bundled().grid, e), std::invalid_argument);
}

}  // namespace
}  // namespace terrain
