// The grid layout of rasters (GridSurface, "nas-grid") against the mesh layout of the same
// raster: the same triangles and neighbours, and the same answers bit for bit.
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <map>
#include <memory>
#include <ostream>
#include <random>
#include <stdexcept>

#include "gdal_grid.h"
#include "terrain/core_locators.h"
#include "terrain/grid_locator.h"
#include "terrain/height_grid.h"
#include "terrain/mesh_builder.h"
#include "test_meshes.h"

namespace terrain {
namespace {

using CornerKey = std::array<int32_t, 6>;

CornerKey Key(const LatticePoint corner[3]) {
    return {corner[0].x, corner[0].y, corner[1].x, corner[1].y, corner[2].x, corner[2].y};
}

// Both layouts of one raster, and the mesh triangle of every grid triangle (same corners in the
// same order: the layouts' heights agree bit for bit only then).
struct Layouts {
    std::unique_ptr<Terrain> terrain;
    std::map<TriangleId, TriangleId> mesh_of;  // grid id -> mesh id

    explicit Layouts(const HeightGrid& grid) {
        BuildResult built = BuildMesh(TriangulateGrid(grid));
        EXPECT_TRUE(built.ok()) << built.message;
        terrain = std::make_unique<Terrain>(Terrain::Make(std::move(built.mesh)));
        terrain->grid = std::make_shared<const GridSurface>(GridSurface::Build(grid));
        const TriangleMesh& mesh = terrain->mesh;
        std::map<CornerKey, TriangleId> by_corners;
        for (TriangleId t = 0; t < mesh.triangle_count(); ++t) {
            const LatticePoint c[3] = {mesh.corner(t, 0), mesh.corner(t, 1), mesh.corner(t, 2)};
            by_corners[Key(c)] = t;
        }
        const GridSurface& g = *terrain->grid;
        for (TriangleId t = 0; t < g.triangle_count(); ++t) {
            if (!g.Exists(t)) continue;
            const auto it = by_corners.find(Key(g.Get(t).corner));
            EXPECT_NE(it, by_corners.end()) << "grid triangle " << t << " is not in the mesh";
            if (it != by_corners.end()) mesh_of[t] = it->second;
        }
    }
};

// Checks the grid layout's triangles, heights and neighbours against the mesh's.
void ExpectSameTopology(const Layouts& l) {
    const TriangleMesh& mesh = l.terrain->mesh;
    const GridSurface& g = *l.terrain->grid;
    ASSERT_EQ(g.surface_triangle_count(), mesh.surface_triangle_count());
    ASSERT_EQ(l.mesh_of.size(), mesh.surface_triangle_count());
    EXPECT_EQ(g.bounds().min_x, mesh.bounds().min_x);
    EXPECT_EQ(g.bounds().max_x, mesh.bounds().max_x);
    EXPECT_EQ(g.bounds().min_y, mesh.bounds().min_y);
    EXPECT_EQ(g.bounds().max_y, mesh.bounds().max_y);
    EXPECT_EQ(g.frame().origin_x, mesh.frame().origin_x);
    EXPECT_EQ(g.frame().origin_y, mesh.frame().origin_y);
    EXPECT_EQ(g.frame().quantum, mesh.frame().quantum);
    for (const auto& [gt, mt] : l.mesh_of) {
        const GridSurface::Triangle tri = g.Get(gt);
        for (int i = 0; i < 3; ++i) {
            EXPECT_EQ(std::bit_cast<uint32_t>(tri.z[i]),
                      std::bit_cast<uint32_t>(mesh.vertex(mesh.triangle(mt)[size_t(i)]).z));
            const TriangleId n = tri.neighbor[i];
            const TriangleId expected = mesh.neighbors(mt)[size_t(i)];
            if (n == kNoTriangle) {
                EXPECT_EQ(expected, kNoTriangle) << "grid triangle " << gt << " edge " << i;
            } else {
                ASSERT_TRUE(l.mesh_of.count(n)) << "neighbour " << n << " does not exist";
                EXPECT_EQ(l.mesh_of.at(n), expected) << "grid triangle " << gt << " edge " << i;
            }
        }
    }
}

// Follows every walker with both layouts ("nas" on the mesh, "nas-grid" on the grid) and checks
// each answer: same status, same height bit for bit, the same triangle (or, at a border vertex
// that two triangles hold, one that holds it too).
int CompareAnswers(const Layouts& l, const std::vector<std::vector<Vec2>>& walks,
                   const std::string& label) {
    const TriangleMesh& mesh = l.terrain->mesh;
    const auto on_mesh = MakeCoreLocator("nas", *l.terrain);
    const auto on_grid = MakeCoreLocator("nas-grid", *l.terrain);
    int bad = 0;
    for (const auto& walk : walks) {
        Session ms, gs;
        for (const Vec2 p : walk) {
            const LocateResult m = on_mesh->Follow(ms, p);
            const LocateResult g = on_grid->Follow(gs, p);
            bool same = m.status == g.status &&
                        std::bit_cast<uint64_t>(m.height) == std::bit_cast<uint64_t>(g.height);
            if (same && g.status == LocateStatus::kOk) {
                const auto it = l.mesh_of.find(g.triangle);
                same = it != l.mesh_of.end() && (it->second == m.triangle ||
                                                 mesh.Contains(it->second, mesh.frame().Snap(p)));
            }
            if (!same && ++bad <= 5) {
                ADD_FAILURE() << label << ": at (" << p.x << ", " << p.y << ") the mesh says "
                              << ToString(m.status) << " " << m.height << " (triangle "
                              << m.triangle << "), the grid " << ToString(g.status) << " "
                              << g.height << " (grid triangle " << g.triangle << ")";
            }
        }
    }
    return bad;
}

// CompareAnswers for blocked moves too: a BLOCKED answer's stop (position and height) and its
// last allowed triangle must be the mesh's as well.
int CompareBlocked(const Layouts& l, const std::vector<std::vector<Vec2>>& walks,
                   const std::string& label) {
    const TriangleMesh& mesh = l.terrain->mesh;
    const auto on_mesh = MakeCoreLocator("nas", *l.terrain);
    const auto on_grid = MakeCoreLocator("nas-grid", *l.terrain);
    std::map<TriangleId, TriangleId> grid_of;
    for (const auto& [gt, mt] : l.mesh_of) grid_of[mt] = gt;
    auto same_bits = [](double a, double b) {
        return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b);
    };
    // Stands the grid's session where the mesh's stands (their copies of a triangle agree).
    auto follow_mesh = [&](Session& gs, const Session& ms) {
        gs = ms;
        if (ms.triangle == kNoTriangle) return;
        gs.triangle = grid_of.at(ms.triangle);
        const GridSurface::Triangle tri = l.terrain->grid->Get(gs.triangle);
        for (int i = 0; i < 3; ++i) gs.neighbor[i] = tri.neighbor[i];
    };
    int bad = 0;
    for (const auto& walk : walks) {
        Session ms, gs;
        for (const Vec2 p : walk) {
            const LatticePoint from = ms.lattice;
            const bool had_triangle = ms.triangle != kNoTriangle;
            const LocateResult m = on_mesh->Follow(ms, p);
            const LocateResult g = on_grid->Follow(gs, p);
            bool same = m.status == g.status && same_bits(m.height, g.height) &&
                        same_bits(m.position.x, g.position.x) &&
                        same_bits(m.position.y, g.position.y);
            bool resync = false;
            if (same && g.triangle != kNoTriangle) {
                // At a border vertex two triangles may hold the point: either is right.
                same = l.mesh_of.count(g.triangle) &&
                       (l.mesh_of.at(g.triangle) == m.triangle ||
                        mesh.Contains(l.mesh_of.at(g.triangle), mesh.frame().Snap(g.position)));
                resync = same && l.mesh_of.at(g.triangle) != m.triangle;
            } else if (!same && had_triangle && m.status != g.status &&
                       m.status != LocateStatus::kOutside && g.status != LocateStatus::kOutside &&
                       testing::BlockedContact(mesh, from, mesh.frame().Snap(p)) ==
                           testing::PathContact::kTouches) {
                // A path that only touches a blocked triangle's boundary may be stopped or not
                // (the oracle's rule); the layouts may differ there when the target is such a
                // vertex and each stands on another of its triangles.
                same = resync = true;
            }
            // Then both walk on from one triangle.
            if (resync) follow_mesh(gs, ms);
            if (!same && ++bad <= 5) {
                ADD_FAILURE() << label << ": at (" << p.x << ", " << p.y << ") the mesh says "
                              << ToString(m.status) << " " << m.height << " at (" << m.position.x
                              << ", " << m.position.y << ") triangle " << m.triangle
                              << ", the grid " << ToString(g.status) << " " << g.height << " at ("
                              << g.position.x << ", " << g.position.y << ") grid triangle "
                              << g.triangle;
            }
        }
    }
    return bad;
}

std::vector<std::vector<Vec2>> Walks(const Layouts& l, uint64_t seed, size_t per_walk = 400) {
    std::mt19937_64 rng(seed);
    const TriangleMesh& mesh = l.terrain->mesh;
    std::vector<std::vector<Vec2>> walks;
    Bounds box = mesh.bounds();
    const double margin = 0.02 * std::max(box.width(), box.height());
    box = {box.min_x - margin, box.min_y - margin, box.max_x + margin, box.max_y + margin};
    for (const double ratio : {0.05, 0.3, 1.0, 4.0}) {
        walks.push_back(
            testing::RandomWaypointWalk(box, ratio * mesh.mean_edge_length(), per_walk, rng));
    }
    // Vertices, points on edges (so on cell lines and diagonals), points beside the footprint.
    walks.push_back(testing::SpecialPoints(mesh, per_walk * 2, rng));
    return walks;
}

HeightGrid HillGrid(uint32_t columns, uint32_t rows, bool north_up, bool east_to_west = false) {
    HeightGrid g;
    g.columns = columns;
    g.rows = rows;
    g.dx = east_to_west ? -10 : 10;
    g.dy = north_up ? -10 : 10;
    g.x0 = 500000 + (east_to_west ? 10.0 * columns : 0);
    g.y0 = 4000000 + (north_up ? 10.0 * rows : 0);
    g.heights.resize(size_t{columns} * rows);
    for (uint32_t r = 0; r < rows; ++r)
        for (uint32_t c = 0; c < columns; ++c)
            g.heights[size_t{r} * columns + c] =
                static_cast<float>(testing::Hills(g.x0 + c * g.dx, g.y0 + r * g.dy));
    return g;
}

void PunchVoids(HeightGrid& g, double fraction, uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::bernoulli_distribution hole(fraction);
    for (float& h : g.heights)
        if (hole(rng)) h = NAN;
}

struct GridCase {
    const char* name;
    bool north_up;
    bool east_to_west;
    double voids;
    friend void PrintTo(const GridCase& c, std::ostream* os) { *os << c.name; }
};

class GridLayoutTest : public ::testing::TestWithParam<GridCase> {};

TEST_P(GridLayoutTest, HasTheMeshLayoutsTrianglesAndAnswersBitForBit) {
    const GridCase& c = GetParam();
    HeightGrid grid = HillGrid(41, 29, c.north_up, c.east_to_west);
    PunchVoids(grid, c.voids, 7);
    const Layouts l(grid);
    ExpectSameTopology(l);
    EXPECT_EQ(CompareAnswers(l, Walks(l, 11), c.name), 0);
}

INSTANTIATE_TEST_SUITE_P(Rasters, GridLayoutTest,
                         ::testing::Values(GridCase{"north_up", true, false, 0},
                                           GridCase{"south_up", false, false, 0},
                                           GridCase{"east_to_west", true, true, 0},
                                           GridCase{"few_voids", true, false, 0.03},
                                           GridCase{"many_voids_south_up", false, false, 0.25},
                                           GridCase{"mostly_void", true, false, 0.6}),
                         [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(GridLayout, VoidBordersAreCroppedToTheMeshsBounds) {
    // Two void columns on the west, a void row on the north: the footprint (and so the lattice)
    // is the valid samples', as the mesh's.
    HeightGrid grid = HillGrid(12, 9, true);
    for (uint32_t r = 0; r < grid.rows; ++r) grid.heights[size_t{r} * grid.columns] = NAN;
    for (uint32_t r = 0; r < grid.rows; ++r) grid.heights[size_t{r} * grid.columns + 1] = NAN;
    for (uint32_t c = 0; c < grid.columns; ++c) grid.heights[c] = NAN;
    const Layouts l(grid);
    EXPECT_EQ(l.terrain->grid->columns(), 10u);
    EXPECT_EQ(l.terrain->grid->rows(), 8u);
    ExpectSameTopology(l);
    EXPECT_EQ(CompareAnswers(l, Walks(l, 5), "cropped"), 0);
}

TEST(GridLayout, EachCornerOfACellVoidInTurn) {
    for (const bool north_up : {true, false}) {
        for (uint32_t corner = 0; corner < 4; ++corner) {
            HeightGrid grid = HillGrid(4, 4, north_up);
            grid.heights[size_t{1 + corner / 2} * 4 + 1 + corner % 2] = NAN;
            const Layouts l(grid);
            ExpectSameTopology(l);
            EXPECT_EQ(CompareAnswers(l, Walks(l, 3 + corner), "corner"), 0)
                << "corner " << corner << (north_up ? " north-up" : " south-up");
        }
    }
}

TEST(GridLayout, RealSrtmTileWithVoids) {
    // N22W160 (Kauai, SRTM3) has 4,279 void samples: a window around the middle of them.
    const HeightGrid tile = testing::ReadWithGdal(testing::SharedTerrain("dem/N22W160.hgt"));
    std::vector<uint32_t> void_rows;
    for (uint32_t r = 0; r < tile.rows; ++r)
        for (uint32_t c = 0; c < tile.columns; ++c)
            if (std::isnan(tile.at(c, r))) void_rows.push_back(r * tile.columns + c);
    ASSERT_GT(void_rows.size(), 4000u);
    const uint32_t middle = void_rows[void_rows.size() / 2];
    const int size = 240;
    const int col0 = std::clamp(int(middle % tile.columns) - size / 2, 0, int(tile.columns) - size);
    const int row0 = std::clamp(int(middle / tile.columns) - size / 2, 0, int(tile.rows) - size);
    const HeightGrid window =
        testing::ReadWithGdal(testing::SharedTerrain("dem/N22W160.hgt"), col0, row0, size, size);
    const size_t voids = size_t(std::count_if(window.heights.begin(), window.heights.end(),
                                              [](float h) { return std::isnan(h); }));
    EXPECT_GT(voids, 100u);
    const Layouts l(window);
    EXPECT_FALSE(l.terrain->grid->complete());
    ExpectSameTopology(l);
    EXPECT_EQ(CompareAnswers(l, Walks(l, 21, 3000), "N22W160"), 0);
    // 4 bytes a sample: about 2 bytes a triangle (of the cells' two), against the mesh's 31.
    EXPECT_LT(double(l.terrain->grid->MemoryBytes()) / l.terrain->grid->triangle_count(), 2.1);
}

TEST(GridLayout, BundledDefaultTerrain) {
    const GridReadResult asc = ReadAsciiGrid(TERRAIN_DEFAULT_GRID);
    ASSERT_TRUE(asc.ok()) << asc.error;
    const Layouts l(asc.grid);
    EXPECT_TRUE(l.terrain->grid->complete());
    ExpectSameTopology(l);
    EXPECT_EQ(CompareAnswers(l, Walks(l, 9, 2000), "default"), 0);
}

TEST(GridLayout, CostsOneTestOnTheSameTriangleAndOneCellOtherwise) {
    const Layouts l(HillGrid(20, 20, true));
    const auto on_grid = MakeCoreLocator("nas-grid", *l.terrain);
    Session s;
    const LocateResult first = on_grid->Follow(s, {500052.5, 4000151});
    ASSERT_EQ(first.status, LocateStatus::kOk);
    EXPECT_EQ(first.cost.zone, Zone::kIndex);
    EXPECT_EQ(first.cost.node_tests, 1u);
    EXPECT_LE(first.cost.triangle_tests, 2u);
    const LocateResult same = on_grid->Follow(s, {500052.6, 4000151.1});
    EXPECT_EQ(same.triangle, first.triangle);
    EXPECT_EQ(same.cost.zone, Zone::kLastTriangle);
    EXPECT_EQ(same.cost.triangle_tests, 1u);
    const LocateResult far = on_grid->Follow(s, {500152.5, 4000051});
    EXPECT_EQ(far.cost.zone, Zone::kIndex);
    EXPECT_LE(far.cost.triangle_tests, 3u);  // the session's, then one or two in the cell
}

// Blocked areas on both layouts (the same triangles, by their corners): every move that would
// enter or cross one stops where the mesh layout stops it, at the same point and height.
TEST_P(GridLayoutTest, BlockedMovesStopWhereTheMeshLayoutStopsThem) {
    const GridCase& c = GetParam();
    HeightGrid grid = HillGrid(41, 29, c.north_up, c.east_to_west);
    PunchVoids(grid, c.voids, 9);
    MeshInput input = TriangulateGrid(grid);
    // Blocked: three strips of cells and scattered triangles, a tenth of the surface.
    std::mt19937_64 rng(11);
    std::bernoulli_distribution scatter(0.04);
    input.attributes.resize(input.triangles.size());
    for (size_t t = 0; t < input.triangles.size(); ++t) {
        const Vec3& p = input.points[input.triangles[t][0]];
        const double u = (p.x - 500000) / 10;
        const bool strip = (std::fmod(u, 13.0) < 1.0) && std::fmod((p.y - 4000000) / 10, 9.0) > 2;
        input.attributes[t] = TriangleAttributes::Make(strip || scatter(rng), 0);
    }
    BuildResult built = BuildMesh(input);
    ASSERT_TRUE(built.ok()) << built.message;
    Layouts l(grid);
    l.terrain = std::make_unique<Terrain>(Terrain::Make(std::move(built.mesh)));
    l.terrain->grid =
        std::make_shared<const GridSurface>(GridSurface::Build(grid, input.attributes));
    ASSERT_TRUE(l.terrain->grid->has_blocked());
    // The mesh's ids were rebuilt: map the grid's again, and check the blocked bits agree.
    l.mesh_of.clear();
    std::map<CornerKey, TriangleId> by_corners;
    const TriangleMesh& mesh = l.terrain->mesh;
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t) {
        const LatticePoint k[3] = {mesh.corner(t, 0), mesh.corner(t, 1), mesh.corner(t, 2)};
        by_corners[Key(k)] = t;
    }
    const GridSurface& g = *l.terrain->grid;
    size_t blocked = 0;
    for (TriangleId t = 0; t < g.triangle_count(); ++t) {
        if (!g.Exists(t)) continue;
        const TriangleId m = by_corners.at(Key(g.Get(t).corner));
        l.mesh_of[t] = m;
        EXPECT_EQ(g.blocked(t), mesh.blocked(m)) << "grid triangle " << t;
        blocked += g.blocked(t);
    }
    EXPECT_GE(blocked, g.surface_triangle_count() / 20);
    // Walks long enough that each raster meets blocked triangles many times.
    const std::vector<std::vector<Vec2>> walks = Walks(l, 13, 800);
    int stops = 0;
    const auto on_mesh = MakeCoreLocator("nas", *l.terrain);
    for (const auto& walk : walks) {
        Session s;
        for (const Vec2 p : walk) stops += on_mesh->Follow(s, p).status == LocateStatus::kBlocked;
    }
    EXPECT_GT(stops, 100);
    EXPECT_EQ(CompareBlocked(l, walks, c.name), 0);
    // Stored and rebuilt, the bits stay.
    const GridSurface again = GridSurface::FromTables(g.tables());
    for (TriangleId t = 0; t < g.triangle_count(); ++t) ASSERT_EQ(again.blocked(t), g.blocked(t));
}

TEST(GridLayout, RefusesWhatItCannotHold) {
    // A TIN has no grid layout.
    const Terrain tin =
        Terrain::Make(testing::MustBuild(testing::OracleMeshCase("irregular").make()));
    try {
        (void)MakeCoreLocator("nas-grid", tin);
        ADD_FAILURE() << "nas-grid accepted a terrain without a grid layout";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("grid layout"), std::string::npos) << e.what();
    }
    // A mesh with blocked triangles beside a grid without them.
    HeightGrid grid = HillGrid(6, 6, true);
    MeshInput blocked = TriangulateGrid(grid);
    blocked.attributes.assign(blocked.triangles.size(), {});
    blocked.attributes[3] = TriangleAttributes::Make(true, 0);
    Terrain with_blocked = Terrain::Make(testing::MustBuild(blocked));
    with_blocked.grid = std::make_shared<const GridSurface>(GridSurface::Build(grid));
    EXPECT_THROW((void)MakeCoreLocator("nas-grid", with_blocked), std::invalid_argument);
    // Attributes that are not TriangulateGrid's, and blocked bits that name no triangle.
    blocked.attributes.pop_back();
    EXPECT_THROW((void)GridSurface::Build(grid, blocked.attributes), std::invalid_argument);
    GridSurface::Tables tables = GridSurface::Build(grid).tables();
    tables.blocked.assign(1, uint64_t{1} << 60);  // 6 x 6 samples: 50 ids
    EXPECT_THROW((void)GridSurface::FromTables(tables), std::invalid_argument);
    tables.blocked.assign(2, 0);
    EXPECT_THROW((void)GridSurface::FromTables(tables), std::invalid_argument);
    // Placements no lattice holds (a stored pack's tables are checked alike).
    tables.blocked.clear();
    for (const double dx : {0.0, 1e300, double(NAN)}) {
        GridSurface::Tables bad = tables;
        bad.dx = dx;
        EXPECT_THROW((void)GridSurface::FromTables(bad), std::invalid_argument) << dx;
    }
    GridSurface::Tables far = tables;
    far.first_column = UINT32_MAX - 2;  // its columns would run past the u32 range
    EXPECT_THROW((void)GridSurface::FromTables(far), std::invalid_argument);
    GridSurface::Tables inf_height = tables;
    inf_height.heights[7] = INFINITY;
    EXPECT_THROW((void)GridSurface::FromTables(inf_height), std::invalid_argument);
    EXPECT_NO_THROW((void)GridSurface::FromTables(tables));
    // Grids that make no triangle.
    HeightGrid line = HillGrid(5, 1, true);
    EXPECT_THROW((void)GridSurface::Build(line), std::invalid_argument);
    HeightGrid all_void = HillGrid(5, 5, true);
    for (float& h : all_void.heights) h = NAN;
    EXPECT_THROW((void)GridSurface::Build(all_void), std::invalid_argument);
    HeightGrid short_heights = HillGrid(5, 5, true);
    short_heights.heights.pop_back();
    EXPECT_THROW((void)GridSurface::Build(short_heights), std::invalid_argument);
}

}  // namespace
}  // namespace terrain
