#include "terrain/mosaic.h"

#include <gdal_priv.h>
#include <gdal_utils.h>
#include <glob.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <system_error>

#include "terrain/load_error.h"

namespace terrain {
namespace {

bool OpensAsRaster(const std::string& path) {
    return GDALIdentifyDriver(path.c_str(), nullptr) != nullptr;
}

std::vector<std::string> Glob(const std::string& pattern) {
    glob_t found{};
    std::vector<std::string> paths;
    if (glob(pattern.c_str(), 0, nullptr, &found) == 0) {
        for (size_t i = 0; i < found.gl_pathc; ++i) paths.emplace_back(found.gl_pathv[i]);
    }
    globfree(&found);
    std::sort(paths.begin(), paths.end());
    return paths;
}

}  // namespace

std::vector<std::string> ExpandRasterInputs(const std::vector<std::string>& inputs) {
    GDALAllRegister();
    std::vector<std::string> tiles;
    for (const std::string& input : inputs) {
        std::error_code error;
        if (std::filesystem::is_directory(input, error)) {
            std::vector<std::string> found;
            for (const auto& entry : std::filesystem::directory_iterator(input, error)) {
                const std::string path = entry.path().string();
                // Sidecars (.prj, .aux.xml, .tfw) are not rasters of their own.
                if (entry.is_regular_file() && OpensAsRaster(path)) found.push_back(path);
            }
            if (found.empty()) throw LoadError(input + ": no raster GDAL opens in this folder");
            std::sort(found.begin(), found.end());
            tiles.insert(tiles.end(), found.begin(), found.end());
        } else if (input.find_first_of("*?[") != std::string::npos &&
                   !std::filesystem::exists(input, error)) {
            const std::vector<std::string> found = Glob(input);
            if (found.empty()) throw LoadError(input + ": the pattern matches no file");
            tiles.insert(tiles.end(), found.begin(), found.end());
        } else {
            tiles.push_back(input);
        }
    }
    return tiles;
}

MosaicResult BuildMosaic(const std::vector<std::string>& tiles, const std::string& vrt_path) {
    GDALAllRegister();
    if (tiles.empty()) throw LoadError(vrt_path + ": a mosaic needs at least one raster");
    std::vector<GDALDatasetUniquePtr> opened;
    std::vector<GDALDatasetH> handles;
    const OGRSpatialReference* first_crs = nullptr;
    for (const std::string& tile : tiles) {
        GDALDatasetUniquePtr ds(GDALDataset::Open(tile.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
        if (!ds) {
            std::error_code error;
            throw LoadError(tile + (std::filesystem::exists(tile, error)
                                        ? ": GDAL cannot open it as a raster (a mosaic tile)"
                                        : ": no such file (a mosaic tile)"));
        }
        const OGRSpatialReference* crs = ds->GetSpatialRef();
        if (first_crs == nullptr) {
            first_crs = crs;
        } else if ((crs == nullptr) != (first_crs == nullptr) ||
                   (crs != nullptr && !crs->IsSame(first_crs))) {
            throw LoadError(tile + ": its CRS differs from " + tiles.front() +
                            "'s: a mosaic's tiles share one CRS (reproject with gdalwarp first)");
        }
        handles.push_back(GDALDataset::ToHandle(ds.get()));
        opened.push_back(std::move(ds));
    }
    char** argv = nullptr;
    // gdalbuildvrt refuses tiles of different band counts or types unless told otherwise.
    argv = CSLAddString(argv, "-strict");
    GDALBuildVRTOptions* options = GDALBuildVRTOptionsNew(argv, nullptr);
    CSLDestroy(argv);
    int failed = 0;
    GDALDatasetH vrt = GDALBuildVRT(vrt_path.c_str(), static_cast<int>(handles.size()),
                                    handles.data(), nullptr, options, &failed);
    GDALBuildVRTOptionsFree(options);
    if (vrt == nullptr || failed != 0) {
        const std::string why = CPLGetLastErrorMsg();
        if (vrt != nullptr) GDALClose(vrt);
        throw LoadError(vrt_path + ": GDAL cannot build the mosaic" +
                        (why.empty() ? "" : ": " + why));
    }
    GDALClose(vrt);  // writes the VRT file
    return {vrt_path, tiles};
}

}  // namespace terrain
