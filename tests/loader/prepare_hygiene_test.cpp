// PrepareTerrain on input that is fine to read but not fine to build: rasters that declare more
// than memory holds, unusable geotransforms, side files that miss the terrain, names and CRS
// text that are not UTF-8.
#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "terrain/load_error.h"
#include "terrain/pack.h"
#include "terrain/prepare.h"
#include "terrain/raster_reader.h"
#include "terrain/text_safety.h"

namespace terrain {
namespace {

namespace fs = std::filesystem;

bool Contains(const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
}

std::string Temp(const std::string& name) {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    return (fs::path(::testing::TempDir()) /
            (std::string(test->test_suite_name()) + "." + test->name() + "." + name))
        .string();
}

std::string LoadErrorOf(const std::function<void()>& f) {
    try {
        f();
    } catch (const LoadError& e) {
        return e.what();
    }
    ADD_FAILURE() << "no LoadError";
    return "";
}

// A Float32 GeoTIFF of `columns` x `rows` with geotransform `gt`: written in full when `values`
// has every sample, else left sparse (SPARSE_OK: no block is written, so the file stays tiny
// whatever size it declares).
std::string WriteTiff(const std::string& path, int columns, int rows, const double (&gt)[6],
                      const std::vector<float>& values = {}) {
    static const bool registered = [] {
        GDALAllRegister();
        return true;
    }();
    (void)registered;
    const char* const options[] = {"SPARSE_OK=TRUE", "TILED=YES", nullptr};
    GDALDatasetUniquePtr ds(GetGDALDriverManager()->GetDriverByName("GTiff")->Create(
        path.c_str(), columns, rows, 1, GDT_Float32, const_cast<char**>(options)));
    EXPECT_TRUE(ds) << path;
    double copy[6];
    std::memcpy(copy, gt, sizeof copy);
    ds->SetGeoTransform(copy);
    if (values.size() == size_t(columns) * size_t(rows)) {
        std::vector<float> data = values;
        EXPECT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, columns, rows, data.data(),
                                                 columns, rows, GDT_Float32, 0, 0, nullptr),
                  CE_None);
    }
    return path;
}

// A 4 x 4 DEM of 10-unit cells from (x0, y0) (the upper-left corner), heights 0..15.
std::string SmallDem(const std::string& path, double x0 = 1000, double y0 = 2000) {
    std::vector<float> heights(16);
    for (size_t i = 0; i < heights.size(); ++i) heights[i] = float(i);
    return WriteTiff(path, 4, 4, {x0, 10, 0, y0, 0, -10}, heights);
}

long PeakRssMiB() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return usage.ru_maxrss / 1024;  // KiB on Linux
}

// The process's peak resident memory may grow by at most `mib` from here on: a reader that
// allocated what a huge raster declares would raise it by gigabytes. (Relative, so that tests
// run before it in the same process, which may have peaked higher, do not count.)
class PeakGrowth {
  public:
    PeakGrowth() : start_(PeakRssMiB()) {}
    [[nodiscard]] long mib() const { return PeakRssMiB() - start_; }

  private:
    long start_;
};

TEST(PrepareBudget, ASparseTiffDeclaringAGigasampleIsRefusedBeforeAnyAllocation) {
    const PeakGrowth peak;
    const std::string path = WriteTiff(Temp("huge.tif"), 32768, 32768, {0, 1, 0, 0, 0, -1});
    ASSERT_LT(fs::file_size(path), 2u << 20);  // a tiny file...
    const std::string message = LoadErrorOf([&] { (void)PrepareTerrain({.input = path}); });
    // ... that declares 2^30 samples: 380 B each to build.
    EXPECT_TRUE(Contains(message, path + ": 32768 x 32768 samples (1.07e+09) would need about "
                                         "380 GiB to build, over the memory budget of "))
        << message;
    EXPECT_TRUE(Contains(message, FormatBytes(double(DefaultMemoryBudget())))) << message;
    EXPECT_TRUE(Contains(message, "half of this machine's memory")) << message;
    // Refused from the header: the process never held the 4 GiB of heights.
    EXPECT_LT(peak.mib(), 200) << message;

    const std::string explicit_budget = LoadErrorOf(
        [&] { (void)PrepareTerrain({.input = path, .max_memory_bytes = uint64_t{12} << 30}); });
    EXPECT_TRUE(Contains(explicit_budget, "over the memory budget of 12 GiB (--max-memory)"))
        << explicit_budget;
    EXPECT_LT(peak.mib(), 200);
}

TEST(PrepareBudget, ReadingAloneAndSideRastersHaveTheirOwnEstimate) {
    const PeakGrowth peak;
    const std::string path = WriteTiff(Temp("wide.tif"), 8192, 8192, {0, 1, 0, 0, 0, -1});
    // 2^26 samples: 256 MiB of heights and a 32 MiB row buffer.
    const std::string message =
        LoadErrorOf([&] { (void)ReadRaster(path, {.max_memory_bytes = 100 << 20}); });
    EXPECT_TRUE(Contains(message,
                         "8192 x 8192 samples (6.71e+07) would need about 288 MiB to "
                         "read, over the memory budget of 100 MiB (--max-memory)"))
        << message;
    // A mask read within the build's budget.
    const std::string dem = SmallDem(Temp("dem.tif"), 0, 0);
    const std::string mask = LoadErrorOf([&] {
        (void)PrepareTerrain({.input = dem, .blocked_mask = path, .max_memory_bytes = 100 << 20});
    });
    EXPECT_TRUE(Contains(mask, path + ": 8192 x 8192 samples")) << mask;
    EXPECT_LT(peak.mib(), 200);
}

TEST(PrepareBudget, ARasterWithinTheBudgetBuilds) {
    const std::string dem = SmallDem(Temp("dem.tif"));
    // 16 samples at 380 B: 6080 bytes.
    EXPECT_NO_THROW((void)PrepareTerrain({.input = dem, .max_memory_bytes = 6080}));
    const std::string message =
        LoadErrorOf([&] { (void)PrepareTerrain({.input = dem, .max_memory_bytes = 6079}); });
    EXPECT_TRUE(Contains(message, "4 x 4 samples (16) would need about 5.94 KiB to build"))
        << message;
}

}  // namespace
}  // namespace terrain

namespace terrain {
namespace {

TEST(PrepareGeotransform, AHugePixelSizeIsNamedAsTheUsersMistake) {
    const std::string path = WriteTiff(Temp("dem.tif"), 1000, 1000, {0, 1e300, 0, 0, 0, -1e300});
    const std::string message = LoadErrorOf([&] { (void)PrepareTerrain({.input = path}); });
    EXPECT_EQ(message, path +
                           ": pixel size 1e+300 x 1e+300 makes the raster 1e+303 units wide: "
                           "not a usable geotransform");
}

TEST(PrepareGeotransform, EveryUnusableGeotransformSaysSo) {
    struct Case {
        double gt[6];
        std::string fault;
    };
    // A VRT states its geotransform as text, so it can hold what a GeoTIFF cannot (zero, NaN).
    const auto vrt = [](const std::string& path, const double(&gt)[6]) {
        std::ofstream out(path);
        out << "<VRTDataset rasterXSize=\"1000\" rasterYSize=\"1000\"><GeoTransform>";
        for (int i = 0; i < 6; ++i) out << (i ? ", " : "") << gt[i];
        out << "</GeoTransform><VRTRasterBand dataType=\"Float32\" band=\"1\"/></VRTDataset>\n";
        return path;
    };
    const Case cases[] = {
        {{0, 0, 0, 0, 0, -1}, "pixel size 0 x 1 is zero: not a usable geotransform"},
        {{0, 1, 0, 0, 0, 1e13}, "pixel size 1 x 1e+13 makes the raster 1e+16 units high"},
        {{1e300, 1, 0, 0, 0, -1},
         "the raster spans x 1e+300 .. 1e+300, y -1e+03 .. 0: "
         "coordinates beyond 1e+15 units: not a usable geotransform"},
        {{std::nan(""), 1, 0, 0, 0, -1}, "origin (nan, 0), pixel size 1 x 1 has a non-finite term"},
        {{0, INFINITY, 0, 0, 0, -1}, "has a non-finite term: not a usable geotransform"},
        {{5e8, 1e-9, 0, 0, 0, -1e-9},
         "pixel size 1e-09 x 1e-09 is too small for coordinates near 5e+08"},
    };
    for (const Case& c : cases) {
        const std::string path = vrt(Temp("dem.vrt"), c.gt);
        const std::string message = LoadErrorOf([&] { (void)ReadRaster(path); });
        EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
        EXPECT_TRUE(Contains(message, c.fault)) << message;
    }
}

TEST(PrepareCoordinates, TinCoordinatesBeyondAnyTerrainAreNamed) {
    const std::string path = Temp("far.obj");
    std::ofstream(path) << "v 0 0 0\nv 1e300 0 1\nv 0 1e300 2\nf 1 2 3\n";
    const std::string message = LoadErrorOf([&] { (void)PrepareTerrain({.input = path}); });
    EXPECT_EQ(message, path +
                           ": non-finite point: point 1 lies at (1e+300, 0), beyond the 1e15 "
                           "units a terrain's coordinates may reach");
}

TEST(PrepareCoordinates, HeightsBeyondAFloatAreRefusedNotStoredAsInfinity) {
    // 1e39 is a finite double but an infinite float: the pack would have held inf.
    const std::string path = Temp("tall.obj");
    std::ofstream(path) << "v 0 0 0\nv 1 0 1e39\nv 0 1 2\nf 1 2 3\n";
    const std::string message = LoadErrorOf([&] { (void)PrepareTerrain({.input = path}); });
    EXPECT_TRUE(Contains(message, "point 1 has height 1e+39, beyond a float's range")) << message;
}

}  // namespace
}  // namespace terrain

namespace terrain {
namespace {

TEST(PrepareSideFiles, AMaskThatMissesTheTerrainFailsAndOneThatCoversPartOfItWarns) {
    const std::string dem = SmallDem(Temp("dem.tif"));  // x 1000..1040, y 1960..2000
    const std::string far =
        WriteTiff(Temp("far.tif"), 4, 4, {0, 10, 0, 40, 0, -10}, std::vector<float>(16, 1));
    const std::string message =
        LoadErrorOf([&] { (void)PrepareTerrain({.input = dem, .blocked_mask = far}); });
    EXPECT_TRUE(Contains(message, far + ": the blocked-area mask covers x 0 .. 40, y 0 .. 40, "
                                        "which does not overlap the terrain (x 1005 .. 1035, "
                                        "y 1965 .. 1995)"))
        << message;
    const std::string classes =
        LoadErrorOf([&] { (void)PrepareTerrain({.input = dem, .materials = far}); });
    EXPECT_TRUE(Contains(classes, far + ": the class raster covers")) << classes;

    // The western half of the terrain.
    const std::string half =
        WriteTiff(Temp("half.tif"), 2, 4, {1000, 10, 0, 2000, 0, -10}, std::vector<float>(8, 1));
    std::vector<std::string> warnings;
    const PreparedTerrain prepared =
        PrepareTerrain({.input = dem, .blocked_mask = half, .warning = [&](std::string_view w) {
                            warnings.emplace_back(w);
                        }});
    EXPECT_TRUE(prepared.terrain.mesh.has_blocked());
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_TRUE(Contains(warnings[0], half + " covers 9 of the terrain's 18 triangles; the "
                                             "others stay as they were (not blocked)"))
        << warnings[0];
}

}  // namespace
}  // namespace terrain

namespace terrain {
namespace {

const char* kGrid =
    "ncols 3\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 10\n1 2 3\n4 5 6\n7 8 9\n";

TEST(PrepareUtf8, ALatinOneFileNameIsEscapedIntoThePackAndServesAsUtf8) {
    const std::string dir = Temp("latin1");
    fs::create_directories(dir);
    const std::string path = (fs::path(dir) / "h\xE4me.asc").string();  // Latin-1 ä
    std::ofstream(path) << kGrid;
    const std::string mask = (fs::path(dir) / "m\xE4sk.asc").string();
    std::ofstream(mask) << kGrid;
    PreparedTerrain prepared = PrepareTerrain({.input = path, .blocked_mask = mask});
    EXPECT_EQ(prepared.metadata.source_name, "h\\xE4me.asc");
    EXPECT_TRUE(Contains(prepared.metadata.build_options, "blocked_mask=m\\xE4sk.asc"))
        << prepared.metadata.build_options;
    const std::string pack = (fs::path(dir) / "p.pack").string();
    (void)WritePack(pack, prepared.terrain, prepared.metadata);
    const OpenedPack opened = OpenPack(pack);
    EXPECT_EQ(opened.info.metadata.source_name, "h\\xE4me.asc");
    EXPECT_TRUE(IsValidUtf8(opened.info.metadata.build_options));
}

TEST(PrepareUtf8, ACrsDefinitionThatIsNotUtf8IsRefusedAtBuild) {
    const std::string path = Temp("grid.asc");
    std::ofstream(path) << kGrid;
    // An ESRI .prj beside it, written in Latin-1 (as older Windows tools do).
    std::ofstream(fs::path(path).replace_extension(".prj"))
        << "GEOGCS[\"R\xE9seau g\xE9od\xE9sique\",DATUM[\"D_WGS_1984\",SPHEROID[\"WGS_1984\","
           "6378137.0,298.257223563]],PRIMEM[\"Greenwich\",0.0],UNIT[\"Degree\","
           "0.0174532925199433]]";
    const std::string message = LoadErrorOf([&] { (void)PrepareTerrain({.input = path}); });
    EXPECT_TRUE(Contains(message, path + ": the CRS ")) << message;
    EXPECT_TRUE(Contains(message, " the file gives is not valid UTF-8")) << message;
    EXPECT_TRUE(Contains(message, "R\\xE9seau")) << message;
    EXPECT_TRUE(IsValidUtf8(message));
}

}  // namespace
}  // namespace terrain
