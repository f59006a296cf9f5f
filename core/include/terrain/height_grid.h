// A regular grid of height samples (a DEM) and its triangulation.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "terrain/mesh_builder.h"
#include "terrain/types.h"

namespace terrain {

// Samples on a regular grid: sample (column c, row r) stands at
//   x = x0 + c * dx,  y = y0 + r * dy
// in the source CRS (dy is negative for north-up rasters, whose row 0 is the northern edge).
// Heights are row-major from row 0; NaN marks nodata.
struct HeightGrid {
    uint32_t columns = 0;
    uint32_t rows = 0;
    double x0 = 0, y0 = 0;
    double dx = 1, dy = -1;
    std::vector<float> heights;

    [[nodiscard]] float at(uint32_t c, uint32_t r) const {
        return heights[size_t{r} * columns + c];
    }
};

// The grid as an indexed triangle list. Diagonal rule: every cell (c, r)..(c+1, r+1) is split
// along the diagonal from sample (c, r) to sample (c+1, r+1). Nodata samples become holes: no
// triangle touches one. A cell with one nodata corner keeps the triangle of its other three
// (across the other diagonal when the void is on this one), so that the hole is no larger than
// the void allows. Point index = r * columns + c (nodata samples are unused points).
[[nodiscard]] MeshInput TriangulateGrid(const HeightGrid& grid);

// The rectangle the samples stand in (from the first sample to the last, pixel centres).
[[nodiscard]] Bounds SampleFootprint(const HeightGrid& grid);

// Valid samples that TriangulateGrid leaves on no triangle: every cell around them has two or
// more nodata corners. They answer their own height at their own position and nowhere else.
struct LoneSamples {
    struct Sample {
        uint32_t column = 0, row = 0;
        float height = 0;
    };
    // The grid's placement (HeightGrid's x0, y0, dx, dy), to find a sample from a position.
    double x0 = 0, y0 = 0, dx = 1, dy = -1;
    std::vector<Sample> samples;  // by row, then column

    // The height of the sample at p, when p is one (within a millionth of a cell each way).
    [[nodiscard]] std::optional<float> HeightAt(Vec2 p) const;
    // Empty, or sorted by (row, column) with no repeat and finite heights: what a reader checks.
    [[nodiscard]] bool WellFormed() const;
};

[[nodiscard]] LoneSamples FindLoneSamples(const HeightGrid& grid);

struct GridReadResult {
    HeightGrid grid;
    std::string error;  // empty on success; else names the file, line and fault
    [[nodiscard]] bool ok() const { return error.empty(); }
};

// Reads an ESRI ASCII grid (.asc: ncols, nrows, xllcorner|xllcenter, yllcorner|yllcenter,
// cellsize, optional NODATA_value, then rows north to south). Samples stand at cell centres.
// The core's only file format: enough for the bundled default terrain without GDAL.
[[nodiscard]] GridReadResult ReadAsciiGrid(const std::string& path);

}  // namespace terrain
