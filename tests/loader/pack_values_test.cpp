// The pack's value checks: corruption that a checksum cannot see, because the checksums were
// recomputed after it (as a buggy writer or a hand-made pack would have them). Each must fail
// OpenPack (with checksums; the lazy mode checks only the manifest and headers) and VerifyPack
// with a message that names the file and the fault. And no file that is not a regular one may
// make an open block.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <future>
#include <limits>
#include <random>
#include <thread>

#include "pack_test_support.h"
#include "terrain/pack.h"
#include "terrain/prepare.h"
#include "test_meshes.h"

namespace terrain {
namespace {

namespace fs = std::filesystem;

using testing::Fresh;

bool Contains(const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
}

class PackValues : public ::testing::Test {
  protected:
    void SetUp() override { Write(false); }
    void Write(bool blocked) {
        dir_ = Fresh("values.pack");
        MeshInput in = testing::IrregularInput(40, 40, 10, 0, 0, 0.25, 7);
        if (blocked) testing::BlockSome(in, 0.05, 3);
        BuildResult built = BuildMesh(in, {.reorder = true, .shard_size = 120});
        ASSERT_TRUE(built.ok()) << built.message;
        const Terrain terrain = Terrain::Make(std::move(built.mesh));
        ASSERT_GT(terrain.mesh.shards().size(), 2u);
        (void)WritePack(dir_, terrain, {});
        ASSERT_TRUE(VerifyPack(dir_).empty());
    }
    std::string File(const std::string& name) const { return (fs::path(dir_) / name).string(); }

    // OpenPack with checksums and VerifyPack both fail naming `file` and `fault`; the lazy open
    // fails too when `lazy_too` (a manifest or header fault), else it opens.
    void ExpectRefused(const std::string& file, const std::string& fault, bool lazy_too) const {
        for (const bool verify : {true, false}) {
            try {
                (void)OpenPack(dir_, {.verify_checksums = verify});
                if (verify || lazy_too) ADD_FAILURE() << "opened a pack with " << fault;
            } catch (const PackError& e) {
                const std::string what = e.what();
                EXPECT_TRUE(verify || lazy_too) << "the lazy open checks only headers: " << what;
                EXPECT_TRUE(Contains(what, file)) << what;
                EXPECT_TRUE(Contains(what, fault)) << what;
            }
        }
        const std::vector<std::string> faults = VerifyPack(dir_);
        ASSERT_EQ(faults.size(), 1u);
        EXPECT_TRUE(Contains(faults[0], file)) << faults[0];
        EXPECT_TRUE(Contains(faults[0], fault)) << faults[0];
    }
    // Sets the attribute byte of the shard's `local`-th triangle.
    void RewriteShard(uint32_t shard, uint32_t local, uint8_t bits) const {
        const MeshShard s = ReadPackInfo(dir_).shards.at(shard).shard;
        testing::RewriteShardPayload(dir_, shard, [&](std::string& payload) {
            payload.at(size_t{s.vertex_count} * sizeof(MeshVertex) +
                       size_t{s.triangle_count} * sizeof(TriangleRecord) + local) =
                static_cast<char>(bits);
        });
    }
    void EditManifest(const std::function<void(PackInfo&)>& edit) const {
        testing::RewriteManifest(dir_, edit);
    }
    std::string dir_;
};

TEST_F(PackValues, NanHeightIsRefusedNamingTheShardAndVertex) {
    testing::SetVertexHeight(dir_, 0, 17, std::numeric_limits<float>::quiet_NaN());
    ExpectRefused("shard-00000.tfp", "shard-00000.tfp: vertex 17 has a non-finite height (nan)",
                  false);
}

TEST_F(PackValues, InfiniteHeightInALaterShardIsRefused) {
    const PackInfo info = ReadPackInfo(dir_);
    const uint32_t v = info.shards[2].shard.first_vertex + 3;
    testing::SetVertexHeight(dir_, 2, v, -std::numeric_limits<float>::infinity());
    ExpectRefused("shard-00002.tfp",
                  "vertex " + std::to_string(v) + " has a non-finite height (-inf)", false);
}

TEST_F(PackValues, LatticeCoordinateBeyondTheLimitIsRefused) {
    testing::RewriteShardPayload(dir_, 1, [](std::string& payload) {
        const int32_t x = TriangleMesh::kLatticeLimit + 1;
        std::memcpy(payload.data() + 5 * sizeof(MeshVertex), &x, sizeof x);
    });
    const uint32_t v = ReadPackInfo(dir_).shards[1].shard.first_vertex + 5;
    ExpectRefused("shard-00001.tfp",
                  "vertex " + std::to_string(v) + " lies at lattice position (536870913", false);
}

TEST_F(PackValues, VertexOutsideTheBoundsIsRefused) {
    // On the lattice, but far outside the footprint the bounds describe.
    testing::RewriteShardPayload(dir_, 0, [](std::string& payload) {
        const int32_t y = TriangleMesh::kLatticeLimit;
        std::memcpy(payload.data() + 2 * sizeof(MeshVertex) + 4, &y, sizeof y);
    });
    ExpectRefused("shard-00000.tfp", "vertex 2 at (", false);
    ExpectRefused("shard-00000.tfp", "lies outside the manifest's bounds", false);
}

TEST_F(PackValues, TriangleNamingAVertexOutOfRangeIsNamed) {
    testing::RewriteShardPayload(dir_, 1, [&](std::string& payload) {
        const PackInfo info = ReadPackInfo(dir_);
        const size_t at = size_t{info.shards[1].shard.vertex_count} * sizeof(MeshVertex) +
                          4 * sizeof(TriangleRecord) + 4;  // triangle 4's second corner
        const uint32_t v = info.vertex_count + 7;
        std::memcpy(payload.data() + at, &v, sizeof v);
    });
    const PackInfo info = ReadPackInfo(dir_);
    ExpectRefused("shard-00001.tfp",
                  "triangle " + std::to_string(info.shards[1].shard.first_triangle + 4) +
                      " names vertex " + std::to_string(info.vertex_count + 7) + ", out of range",
                  false);
}

TEST_F(PackValues, BadQuantumIsRefusedAtEveryOpen) {
    for (const double q :
         {std::nan(""), 0.0, -0.25, 3.0, std::ldexp(1.0, -1074), double{INFINITY}}) {
        Write(false);
        EditManifest([&](PackInfo& info) { info.frame.quantum = q; });
        ExpectRefused("manifest.tfp", "is not a finite, positive power of two", true);
    }
}

TEST_F(PackValues, NonFiniteOriginBoundsAndShardGridAreRefused) {
    struct Case {
        std::function<void(PackInfo&)> edit;
        std::string fault;
    };
    const Case cases[] = {
        {[](PackInfo& i) { i.frame.origin_x = INFINITY; }, "the lattice origin x is inf"},
        {[](PackInfo& i) { i.bounds.max_y = std::nan(""); }, "are not finite"},
        {[](PackInfo& i) { std::swap(i.bounds.min_x, i.bounds.max_x); },
         "minimum exceeds their maximum"},
        {[](PackInfo& i) { i.bounds.max_x = i.bounds.min_x + 1e20; },
         "outside the lattice's range"},
        {[](PackInfo& i) { i.mean_edge_length = -1; }, "the mean edge length is -1"},
        {[](PackInfo& i) { i.mean_edge_length = std::nan(""); }, "the mean edge length is nan"},
        {[](PackInfo& i) { i.shard_size = INFINITY; }, "the shard size is inf"},
        {[](PackInfo& i) { i.shard_origin.y = std::nan(""); }, "the shard grid's origin y is nan"},
        {[](PackInfo& i) { i.metadata.crs.scale = std::nan(""); }, "the vertical scale is nan"},
        {[](PackInfo& i) { i.metadata.crs.epsg = -4326; }, "EPSG code -4326 is not one"},
        {[](PackInfo& i) { i.index_file = "../index.tfp"; },
         "'../index.tfp' is not a file name in the pack's folder"},
    };
    for (const Case& c : cases) {
        Write(false);
        EditManifest(c.edit);
        ExpectRefused("manifest.tfp", c.fault, true);
    }
}

TEST_F(PackValues, BlockedBitsMustAgreeWithTheManifest) {
    // has_blocked false, one triangle blocked: locators would skip its path checks.
    RewriteShard(1, 9, TriangleAttributes::kBlockedBit);
    const uint32_t t = ReadPackInfo(dir_).shards[1].shard.first_triangle + 9;
    ExpectRefused("manifest.tfp",
                  "the manifest says no triangle is blocked, but 1 are (the first is triangle " +
                      std::to_string(t) + ", in shard-00001.tfp)",
                  false);

    Write(false);
    EditManifest([](PackInfo& info) { info.has_blocked = true; });
    ExpectRefused("manifest.tfp", "the manifest says some triangles are blocked, but none is",
                  false);

    Write(true);  // a pack with blocked triangles is fine as it is
    EXPECT_TRUE(ReadPackInfo(dir_).has_blocked);
    EXPECT_TRUE(VerifyPack(dir_).empty());
}

TEST_F(PackValues, ReservedHeaderBytesMustBeZero) {
    testing::PatchBytes(File("shard-00001.tfp"), 50, "\x01");
    ExpectRefused("shard-00001.tfp", "the header's reserved bytes (48..63) are not zero", true);
    Write(false);
    testing::PatchBytes(File("index.tfp"), 100, "x");
    ExpectRefused("index.tfp", "byte 100 of the header page is not zero", true);
    Write(false);
    testing::PatchBytes(File("manifest.tfp"), 4095, "x");
    ExpectRefused("manifest.tfp", "byte 4095 of the header page is not zero", true);
}

TEST_F(PackValues, InvalidUtf8InTheManifestIsACorruptPack) {
    EditManifest([](PackInfo& info) { info.metadata.crs.wkt = "GEOGCS[\"R\xE9seau\"]"; });
    ExpectRefused("manifest.tfp", "the CRS WKT is not valid UTF-8", true);
    // The message itself stays valid UTF-8: the bad byte is shown escaped.
    try {
        (void)ReadPackInfo(dir_);
        ADD_FAILURE();
    } catch (const PackError& e) {
        EXPECT_TRUE(IsValidUtf8(e.what()));
        EXPECT_TRUE(Contains(e.what(), "R\\xE9seau")) << e.what();
    }
    Write(false);
    EditManifest([](PackInfo& info) { info.metadata.source_name = "h\xE4me.asc"; });
    ExpectRefused("manifest.tfp", "the source name is not valid UTF-8", true);
}

TEST_F(PackValues, WritePackRefusesMetadataThatIsNotUtf8) {
    const Terrain terrain = OpenPack(dir_).terrain;
    PackMetadata meta;
    meta.crs.name = "R\xE9seau";
    try {
        (void)WritePack(Fresh("other.pack"), terrain, meta);
        ADD_FAILURE() << "wrote a pack with a Latin-1 CRS name";
    } catch (const PackError& e) {
        EXPECT_TRUE(Contains(e.what(), "the CRS name is not valid UTF-8")) << e.what();
    }
}

TEST_F(PackValues, IndexOffTheLatticeIsRefused) {
    testing::RewriteIndexPayload(dir_, [](std::string& payload) {
        const int64_t min_x = INT64_MIN / 2;
        std::memcpy(payload.data(), &min_x, sizeof min_x);
    });
    ExpectRefused("index.tfp", "does not lie on the lattice", true);
}

TEST_F(PackValues, IndexWithTrailingBytesIsRefused) {
    testing::RewriteIndexPayload(dir_, [](std::string& payload) { payload += "1234"; });
    ExpectRefused("index.tfp", "unexpected bytes after the index's last list", true);
}

TEST_F(PackValues, IndexSeedThatDoesNotHoldItsCellIsAVerifyFault) {
    // A seed is a valid triangle id (so the pack opens), but not the one under the cell's centre:
    // GridIndex::Find would start its walk there and trust it.
    testing::RewriteIndexPayload(dir_, [](std::string& payload) {
        uint32_t nx = 0, ny = 0;
        std::memcpy(&nx, payload.data() + 24, 4);
        std::memcpy(&ny, payload.data() + 28, 4);
        const size_t cells = 40;  // after the header fields and the cell count
        for (uint32_t c = 0; c < nx * ny; ++c) {
            uint32_t v = 0;
            std::memcpy(&v, payload.data() + cells + 4 * c, 4);
            if (v == 0x7fffffffu || (v & 0x80000000u) != 0) continue;
            v = v == 0 ? 1 : 0;
            std::memcpy(payload.data() + cells + 4 * c, &v, 4);
            return;
        }
        FAIL() << "no seeded cell";
    });
    EXPECT_NO_THROW((void)OpenPack(dir_));
    const std::vector<std::string> faults = VerifyPack(dir_);
    ASSERT_FALSE(faults.empty());
    EXPECT_TRUE(Contains(faults[0], "index.tfp: cell (")) << faults[0];
    EXPECT_TRUE(Contains(faults[0], "which does not hold the cell's centre")) << faults[0];
}

// What a fuzzer does, with the checksums kept right so that the parsers and the value checks see
// the damage: every mutation opens or gives a PackError, and never crashes (run it under
// TERRAIN_SANITIZE to see reads out of bounds), in both modes and in VerifyPack.
TEST_F(PackValues, RandomDamageUnderValidChecksumsOpensOrIsAPackError) {
    std::mt19937_64 rng(20240607);
    const auto damage = [&](std::string& bytes) {
        const int edits = 1 + int(rng() % 4);
        for (int i = 0; i < edits && !bytes.empty(); ++i) {
            const size_t at = rng() % bytes.size();
            switch (rng() % 4) {
                case 0:
                    bytes[at] = static_cast<char>(rng());
                    break;
                case 1:
                    bytes[at] = static_cast<char>(0xFF);
                    break;
                case 2:
                    bytes.resize(at);
                    break;
                default:
                    bytes.insert(at, std::string(1 + rng() % 9, static_cast<char>(rng())));
            }
        }
    };
    const auto try_all = [&](const std::string& what, int round) {
        for (const bool verify : {true, false}) {
            try {
                (void)OpenPack(dir_, {.verify_checksums = verify});
            } catch (const PackError&) {
            } catch (const std::exception& e) {
                ADD_FAILURE() << what << " round " << round << ": not a PackError: " << e.what();
            }
        }
        (void)VerifyPack(dir_);
    };
    const std::string pristine = dir_ + ".pristine";
    fs::remove_all(pristine);
    fs::copy(dir_, pristine);
    const auto restore = [&] {
        fs::remove_all(dir_);
        fs::copy(pristine, dir_);
    };
    for (int round = 0; round < 40; ++round) {
        restore();
        testing::RewriteManifestBytes(dir_, damage);
        try_all("manifest", round);
        restore();
        testing::RewriteIndexPayload(dir_, damage);
        try_all("index", round);
        restore();
        testing::RewriteShardPayload(dir_, uint32_t(rng() % 3), [&](std::string& payload) {
            for (int i = 0; i < 8; ++i) payload[rng() % payload.size()] = static_cast<char>(rng());
        });
        try_all("shard", round);
    }
}

TEST_F(PackValues, AShortFileWhosePayloadSizeWrapsAroundIsTruncated) {
    // 4096 + (2^64 - 3996) wraps to 100: a 100-byte manifest or index "matched" its header,
    // and its payload was then checksummed past the end of the buffer.
    for (const std::string name : {"manifest.tfp", "index.tfp"}) {
        Write(false);
        const std::string path = File(name);
        fs::resize_file(path, 100);
        const uint64_t wrapping = ~uint64_t{0} - 3995;
        testing::PatchBytes(path, 24, std::string(reinterpret_cast<const char*>(&wrapping), 8));
        ExpectRefused(name, "truncated or padded", true);
    }
}

TEST(PackShards, AShardThatOwnsNoVertexPadsWithARealOne) {
    // A coarse TIN over many small shards: some shards hold triangles all of whose corners
    // belong to earlier shards. The last such shard's padding named a vertex past the last one,
    // so tf-pack wrote a pack that OpenPack refused ("names vertex 356352, out of range").
    PreparedTerrain prepared =
        PrepareTerrain({.input = TERRAIN_DEFAULT_GRID, .tin_triangles = 500, .shard_size = 2000});
    const MeshTables& t = prepared.terrain.mesh.tables();
    bool empty_shard = false;
    for (const MeshShard& s : t.shards) empty_shard = empty_shard || s.vertex_count == 0;
    EXPECT_TRUE(empty_shard) << "the case this test is about";
    for (uint32_t i = 0; i < t.triangle_count; ++i)
        for (uint32_t v : t.triangles[i].v) ASSERT_LT(v, t.vertex_count) << "triangle " << i;
    const std::string dir = Fresh("coarse.pack");
    (void)WritePack(dir, prepared.terrain, prepared.metadata);
    EXPECT_NO_THROW((void)OpenPack(dir));
    EXPECT_TRUE(VerifyPack(dir).empty());
}

// Runs `open` on a thread, failing the test when it has not returned within a few seconds; a
// FIFO's open() blocks until a writer comes, so on a timeout the test opens `fifo` for writing
// and closes it, which ends the block (the open then sees an empty file).
std::string OpenErrorWithin(const std::string& fifo, const std::function<void()>& open) {
    std::packaged_task<std::string()> task([&] {
        try {
            open();
        } catch (const PackError& e) {
            return std::string(e.what());
        }
        return std::string("opened");
    });
    std::future<std::string> result = task.get_future();
    std::thread thread(std::move(task));
    if (result.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
        ADD_FAILURE() << "the open blocked on the FIFO " << fifo;
        const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
        if (fd >= 0) ::close(fd);
    }
    thread.join();
    return result.get();
}

TEST_F(PackValues, FifoInPlaceOfTheManifestOrAShardIsRefusedWithoutBlocking) {
    for (const std::string name : {"manifest.tfp", "shard-00001.tfp", "index.tfp"}) {
        Write(false);
        const std::string path = File(name);
        fs::remove(path);
        ASSERT_EQ(mkfifo(path.c_str(), 0600), 0);
        for (const bool verify : {true, false}) {
            const std::string error =
                OpenErrorWithin(path, [&] { (void)OpenPack(dir_, {.verify_checksums = verify}); });
            EXPECT_EQ(error, path + " is not a regular file (a FIFO)");
        }
        const std::string error =
            OpenErrorWithin(path, [&] { throw PackError(VerifyPack(dir_).at(0)); });
        EXPECT_EQ(error, path + " is not a regular file (a FIFO)");
    }
}

TEST_F(PackValues, FolderInPlaceOfAShardIsRefused) {
    fs::remove(File("shard-00002.tfp"));
    fs::create_directory(File("shard-00002.tfp"));
    ExpectRefused("shard-00002.tfp", "is not a regular file (a folder)", true);
}

TEST(FileChecksum, RefusesAFifoWithoutBlocking) {
    const std::string path = Fresh("input.fifo");
    ASSERT_EQ(mkfifo(path.c_str(), 0600), 0);
    const std::string error = OpenErrorWithin(path, [&] { (void)FileChecksum(path); });
    EXPECT_EQ(error, path + " is not a regular file (a FIFO)");
}

}  // namespace
}  // namespace terrain

namespace terrain {
namespace {

// Every file of the pack in `dir` relabelled as format `version` (the header's u32 at byte 8).
void RelabelVersion(const std::string& dir, uint32_t version) {
    std::string bytes(sizeof version, '\0');
    std::memcpy(bytes.data(), &version, sizeof version);
    for (const auto& entry : fs::directory_iterator(dir)) {
        testing::PatchBytes(entry.path().string(), 8, bytes);
    }
}

TEST(PackVersions, DatumFootprintAndLoneSamplesRoundTripAndOlderPacksStillOpen) {
    const std::string dir = Fresh("versions.pack");
    BuildResult built = BuildMesh(testing::IrregularInput(20, 20, 10, 0, 0, 0.25, 3),
                                  {.reorder = true, .shard_size = 1e9});
    ASSERT_TRUE(built.ok()) << built.message;
    const Terrain terrain = Terrain::Make(std::move(built.mesh));
    PackMetadata meta;
    meta.crs.vertical_datum = "EGM2008 height";
    meta.has_footprint = true;
    meta.footprint = {1, 2, 30, 40};
    meta.lone_samples = {1, 40, 0.5, -0.25, {{3, 1, 12.5f}, {7, 1, -4}, {2, 9, 100}}};
    (void)WritePack(dir, terrain, meta);
    const PackInfo written = ReadPackInfo(dir);
    EXPECT_EQ(written.format_version, kPackFormatVersion);
    EXPECT_EQ(written.metadata.crs.vertical_datum, "EGM2008 height");
    EXPECT_TRUE(written.metadata.has_footprint);
    EXPECT_EQ(written.metadata.footprint.max_y, 40);
    const LoneSamples& lone = written.metadata.lone_samples;
    ASSERT_EQ(lone.samples.size(), 3u);
    EXPECT_EQ(lone.dy, -0.25);
    EXPECT_EQ(lone.HeightAt({1 + 7 * 0.5, 40 - 0.25}), -4.0f);
    EXPECT_EQ(lone.HeightAt({1 + 2 * 0.5, 40 - 9 * 0.25}), 100.0f);
    EXPECT_FALSE(lone.HeightAt({1 + 2 * 0.5 + 1e-3, 40 - 9 * 0.25}).has_value());
    EXPECT_FALSE(lone.HeightAt({1 + 4 * 0.5, 40 - 0.25}).has_value());
    EXPECT_EQ(written.layout, PackLayout::kMesh);

    // Version 3: the manifest without version 4's layout and grid entry (a layout byte, four
    // u32 and four doubles of placement, an empty file name, its size and checksum).
    const size_t layout_bytes = 1 + 4 * 4 + 4 * 8 + 4 + 8 + 8;
    testing::RewriteManifestBytes(
        dir, [&](std::string& payload) { payload.resize(payload.size() - layout_bytes); });
    RelabelVersion(dir, 3);
    EXPECT_EQ(ReadPackInfo(dir).layout, PackLayout::kMesh);
    EXPECT_EQ(ReadPackInfo(dir).metadata.lone_samples.samples.size(), 3u);
    EXPECT_EQ(OpenPack(dir).terrain.mesh.surface_triangle_count(),
              terrain.mesh.surface_triangle_count());

    // Out of order: a reader refuses it.
    const size_t lone_bytes = 4 * sizeof(double) + sizeof(uint64_t) + 3 * 12;
    testing::RewriteManifestBytes(dir, [&](std::string& payload) {
        const float h = 1;
        std::memcpy(payload.data() + payload.size() - 12, "\0\0\0\0\0\0\0\0", 8);
        std::memcpy(payload.data() + payload.size() - 4, &h, 4);
    });
    try {
        (void)ReadPackInfo(dir);
        ADD_FAILURE() << "lone samples out of order opened";
    } catch (const PackError& e) {
        EXPECT_TRUE(Contains(e.what(), "lone samples are not sorted")) << e.what();
    }

    // Version 2: the manifest without the lone samples.
    testing::RewriteManifestBytes(
        dir, [&](std::string& payload) { payload.resize(payload.size() - lone_bytes); });
    RelabelVersion(dir, 2);
    EXPECT_EQ(ReadPackInfo(dir).metadata.crs.vertical_datum, "EGM2008 height");
    EXPECT_TRUE(ReadPackInfo(dir).metadata.lone_samples.samples.empty());

    // Version 1: without version 2's fields either (the datum's u32 length and bytes, the
    // footprint's u8 and four f64).
    testing::RewriteManifestBytes(dir, [&](std::string& payload) {
        payload.resize(payload.size() - 1 - 4 * sizeof(double));  // the footprint
        ASSERT_TRUE(payload.ends_with(meta.crs.vertical_datum)) << "not version 2's layout";
        payload.resize(payload.size() - meta.crs.vertical_datum.size() - sizeof(uint32_t));
    });
    RelabelVersion(dir, 1);
    const OpenedPack opened = OpenPack(dir);
    EXPECT_EQ(opened.info.format_version, 1u);
    EXPECT_EQ(opened.info.metadata.crs.vertical_datum, "");
    EXPECT_FALSE(opened.info.metadata.has_footprint);
    EXPECT_EQ(opened.terrain.mesh.triangle_count(), terrain.mesh.triangle_count());

    RelabelVersion(dir, kPackFormatVersion + 1);
    try {
        (void)ReadPackInfo(dir);
        ADD_FAILURE() << "a version " << kPackFormatVersion + 1 << " pack opened";
    } catch (const PackError& e) {
        EXPECT_TRUE(Contains(e.what(), "reads versions 1 to 4")) << e.what();
    }
}

}  // namespace
}  // namespace terrain
