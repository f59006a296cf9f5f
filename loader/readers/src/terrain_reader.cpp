#include "terrain/terrain_reader.h"

#include <algorithm>
#include <cctype>

#include "gdal_support.h"
#include "input_file.h"
#include "terrain/height_grid.h"
#include "terrain/landxml_reader.h"
#include "terrain/load_error.h"
#include "terrain/obj_reader.h"
#include "terrain/ogr_tin_reader.h"
#include "terrain/ply_reader.h"
#include "terrain/raster_reader.h"

namespace terrain {
namespace {

std::string LowerExtension(const std::string& path) {
    const size_t slash = path.find_last_of('/');
    const size_t dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
    std::string ext = path.substr(dot + 1);
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return ext;
}

}  // namespace

const char* ToString(TerrainFormat format) {
    switch (format) {
        case TerrainFormat::kRaster:
            return "raster";
        case TerrainFormat::kLandXml:
            return "LandXML";
        case TerrainFormat::kObj:
            return "OBJ";
        case TerrainFormat::kOgrTin:
            return "OGR TIN";
        case TerrainFormat::kPly:
            return "PLY";
    }
    return "?";
}

TerrainFormat DetectTerrainFormat(const std::string& path) {
    const std::string ext = LowerExtension(path);
    if (ext == "xml" || ext == "landxml") return TerrainFormat::kLandXml;
    if (ext == "obj") return TerrainFormat::kObj;
    if (ext == "ply") return TerrainFormat::kPly;
    detail::RequireDatasetPath(path);
    detail::EnsureGdalRegistered();
    detail::GdalErrorCapture errors;
    GDALDatasetUniquePtr ds(GDALDataset::Open(
        path.c_str(), GDAL_OF_RASTER | GDAL_OF_VECTOR | GDAL_OF_READONLY | GDAL_OF_VERBOSE_ERROR,
        nullptr, nullptr, nullptr));
    if (!ds)
        throw LoadError(path +
                        ": not LandXML (.xml, .landxml), OBJ (.obj) or PLY (.ply), and GDAL "
                        "cannot open it as a raster or vector dataset" +
                        errors.Suffix());
    // A dataset with raster bands is a DEM even if it has vector layers too (a GeoPackage may).
    if (ds->GetRasterCount() > 0) return TerrainFormat::kRaster;
    if (ds->GetLayerCount() > 0) return TerrainFormat::kOgrTin;
    throw LoadError(path + ": GDAL opens it, but it has neither raster bands nor vector layers");
}

AnyTerrain ReadTerrain(const std::string& path) {
    AnyTerrain out;
    out.format = DetectTerrainFormat(path);
    out.source = path;
    TinTerrain tin;
    switch (out.format) {
        case TerrainFormat::kRaster: {
            RasterTerrain raster = ReadRaster(path);
            out.mesh = TriangulateGrid(raster.grid);
            out.crs = std::move(raster.crs);
            return out;
        }
        case TerrainFormat::kLandXml:
            tin = ReadLandXml(path);
            break;
        case TerrainFormat::kObj:
            tin = ReadObj(path);
            break;
        case TerrainFormat::kOgrTin:
            tin = ReadOgrTin(path);
            break;
        case TerrainFormat::kPly:
            tin = ReadPly(path);
            break;
    }
    out.mesh = std::move(tin.mesh);
    out.crs = std::move(tin.crs);
    return out;
}

MeshInput ReadTerrainMesh(const std::string& path, CrsInfo* crs) {
    AnyTerrain terrain = ReadTerrain(path);
    if (crs != nullptr) *crs = std::move(terrain.crs);
    return std::move(terrain.mesh);
}

}  // namespace terrain
