// The terrains tf-bench measures: synthetic DEMs and TINs of the requested sizes, the real DEM
// (--real), or windows, resamplings and simplifications of one raster (--dem), each prepared
// as a mesh input (and, for DEMs, the raster for its grid layout) before its tables are built.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "bench_options.h"
#include "dem_terrain.h"
#include "terrain/height_grid.h"
#include "terrain/mesh_builder.h"

namespace terrain::bench {

struct Spec {
    std::string kind;  // "dem" or "tin"
    uint64_t size;     // triangles; 0: the real DEM at Options::real
};

// A terrain's input before its tables, and where it came from.
struct Prepared {
    MeshInput input;
    std::optional<HeightGrid> grid;  // DEMs: the raster, for its grid layout
    bool skip = false;
    std::string name;                  // without the triangle count
    std::string source = "synthetic";  // "synthetic", else the DEM's file name
    double resample = 1;               // > 1: the DEM resampled bilinearly by this factor
    double tin_max_error = 0, tin_rms_error = 0;  // TINs from a DEM: against their grid
    double prepare_ms = 0;  // window, resampling, simplification, triangulation (not reading)
    std::string grid_file;  // the grid written by --write-grids, or ""
};

// The terrain `spec` asks for, from `dem` when there is one (else synthetic). Throws LoadError.
[[nodiscard]] Prepared Prepare(const Spec& spec, const Options& o, const DemSource* dem);

}  // namespace terrain::bench
