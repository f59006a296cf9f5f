// libFuzzer target: ESRI ASCII grids through both readers that take them (the core's own, which
// the server uses for its bundled terrain, and GDAL's driver through ReadRaster, from memory),
// rasters of any GDAL format through ReadRaster, and OGR TINs (GeoJSON) through ReadOgrTin; then
// TriangulateGrid and BuildMesh on what they accept. The first byte picks the path. Readers may
// fail only with their own errors.
#include <cpl_vsi.h>
#include <gdal.h>

#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_support.h"
#include "gdal_support.h"
#include "terrain/height_grid.h"
#include "terrain/load_error.h"
#include "terrain/mesh_builder.h"
#include "terrain/ogr_tin_reader.h"
#include "terrain/raster_reader.h"

namespace {

// An in-memory GDAL file holding `bytes` (GDAL opens /vsimem/ paths like files).
class MemoryFile {
  public:
    MemoryFile(const std::string& path, std::string_view bytes) : path_(path) {
        VSIFCloseL(VSIFileFromMemBuffer(path_.c_str(),
                                        reinterpret_cast<GByte*>(const_cast<char*>(bytes.data())),
                                        static_cast<vsi_l_offset>(bytes.size()), FALSE));
    }
    ~MemoryFile() { VSIUnlink(path_.c_str()); }
    [[nodiscard]] const std::string& path() const { return path_; }

  private:
    std::string path_;
};

// A budget far below libFuzzer's RSS limit: a raster that declares more is refused up front.
constexpr uint64_t kBudget = 256u << 20;
// Grids beyond this many samples are read but not triangulated and built: the mesh builder's
// work grows with them (milliseconds at 10,000 samples) and tin_readers fuzzes it already.
constexpr uint64_t kMaxBuiltSamples = 2048;

// GDAL probes every registered driver at each open; fuzzing needs only those of the inputs here
// (the rest are GDAL's own code, fuzzed by OSS-Fuzz), so the others go.
void KeepOnlyTheDriversFuzzed() {
    terrain::detail::EnsureGdalRegistered();  // the readers' own registration, so it does not run
                                              // again
    for (int i = GDALGetDriverCount() - 1; i >= 0; --i) {
        const GDALDriverH driver = GDALGetDriver(i);
        const std::string name = GDALGetDriverShortName(driver);
        if (name != "GTiff" && name != "AAIGrid" && name != "SRTMHGT" && name != "GeoJSON" &&
            name != "MEM") {
            GDALDeregisterDriver(driver);
            GDALDestroyDriver(driver);
        }
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace terrain;
    static const bool drivers_kept = (KeepOnlyTheDriversFuzzed(), true);
    (void)drivers_kept;
    if (size < 1) return 0;
    const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
    MeshInput mesh;
    switch (data[0] % 4) {
        case 0: {  // the core's ESRI ASCII grid reader
            GridReadResult grid = ReadAsciiGrid(fuzz::WriteInput("input.asc", bytes));
            if (!grid.ok()) return 0;
            if (uint64_t{grid.grid.columns} * grid.grid.rows > kMaxBuiltSamples) return 0;
            mesh = TriangulateGrid(grid.grid);
            break;
        }
        case 1:    // GDAL's AAIGrid driver
        case 2: {  // any raster GDAL recognises (the bytes decide)
            const MemoryFile file(data[0] % 4 == 1 ? "/vsimem/input.asc" : "/vsimem/input.tif",
                                  bytes);
            RasterReadOptions options;
            options.max_memory_bytes = kBudget;
            try {
                const RasterTerrain raster = ReadRaster(file.path(), options);
                if (uint64_t{raster.grid.columns} * raster.grid.rows > kMaxBuiltSamples) return 0;
                mesh = TriangulateGrid(raster.grid);
            } catch (const LoadError&) {
                return 0;
            }
            break;
        }
        default: {  // an OGR TIN, GeoJSON
            const MemoryFile file("/vsimem/input.geojson", bytes);
            try {
                mesh = ReadOgrTin(file.path()).mesh;
            } catch (const LoadError&) {
                return 0;
            }
            break;
        }
    }
    (void)BuildMesh(mesh);
    return 0;
}
