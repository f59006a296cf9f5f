// ReadTerrain: any terrain file the loader knows, chosen by extension and content.
#pragma once

#include <cstdint>
#include <string>

#include "terrain/crs_info.h"
#include "terrain/mesh_builder.h"

namespace terrain {

enum class TerrainFormat : uint8_t {
    kRaster,   // any raster GDAL opens: ReadRaster, then TriangulateGrid
    kLandXml,  // .xml, .landxml: ReadLandXml (first TIN surface)
    kObj,      // .obj: ReadObj
    kOgrTin,   // a vector dataset GDAL opens (and no raster bands): ReadOgrTin (first layer)
    kPly,      // .ply: ReadPly
};

[[nodiscard]] const char* ToString(TerrainFormat format);

// The format ReadTerrain would use: by extension (case-insensitive) for LandXML, OBJ and PLY,
// else by what GDAL opens the file as. Throws LoadError when neither applies.
[[nodiscard]] TerrainFormat DetectTerrainFormat(const std::string& path);

struct AnyTerrain {
    TerrainFormat format = TerrainFormat::kRaster;
    MeshInput mesh;  // for rasters, TriangulateGrid of band 1 (nodata samples are holes)
    CrsInfo crs;
    std::string source;
};

// Reads `path` in its format (see TerrainFormat). Throws LoadError.
[[nodiscard]] AnyTerrain ReadTerrain(const std::string& path);

// ReadTerrain's mesh; its CRS into *crs when crs is not null.
[[nodiscard]] MeshInput ReadTerrainMesh(const std::string& path, CrsInfo* crs = nullptr);

}  // namespace terrain
