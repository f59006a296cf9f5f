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

// The default memory budget: half of this machine's physical memory (sysconf), or of the
// process's cgroup memory limit (a container's) when that is lower.
[[nodiscard]] uint64_t DefaultMemoryBudget();

// "12 GiB", "380 MiB", "512 bytes": a size for people, three significant digits.
[[nodiscard]] std::string FormatBytes(double bytes);

struct RasterReadOptions {
    int band = 1;  // 1-based
    // Bytes the caller may spend on this raster; 0: DefaultMemoryBudget(). A raster whose
    // declared size would need more is refused before anything is allocated (a tiny sparse
    // GeoTIFF may declare 2^30 samples).
    uint64_t max_memory_bytes = 0;
    // What the caller needs per sample at its peak, reading included (PrepareTerrain's build
    // needs about 380); 0: reading alone (the float heights and the read buffer).
    double bytes_per_sample = 0;
    // What the memory is for, in the message: "would need about 380 GiB to build".
    std::string purpose = "read";
};

// Reads band `band` (1-based) of the raster at `path`. Throws LoadError when GDAL cannot open
// it (or it is a FIFO, socket or device), the band does not exist, the raster has no
// geotransform or one that is rotated, sheared or unusable (zero or non-finite pixel sizes, an
// extent whose coordinates are not finite or exceed 1e15 units, pixels too small for the
// coordinates' precision), it has more than 2^30 samples (the core's mesh limit), or it would
// need more memory than the budget.
[[nodiscard]] RasterTerrain ReadRaster(const std::string& path, const RasterReadOptions& options);
[[nodiscard]] RasterTerrain ReadRaster(const std::string& path, int band = 1);

}  // namespace terrain
