// The pack: round trip bit for bit, real terrain in, every corruption named.
#include "terrain/pack.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "gdal_grid.h"
#include "pack_test_support.h"
#include "terrain/core_locators.h"
#include "terrain/grid_surface.h"
#include "terrain/height_grid.h"
#include "terrain/load_error.h"
#include "terrain/prepare.h"
#include "test_meshes.h"

namespace terrain {
namespace {

namespace fs = std::filesystem;

using testing::Fresh;

Terrain ShardedTerrain(MeshInput input, double shard_size) {
    BuildResult built = BuildMesh(input, {.reorder = true, .shard_size = shard_size});
    if (!built.ok()) throw std::runtime_error(built.message);
    return Terrain::Make(std::move(built.mesh));
}

// Every table entry equal, and every locator's answers on random walks equal bit for bit.
void ExpectSameTerrain(const Terrain& a, const Terrain& b) {
    const MeshTables &x = a.mesh.tables(), &y = b.mesh.tables();
    ASSERT_EQ(x.vertex_count, y.vertex_count);
    ASSERT_EQ(x.triangle_count, y.triangle_count);
    EXPECT_EQ(x.surface_triangle_count, y.surface_triangle_count);
    EXPECT_EQ(std::memcmp(x.vertices, y.vertices, size_t{x.vertex_count} * sizeof(MeshVertex)), 0);
    EXPECT_EQ(
        std::memcmp(x.triangles, y.triangles, size_t{x.triangle_count} * sizeof(TriangleRecord)),
        0);
    EXPECT_EQ(std::memcmp(x.attributes, y.attributes, x.triangle_count), 0);
    EXPECT_EQ(x.frame.quantum, y.frame.quantum);
    EXPECT_EQ(x.frame.origin_x, y.frame.origin_x);
    EXPECT_EQ(x.has_blocked, y.has_blocked);
    EXPECT_EQ(x.mean_edge_length, y.mean_edge_length);
    ASSERT_EQ(x.shards.size(), y.shards.size());
    const GridIndexTables ia = a.index.Tables(), ib = b.index.Tables();
    EXPECT_EQ(ia.cells, ib.cells);
    EXPECT_EQ(ia.border_items, ib.border_items);
    std::mt19937_64 rng(9);
    for (const std::string& name : CoreLocatorNames()) {
        if (name == "brute") continue;
        const auto la = MakeCoreLocator(name, a), lb = MakeCoreLocator(name, b);
        for (double ratio : {0.1, 1.0, 30.0}) {
            const auto walk = testing::RandomWaypointWalk(
                a.mesh.bounds(), ratio * a.mesh.mean_edge_length(), 400, rng);
            Session sa, sb;
            for (const Vec2 p : walk) {
                const LocateResult ra = la->Follow(sa, p), rb = lb->Follow(sb, p);
                ASSERT_EQ(ra.status, rb.status);
                ASSERT_EQ(ra.triangle, rb.triangle);
                if (ra.status == LocateStatus::kOk) {
                    ASSERT_EQ(ra.height, rb.height);  // bit for bit
                }
            }
        }
    }
}

TEST(Pack, RoundTripsBitForBit) {
    MeshInput in = testing::IrregularInput(60, 50, 10, 21530214.0, 6782504.0, 0.25, 4);
    testing::BlockSome(in, 0.03, 5);
    const Terrain terrain = ShardedTerrain(in, 150);
    ASSERT_GT(terrain.mesh.shards().size(), 4u);
    const std::string dir = Fresh("roundtrip.pack");
    PackMetadata meta;
    meta.source_name = "synthetic";
    meta.crs.epsg = 3875;
    meta.crs.name = "GK21";
    const PackInfo written = WritePack(dir, terrain, meta);
    const OpenedPack opened = OpenPack(dir);
    EXPECT_EQ(opened.info.pack_id, written.pack_id);
    EXPECT_EQ(opened.info.metadata.crs.epsg, 3875);
    EXPECT_EQ(opened.info.metadata.crs.name, "GK21");
    ExpectSameTerrain(terrain, opened.terrain);
    EXPECT_TRUE(VerifyPack(dir).empty());
    // Without checksums (a pack larger than memory): the same tables, read as they are used.
    ExpectSameTerrain(terrain, OpenPack(dir, {.verify_checksums = false}).terrain);
}

TEST(Pack, ShardedMeshesAgreeWithTheOracle) {
    // Padding between shards must be invisible: the oracle over the padded mesh.
    for (const testing::MeshCase& c : testing::OracleMeshCases()) {
        const Terrain terrain = ShardedTerrain(c.make(), 97);
        const TriangleMesh& mesh = terrain.mesh;
        uint64_t ids = 0;
        for (const MeshShard& s : mesh.shards()) {
            EXPECT_EQ(s.first_triangle, ids);
            EXPECT_EQ(s.first_triangle % TriangleMesh::kShardAlignment, 0u);
            ids += s.triangle_count;
        }
        EXPECT_EQ(ids, mesh.triangle_count());
        std::mt19937_64 rng(3);
        for (const char* name : {"nas", "nas-zones", "grid-index"}) {
            const auto locator = MakeCoreLocator(name, terrain);
            for (double ratio : {0.25, 4.0, 40.0}) {
                const auto walk = testing::RandomWaypointWalk(
                    mesh.bounds(), ratio * mesh.mean_edge_length(), 150, rng);
                EXPECT_EQ(testing::CompareWithOracle(*locator, walk, c.name + " sharded"), 0);
            }
            EXPECT_EQ(testing::CompareWithOracle(*locator, testing::SpecialPoints(mesh, 300, rng),
                                                 c.name + " sharded special"),
                      0);
        }
    }
}

TEST(Pack, RealDemHeightsAreTheRastersOwnAtGridPoints) {
    const std::string path = testing::SharedTerrain("dem/whiteboxR_DEM.tif");
    PreparedTerrain prepared = PrepareTerrain({.input = path, .shard_size = 4000});
    const std::string dir = Fresh("whitebox.pack");
    (void)WritePack(dir, prepared.terrain, prepared.metadata);
    const OpenedPack pack = OpenPack(dir);
    EXPECT_EQ(pack.info.metadata.crs.epsg, 26918);
    EXPECT_EQ(pack.info.metadata.source_name, "whiteboxR_DEM.tif");
    EXPECT_EQ(pack.info.metadata.source_checksum, FileChecksum(path));
    EXPECT_EQ(prepared.report.flipped_orientation, 0u);
    ExpectSameTerrain(prepared.terrain, pack.terrain);
    const HeightGrid grid = testing::ReadWithGdal(path);
    NasLocator nas(pack.terrain);
    Session s;
    for (uint32_t r = 0; r < grid.rows; r += 3)
        for (uint32_t c = 0; c < grid.columns; c += 3) {
            const LocateResult res = nas.Follow(s, {grid.x0 + c * grid.dx, grid.y0 + r * grid.dy});
            ASSERT_EQ(res.status, LocateStatus::kOk);
            ASSERT_EQ(res.height, double(grid.at(c, r))) << c << ", " << r;
        }
}

TEST(Pack, RealTinAtLargeEastingsAndRasterWithVoids) {
    for (const char* name : {"tin/InfraModel_M3_Terrain.mm.xml", "dem/N22W160.hgt"}) {
        PreparedTerrain prepared = PrepareTerrain({.input = testing::SharedTerrain(name)});
        const std::string dir = Fresh("real.pack");
        (void)WritePack(dir, prepared.terrain, prepared.metadata);
        ExpectSameTerrain(prepared.terrain, OpenPack(dir).terrain);
    }
}

TEST(Pack, PrepareRejectsBadInputWithItsName) {
    EXPECT_THROW((void)PrepareTerrain({.input = "/nonexistent/dem.tif"}), LoadError);
    try {
        (void)PrepareTerrain({.input = testing::SharedTerrain("tin/InfraModel_M3_Terrain.mm.xml"),
                              .tin_triangles = 1000});
        ADD_FAILURE() << "a TIN cannot be simplified as a raster";
    } catch (const LoadError& e) {
        EXPECT_NE(std::string(e.what()).find("TIN already"), std::string::npos) << e.what();
    }
}

// Corruption: each case's message names the file and the fault.
class PackCorruption : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = Fresh("corrupt.pack");
        terrain_ = std::make_unique<Terrain>(
            ShardedTerrain(testing::IrregularInput(40, 40, 10, 0, 0, 0.25, 7), 120));
        (void)WritePack(dir_, *terrain_, {});
    }
    std::string Shard(int i) const {
        return (fs::path(dir_) / ("shard-0000" + std::to_string(i) + ".tfp")).string();
    }
    void ExpectOpenFails(const std::string& file, const std::string& fault) const {
        for (const bool verify : {true, false}) {
            try {
                (void)OpenPack(dir_, {.verify_checksums = verify});
                if (fault.find("checksum") != std::string::npos && !verify) continue;
                ADD_FAILURE() << "opened a pack with " << fault;
            } catch (const PackError& e) {
                const std::string what = e.what();
                EXPECT_NE(what.find(fs::path(file).filename().string()), std::string::npos) << what;
                EXPECT_NE(what.find(fault), std::string::npos) << what;
            }
        }
        const auto faults = VerifyPack(dir_);
        ASSERT_EQ(faults.size(), 1u);
        EXPECT_NE(faults[0].find(fault), std::string::npos) << faults[0];
    }
    static void FlipByte(const std::string& path, uint64_t offset) {
        std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
        f.seekg(static_cast<std::streamoff>(offset));
        char c = 0;
        f.read(&c, 1);
        c = static_cast<char>(c ^ 0x5a);
        f.seekp(static_cast<std::streamoff>(offset));
        f.write(&c, 1);
    }
    std::string dir_;
    std::unique_ptr<Terrain> terrain_;
};

TEST_F(PackCorruption, TruncatedShard) {
    fs::resize_file(Shard(1), fs::file_size(Shard(1)) - 100);
    ExpectOpenFails(Shard(1), "truncated");
}

TEST_F(PackCorruption, FlippedByteInATable) {
    FlipByte(Shard(2), 4096 + 1000);
    ExpectOpenFails(Shard(2), "checksum mismatch");
}

TEST_F(PackCorruption, WrongFormatVersion) {
    FlipByte(Shard(0), 8);  // the version field follows the 8-byte magic
    ExpectOpenFails(Shard(0), "format version");
}

TEST_F(PackCorruption, MissingShard) {
    fs::remove(Shard(3));
    ExpectOpenFails(Shard(3), "missing shard");
}

TEST_F(PackCorruption, CorruptedManifest) {
    const std::string manifest = (fs::path(dir_) / "manifest.tfp").string();
    FlipByte(manifest, 4096 + 20);
    ExpectOpenFails(manifest, "manifest is corrupted");
}

TEST_F(PackCorruption, NoManifest) {
    const std::string manifest = (fs::path(dir_) / "manifest.tfp").string();
    fs::remove(manifest);
    ExpectOpenFails(manifest, "no manifest");
}

TEST_F(PackCorruption, ShardOfAnotherPack) {
    const std::string other = Fresh("other.pack");
    (void)WritePack(other, ShardedTerrain(testing::IrregularInput(40, 40, 10, 0, 0, 0.25, 8), 120),
                    {});
    fs::copy_file(fs::path(other) / "shard-00001.tfp", Shard(1),
                  fs::copy_options::overwrite_existing);
    try {
        (void)OpenPack(dir_);
        ADD_FAILURE() << "opened a pack with a foreign shard";
    } catch (const PackError& e) {
        const std::string what = e.what();
        EXPECT_TRUE(what.find("another pack") != std::string::npos ||
                    what.find("wrong size") != std::string::npos ||
                    what.find("truncated") != std::string::npos)
            << what;
    }
}

TEST_F(PackCorruption, CorruptedIndex) {
    const std::string index = (fs::path(dir_) / "index.tfp").string();
    FlipByte(index, 4096 + 40);
    ExpectOpenFails(index, "checksum mismatch");
}

TEST(Pack, RewritingAPackLeavesAnOpenOneIntact) {
    const std::string dir = Fresh("rewrite.pack");
    const Terrain first = ShardedTerrain(testing::IrregularInput(40, 40, 10, 0, 0, 0.25, 1), 90);
    (void)WritePack(dir, first, {});
    const OpenedPack opened = OpenPack(dir);
    // A smaller terrain into the same folder, as a rebuild would: fewer shards.
    const Terrain second = ShardedTerrain(testing::IrregularInput(10, 10, 10, 0, 0, 0.25, 2), 1000);
    (void)WritePack(dir, second, {});
    ExpectSameTerrain(first, opened.terrain);  // still mapped from the old files' inodes
    const OpenedPack reopened = OpenPack(dir);
    EXPECT_EQ(reopened.info.shards.size(), second.mesh.shards().size());
    EXPECT_FALSE(fs::exists(fs::path(dir) / "shard-00001.tfp"));
    EXPECT_TRUE(VerifyPack(dir).empty());
}

TEST(Pack, WritingAnUnshardedMeshIsRefused) {
    const Terrain terrain =
        Terrain::Make(testing::MustBuild(testing::IrregularInput(8, 8, 10, 0, 0, 0.25, 1)));
    EXPECT_THROW((void)WritePack(Fresh("unsharded.pack"), terrain, {}), PackError);
}

// The grid layout: a raster's samples (and blocked bits) alone, reopened bit for bit, with
// every fault named.
class GridLayoutPack : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = Fresh("grid.pack");
        // A blocked strip, so that the bits are in the file too.
        const std::string mask = Fresh("mask.asc");
        const GridReadResult asc = ReadAsciiGrid(TERRAIN_DEFAULT_GRID);
        ASSERT_TRUE(asc.ok()) << asc.error;
        std::ofstream m(mask);
        const HeightGrid& g = asc.grid;
        m << "ncols " << g.columns << "\nnrows " << g.rows << "\nxllcenter " << g.x0
          << "\nyllcenter " << g.y0 + (g.rows - 1) * g.dy << "\ncellsize " << g.dx << "\n";
        for (uint32_t r = 0; r < g.rows; ++r) {
            for (uint32_t c = 0; c < g.columns; ++c) m << (c >= 100 && c < 104 ? 1 : 0) << ' ';
            m << '\n';
        }
        m.close();
        PrepareOptions options;
        options.input = TERRAIN_DEFAULT_GRID;
        options.layout = PackLayout::kGrid;
        options.blocked_mask = mask;
        prepared_ = PrepareTerrain(options);
        info_ = WritePack(dir_, prepared_.terrain, prepared_.metadata);
    }
    std::string Grid() const { return (fs::path(dir_) / "grid.tfp").string(); }
    void ExpectOpenFails(const std::string& fault) const {
        try {
            (void)OpenPack(dir_);
            ADD_FAILURE() << "opened a grid pack with " << fault;
        } catch (const PackError& e) {
            EXPECT_NE(std::string(e.what()).find(fault), std::string::npos) << e.what();
        }
        const auto faults = VerifyPack(dir_);
        ASSERT_EQ(faults.size(), 1u);
        EXPECT_NE(faults[0].find(fault), std::string::npos) << faults[0];
    }
    std::string dir_;
    PreparedTerrain prepared_;
    PackInfo info_;
};

TEST_F(GridLayoutPack, RoundTripsTheSamplesAndBlockedBitsBitForBit) {
    EXPECT_EQ(info_.layout, PackLayout::kGrid);
    EXPECT_TRUE(info_.has_blocked);
    EXPECT_TRUE(info_.shards.empty());
    EXPECT_FALSE(fs::exists(fs::path(dir_) / "index.tfp"));
    const OpenedPack opened = OpenPack(dir_);
    ASSERT_TRUE(opened.terrain.grid_only());
    EXPECT_EQ(opened.info.pack_id, info_.pack_id);
    const GridSurface& a = *prepared_.terrain.grid;
    const GridSurface& b = *opened.terrain.grid;
    const GridSurface::Tables ta = a.tables(), tb = b.tables();
    EXPECT_EQ(std::memcmp(ta.heights.data(), tb.heights.data(), ta.heights.size() * 4), 0);
    EXPECT_EQ(ta.blocked, tb.blocked);
    size_t blocked = 0;
    for (TriangleId t = 0; t < b.triangle_count(); ++t) blocked += b.blocked(t);
    EXPECT_EQ(blocked, 4u * 2 * (a.rows() - 1));  // four columns of cells
    // 4 bytes a sample and a bit a triangle: about 2.2 bytes a triangle.
    EXPECT_LT(opened.terrain.BytesPerTriangle(), 2.2);
    EXPECT_TRUE(VerifyPack(dir_).empty());
    // The same answers, blocked moves included.
    const auto la = MakeCoreLocator("nas-grid", prepared_.terrain);
    const auto lb = MakeCoreLocator("nas-grid", opened.terrain);
    std::mt19937_64 rng(4);
    int blocked_moves = 0;
    for (double ratio : {0.1, 1.0, 30.0}) {
        const auto walk =
            testing::RandomWaypointWalk(a.bounds(), ratio * a.mean_edge_length(), 400, rng);
        Session sa, sb;
        for (const Vec2 p : walk) {
            const LocateResult ra = la->Follow(sa, p), rb = lb->Follow(sb, p);
            ASSERT_EQ(ra.status, rb.status);
            ASSERT_EQ(ra.triangle, rb.triangle);
            ASSERT_TRUE(ra.height == rb.height || (std::isnan(ra.height) && std::isnan(rb.height)));
            blocked_moves += ra.status == LocateStatus::kBlocked;
        }
    }
    EXPECT_GT(blocked_moves, 10);
}

TEST_F(GridLayoutPack, FlippedSampleIsAChecksumMismatch) {
    std::fstream f(Grid(), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(4096 + 1000);
    f.write("\x5a", 1);
    f.close();
    ExpectOpenFails("checksum mismatch");
}

TEST_F(GridLayoutPack, TruncatedGrid) {
    fs::resize_file(Grid(), fs::file_size(Grid()) - 8);
    ExpectOpenFails("truncated");
}

TEST_F(GridLayoutPack, ManifestThatDoesNotMatchItsGrid) {
    testing::RewriteManifest(dir_, [](PackInfo& info) { info.surface_triangle_count -= 2; });
    ExpectOpenFails("does not match the manifest");
    testing::RewriteManifest(dir_, [](PackInfo& info) {
        info.surface_triangle_count += 2;
        info.grid.columns += 1;  // the file then holds too few samples
    });
    ExpectOpenFails("bytes of samples");
}

TEST(GridLayoutPrepare, LayoutsArePickedAndRefusedWithTheWayOut) {
    PrepareOptions options;
    options.input = TERRAIN_DEFAULT_GRID;
    options.layout = std::nullopt;
    EXPECT_TRUE(PrepareTerrain(options).terrain.grid_only());
    options.layout = PackLayout::kMesh;
    EXPECT_FALSE(PrepareTerrain(options).terrain.grid_only());
    // Materials and TINs need the mesh: picked by default, refused when the grid is asked for.
    options.materials = TERRAIN_DEFAULT_GRID;
    options.layout = std::nullopt;
    EXPECT_FALSE(PrepareTerrain(options).terrain.grid_only());
    options.layout = PackLayout::kGrid;
    try {
        (void)PrepareTerrain(options);
        ADD_FAILURE() << "a grid layout with materials";
    } catch (const LoadError& e) {
        EXPECT_NE(std::string(e.what()).find("--layout mesh"), std::string::npos) << e.what();
    }
    options.materials.clear();
    options.tin_triangles = 5000;
    options.layout = std::nullopt;
    EXPECT_FALSE(PrepareTerrain(options).terrain.grid_only());
}

}  // namespace
}  // namespace terrain
