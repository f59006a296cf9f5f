// ReadRaster: a DEM band of any raster GDAL opens (GeoTIFF, SRTM HGT, ESRI ASCII grid, ...).
#pragma once

#include <cstdint>
#include <string>

#include "terrain/crs_info.h"
#include "terrain/height_grid.h"

namespace terrain {

struct RasterTerrain {
    // Sample (c, r) is the centre of pixel (c, r): x0 = gt0 + 0.5 gt1, y0 = gt3 + 0.5 gt5,
    // dx = gt1, dy = gt5, in the raster's CRS. GDAL already shifts the geotransform of
    // pixel-is-point rasters (SRTM HGT, GeoTIFF PixelIsPoint) by half a pixel, so their samples
    // land on the posts (whole degrees for HGT tiles). Heights are stored * scale + offset in
    // crs.vertical_unit, as float: exact for Byte, Int16, UInt16 and Float32 sources and for
    // Int32 values up to 2^24 when scale is 1 and offset 0. NaN marks nodata.
    HeightGrid grid;
    CrsInfo crs;
    std::string source;  // the path read
    // Samples that became NaN: the band's nodata value, and NaN or infinite values.
    uint64_t nodata_samples = 0;
};

// Reads band `band` (1-based) of the raster at `path`. Throws LoadError when GDAL cannot open
// it, the band does not exist, the raster has no geotransform or a rotated or sheared one, or
// it has more than 2^30 samples (the core's mesh limit).
[[nodiscard]] RasterTerrain ReadRaster(const std::string& path, int band = 1);

}  // namespace terrain
