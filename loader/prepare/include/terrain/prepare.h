// PrepareTerrain: any terrain input tf-pack accepts, read, simplified or triangulated, marked,
// sharded and indexed: what tf-pack writes into a pack and what the server serves from --terrain.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include "terrain/locator.h"
#include "terrain/mesh_builder.h"
#include "terrain/pack.h"

namespace terrain {

struct PrepareOptions {
    std::string input{};  // a raster GDAL opens, LandXML, OBJ or an OGR TIN
    int band = 1;         // rasters
    // Rasters only: simplify into a TIN by greedy insertion, to this vertical error (source
    // units) and/or this many triangles; both 0 keeps every sample (the grid's diagonal rule).
    double tin_max_error = 0;
    uint64_t tin_triangles = 0;
    std::string blocked_polygons{};  // OGR polygon layer: triangles whose centroid is inside
    std::string blocked_mask{};      // raster: non-zero under the centroid
    std::string materials{};         // raster: class id under the centroid
    double shard_size = 0;           // source-CRS units; 0: about 2^20 triangles a shard
    // Called at the start of each stage ("reading", "triangulating", ...), for progress.
    std::function<void(std::string_view stage)> progress{};
};

struct PreparedTerrain {
    Terrain terrain;
    PackMetadata metadata;
    BuildReport report;
    double tin_max_error = 0, tin_rms_error = 0;  // when simplified: against the raster
};

// Throws LoadError (the readers') for input that cannot be read or is not a terrain.
[[nodiscard]] PreparedTerrain PrepareTerrain(const PrepareOptions& options);

}  // namespace terrain
