// The pack: round trip bit for bit, real terrain in, every corruption named.
#include "terrain/pack.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "gdal_grid.h"
#include "terrain/core_locators.h"
#include "terrain/load_error.h"
#include "terrain/prepare.h"
#include "test_meshes.h"

namespace terrain {
namespace {

namespace fs = std::filesystem;

// A new folder for this test alone: ctest runs tests in parallel, so names carry the test's.
std::string Fresh(const std::string& name) {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    const fs::path dir = fs::path(::testing::TempDir()) /
                         (std::string(test->test_suite_name()) + "." + test->name() + "." + name);
    fs::remove_all(dir);
    return dir.string();
}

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
    meta.epsg = 3875;
    meta.crs_name = "GK21";
    const PackInfo written = WritePack(dir, terrain, meta);
    const OpenedPack opened = OpenPack(dir);
    EXPECT_EQ(opened.info.pack_id, written.pack_id);
    EXPECT_EQ(opened.info.metadata.epsg, 3875);
    EXPECT_EQ(opened.info.metadata.crs_name, "GK21");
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
    EXPECT_EQ(pack.info.metadata.epsg, 26918);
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

}  // namespace
}  // namespace terrain
