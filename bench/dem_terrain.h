// Benchmark terrains of chosen sizes cut, resampled or simplified from one real DEM (any raster
// GDAL opens, read by the loader): DEM grids (a centred window, or the whole raster resampled
// bilinearly when it holds fewer triangles than asked) and TINs (greedy insertion from the whole
// raster, resampled first when it has fewer samples than the TIN has triangles).
#pragma once

#include <cstdint>
#include <string>

#include "terrain/height_grid.h"
#include "terrain/mesh_builder.h"
#include "terrain/raster_reader.h"

namespace terrain::bench {

struct DemSource {
    RasterTerrain raster;  // as read, in the source CRS
    std::string label;     // short name for terrain names (default: the file's stem)
    // Plan coordinates to metres: x_m = (x - origin_x) * scale_x, likewise y. Geographic
    // rasters: a local equirectangular scale (WGS 84 radii of curvature at the raster's centre
    // latitude), origin at the raster's centre; projected rasters: 1, origin 0 (kept as is).
    double origin_x = 0, origin_y = 0, scale_x = 1, scale_y = 1;
    [[nodiscard]] bool scaled() const { return raster.crs.geographic; }
};

// Reads band 1 of `path`. Throws LoadError (the loader's) when it cannot.
[[nodiscard]] DemSource ReadDem(const std::string& path, const std::string& label = "");

struct DemGrid {
    HeightGrid grid;      // in the source CRS
    double resample = 1;  // > 1: bilinear resampling by this factor (finer spacing)
};

// The whole raster resampled bilinearly to `columns` x `rows` samples over the same extent (the
// corner samples stay where they are). A sample next to nodata is nodata.
[[nodiscard]] HeightGrid Resample(const HeightGrid& grid, uint32_t columns, uint32_t rows);

// A DEM grid of about `triangles` triangles (2 (columns - 1) (rows - 1)): a window centred on
// the raster, shaped like the synthetic grids (about 4:3) where the raster allows and else as
// wide as the raster; when even the whole raster holds fewer, the whole raster resampled.
// `resampled` is false and the grid empty when that would be needed and `allow_resample` is not.
[[nodiscard]] DemGrid DemWindow(const DemSource& dem, uint64_t triangles, bool allow_resample,
                                bool& resampled);

// The grid a TIN of `triangles` triangles is simplified from: the whole raster, resampled when
// it has fewer samples than `triangles` (so that the TIN keeps at most about half of them).
[[nodiscard]] DemGrid TinSource(const DemSource& dem, uint64_t triangles, bool allow_resample,
                                bool& resampled);

// `grid` (in the DEM's CRS) with plan coordinates in metres (see DemSource).
[[nodiscard]] HeightGrid InMetres(const DemSource& dem, HeightGrid grid);
// Points of a mesh in the DEM's CRS to metres.
void ToMetres(const DemSource& dem, MeshInput& mesh);

// Writes `grid` (in the DEM's CRS, which the file records) as a Float32 GeoTIFF; nodata is NaN.
// Throws LoadError when GDAL cannot.
void WriteGeoTiff(const HeightGrid& grid, const CrsInfo& crs, const std::string& path);

}  // namespace terrain::bench
