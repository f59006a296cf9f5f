// Many raster tiles as one input: a GDAL VRT mosaic of them, which PrepareTerrain reads like any
// raster. The mosaic is one grid, so its mesh has no gap, crack or double cover along the tiles'
// borders: tiles that share their edge samples (SRTM) overlap by that row or column, tiles that do
// not (pixel-is-point Copernicus) sit side by side, and the triangles between their last and first
// samples are made like any others.
#pragma once

#include <string>
#include <vector>

namespace terrain {

struct MosaicResult {
    std::string vrt_path;            // the VRT written
    std::vector<std::string> tiles;  // the rasters in it, in drawing order
};

// The rasters `inputs` name: files, folders (every file in them GDAL opens as a raster) and glob
// patterns ("tiles/*.hgt"), in name order within each folder or pattern. Throws LoadError for an
// input that names nothing, or a file GDAL cannot open as a raster.
[[nodiscard]] std::vector<std::string> ExpandRasterInputs(const std::vector<std::string>& inputs);

// Writes the VRT mosaic of `tiles` to `vrt_path` with GDAL's gdalbuildvrt (its defaults: where
// tiles overlap the later one wins, which for tiles that share edge samples is the same value;
// tiles of different resolutions take their average resolution, resampled by nearest
// neighbour). Throws LoadError naming the tile GDAL refused, or tiles of different CRSs or band
// counts.
[[nodiscard]] MosaicResult BuildMosaic(const std::vector<std::string>& tiles,
                                       const std::string& vrt_path);

}  // namespace terrain
