// Seamless mosaics: a real DEM cut into four tiles by GDAL, both ways (tiles that share their
// edge samples, as SRTM's do, and tiles that do not, as pixel-is-point Copernicus tiles), put back
// together as one pack; its heights equal the uncut DEM's pack at every sample and at random
// points, and no point inside the mosaic's footprint is OUTSIDE.
#include "terrain/mosaic.h"

#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "gdal_grid.h"
#include "terrain/load_error.h"
#include "terrain/locators.h"
#include "terrain/prepare.h"

namespace terrain {
namespace {

namespace fs = std::filesystem;

class TempFolder {
  public:
    TempFolder() {
        const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
        path_ = fs::temp_directory_path() /
                ("mosaic_" + std::string(test->name()) + "_" + std::to_string(getpid()));
        fs::remove_all(path_);
        fs::create_directories(path_);
    }
    ~TempFolder() {
        std::error_code ignored;
        fs::remove_all(path_, ignored);
    }
    [[nodiscard]] std::string File(const std::string& name) const {
        return (path_ / name).string();
    }

  private:
    fs::path path_;
};

// The window of `columns` x `rows` samples at (col0, row0) of `source`, as a GeoTIFF (GDAL).
void CutTile(const std::string& source, const std::string& out, int col0, int row0, int columns,
             int rows) {
    testing::TranslateWithGdal(source, out,
                               {"-srcwin", std::to_string(col0), std::to_string(row0),
                                std::to_string(columns), std::to_string(rows), "-of", "GTiff"});
}

PreparedTerrain Prepare(const std::string& input) {
    PrepareOptions options;
    options.input = input;
    return PrepareTerrain(options);
}

struct Counts {
    size_t samples = 0, random = 0, outside = 0;
};

// `mosaic` against `whole` at every sample of `grid` and at `random` points in its footprint.
Counts Compare(const PreparedTerrain& mosaic, const PreparedTerrain& whole, const HeightGrid& grid,
               int random) {
    const std::unique_ptr<Locator> a = MakeLocator("nas", mosaic.terrain);
    const std::unique_ptr<Locator> b = MakeLocator("nas", whole.terrain);
    Counts counts;
    auto check = [&](Vec2 p) {
        Session sa, sb;
        const LocateResult ra = a->Follow(sa, p);
        const LocateResult rb = b->Follow(sb, p);
        EXPECT_EQ(ra.status, rb.status) << p.x << " " << p.y;
        if (ra.status == LocateStatus::kOutside) ++counts.outside;
        if (ra.status == LocateStatus::kOk && rb.status == LocateStatus::kOk) {
            EXPECT_EQ(ra.height, rb.height) << p.x << " " << p.y;
        }
    };
    for (uint32_t r = 0; r < grid.rows; ++r) {
        for (uint32_t c = 0; c < grid.columns; ++c) {
            check({grid.x0 + c * grid.dx, grid.y0 + r * grid.dy});
            ++counts.samples;
        }
    }
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < random; ++i) {
        check({grid.x0 + u(rng) * (grid.columns - 1) * grid.dx,
               grid.y0 + u(rng) * (grid.rows - 1) * grid.dy});
        ++counts.random;
    }
    return counts;
}

TEST(MosaicTest, FourTilesEitherWayMakeTheUncutDemsPackWithNoGapOrSeam) {
    const std::string dem = testing::SharedTerrain("dem/whiteboxR_DEM.tif");  // 237 x 188
    const HeightGrid grid = testing::ReadWithGdal(dem);
    const PreparedTerrain whole = Prepare(dem);
    TempFolder temp;
    struct Cut {
        const char* name;
        int overlap;  // samples the tiles share at their borders
    };
    for (const Cut cut : {Cut{"shared-edges", 1}, Cut{"side-by-side", 0}}) {
        SCOPED_TRACE(cut.name);
        const int mid_c = 118, mid_r = 94;
        const std::string folder = temp.File(cut.name);
        fs::create_directories(folder);
        CutTile(dem, folder + "/a.tif", 0, 0, mid_c + cut.overlap, mid_r + cut.overlap);
        CutTile(dem, folder + "/b.tif", mid_c, 0, 237 - mid_c, mid_r + cut.overlap);
        CutTile(dem, folder + "/c.tif", 0, mid_r, mid_c + cut.overlap, 188 - mid_r);
        CutTile(dem, folder + "/d.tif", mid_c, mid_r, 237 - mid_c, 188 - mid_r);
        const std::vector<std::string> tiles = ExpandRasterInputs({folder});
        ASSERT_EQ(tiles.size(), 4u);
        const MosaicResult mosaic = BuildMosaic(tiles, temp.File(std::string(cut.name) + ".vrt"));
        const PreparedTerrain joined = Prepare(mosaic.vrt_path);
        EXPECT_EQ(joined.terrain.mesh.surface_triangle_count(),
                  whole.terrain.mesh.surface_triangle_count());
        const Counts counts = Compare(joined, whole, grid, 20000);
        EXPECT_EQ(counts.outside, 0u);
        std::printf(
            "mosaic %s: %zu samples and %zu random points equal the uncut DEM's pack, "
            "%zu outside\n",
            cut.name, counts.samples, counts.random, counts.outside);
    }
}

// `command`'s exit status and its output (stdout and stderr).
std::pair<int, std::string> RunCommand(const std::string& command) {
    std::string output;
    FILE* pipe = popen((command + " 2>&1").c_str(), "r");
    if (pipe == nullptr) return {-1, ""};
    char buffer[4096];
    size_t n = 0;
    while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) output.append(buffer, n);
    const int status = pclose(pipe);
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

TEST(MosaicTest, TfPackBuildsAMosaicFromAFolderAGlobOrSeveralFiles) {
    const std::string dem = testing::SharedTerrain("dem/whiteboxR_DEM.tif");
    TempFolder temp;
    const std::string tiles = temp.File("tiles");
    fs::create_directories(tiles);
    CutTile(dem, tiles + "/west.tif", 0, 0, 119, 188);
    CutTile(dem, tiles + "/east.tif", 118, 0, 119, 188);
    for (const std::string& inputs :
         {tiles, "'" + tiles + "/*.tif'", tiles + "/west.tif " + tiles + "/east.tif"}) {
        const std::string pack = temp.File("joined.pack");
        const auto [status, output] =
            RunCommand(std::string(TF_PACK) + " build " + inputs + " -o " + pack);
        EXPECT_EQ(status, 0) << output;
        EXPECT_NE(output.find("mosaic of 2 rasters: " + pack + ".vrt"), std::string::npos)
            << output;
        // 236 x 187 cells of two triangles: the whole DEM, no seam.
        EXPECT_NE(output.find(": 88264 triangles"), std::string::npos) << output;
        const auto [info_status, info] = RunCommand(std::string(TF_PACK) + " info " + pack);
        EXPECT_EQ(info_status, 0) << info;
        EXPECT_NE(info.find("EPSG:26918"), std::string::npos) << info;
        fs::remove_all(pack);
    }
    const auto [status, output] = RunCommand(std::string(TF_PACK) + " build '" + tiles +
                                             "/*.png' -o " + temp.File("none.pack"));
    EXPECT_EQ(status, 1) << output;
    EXPECT_NE(output.find("the pattern matches no file"), std::string::npos) << output;
}

TEST(MosaicTest, InputsThatMakeNoMosaicAreClearErrors) {
    TempFolder temp;
    EXPECT_THROW((void)ExpandRasterInputs({temp.File("none-*.tif")}), LoadError);
    fs::create_directories(temp.File("empty"));
    EXPECT_THROW((void)ExpandRasterInputs({temp.File("empty")}), LoadError);
    // Tiles of two CRSs: refused, naming the tile.
    try {
        (void)BuildMosaic({testing::SharedTerrain("dem/whiteboxR_DEM.tif"),
                           testing::SharedTerrain("dem/pysheds_dem.tif")},
                          temp.File("mixed.vrt"));
        ADD_FAILURE() << "a mosaic of two CRSs was built";
    } catch (const LoadError& e) {
        EXPECT_NE(std::string(e.what()).find("pysheds_dem.tif: its CRS differs"), std::string::npos)
            << e.what();
    }
    // A glob in name order.
    const std::vector<std::string> hgt = ExpandRasterInputs({testing::SharedTerrain("dem/N*.hgt")});
    ASSERT_EQ(hgt.size(), 2u);
    EXPECT_LT(hgt[0], hgt[1]);
}

}  // namespace
}  // namespace terrain
