// TIN simplification of a DEM by greedy point insertion (Garland and Heckbert, "Fast Polygonal
// Approximation of Terrains and Height Fields", 1995): a Delaunay triangulation of raster
// samples is refined by inserting, each time, the sample with the largest vertical error.
#pragma once

#include <cstdint>
#include <string>

#include "terrain/height_grid.h"
#include "terrain/mesh_builder.h"

namespace terrain {

struct SimplifyOptions {
    // Stop when every valid sample is within this vertical distance of the TIN, in the grid's
    // height unit (metres for the DEMs in use). 0: unused.
    double max_vertical_error = 0;
    // Stop when the triangulation has this many triangles. 0: unused. Faces that are dropped
    // from the output because they cover nodata (see SimplifyGrid) count here.
    uint64_t target_triangles = 0;
    // At least one of the two must be set; with both, refinement stops at whichever comes first.
};

struct SimplifyResult {
    MeshInput mesh;        // points (world x, y of the chosen samples, z = their raster height)
    double max_error = 0;  // max |TIN(x, y) - raster| over every valid sample, height unit
    double rms_error = 0;  // root mean square of the same, over every valid sample
    uint64_t inserted_points = 0;  // samples in the TIN, the starting ones included
    std::string error;             // non-empty when the inputs are unusable (mesh then empty)
    [[nodiscard]] bool ok() const { return error.empty(); }
};

// Simplifies `grid` to a TIN whose vertices are a subset of its samples.
//
// Frames: the work is done in grid index coordinates (column c, row r), exact integers, so the
// triangulation is exact at any easting; points are converted to the grid's CRS
// (x0 + c * dx, y0 + r * dy) only for the output. Output triangles are counter-clockwise in
// that CRS.
//
// Start: the valid samples nearest to the four corners of the bounding box of the valid
// samples (for a grid with valid corner samples: exactly the four corners, as in the paper),
// plus any other vertex of the valid samples' convex hull, so that the TIN covers every valid
// sample from the first step. Each step inserts the worst sample of the face with the largest
// error; a face's samples are those of the raster inside it (a sample on an edge shared by two
// faces belongs to exactly one of them).
//
// Stopping: when the largest error is at most max_vertical_error, when the triangle count
// reaches target_triangles (exactly: when one more interior insertion, which adds 2, would
// overshoot, the step inserts the worst sample on the TIN's border instead, which adds 1; only
// when no border sample is left does the result have target_triangles + 1), or when every valid
// sample is exact.
//
// Nodata (NaN): never a vertex, never part of an error. A face whose closed area covers a
// nodata sample is left out of the output, so holes stay holes; such a face is refined first
// (whatever the options) while it holds any valid sample that is not a vertex, so that valid
// samples are not lost with it. A valid sample that ends up under no output triangle is then
// only a vertex that stands alone among nodata; it counts as exact. (When target_triangles
// stops refinement before those faces are cleared, the valid samples they still hold are
// measured against the dropped face's plane.)
//
// Failure: never throws for bad parameters or data; returns `error` set and an empty mesh when
// no option is set, an option is negative or not finite, the grid's size or geometry is
// inconsistent (heights not columns x rows, dx or dy zero or not finite, more than 2^24 columns
// or rows), or the grid has fewer than 3 valid samples that are not all on one line. Memory
// exhaustion (std::bad_alloc) is not caught.
[[nodiscard]] SimplifyResult SimplifyGrid(const HeightGrid& grid, const SimplifyOptions& options);

}  // namespace terrain
