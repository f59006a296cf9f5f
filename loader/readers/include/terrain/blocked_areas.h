// Per-triangle attributes from other files: blocked areas (polygons, masks) and classes.
#pragma once

#include <cstdint>
#include <string>

#include "terrain/mesh_builder.h"

namespace terrain {

// Each function looks up a triangle's plan centroid (the mean of its corners) in the other
// file, whose coordinates are taken to be in the mesh's CRS (nothing is reprojected). They set
// mesh.attributes, first resizing it to one per triangle when it is empty, and keep the bits
// they do not own. They throw LoadError when the file cannot be read, when mesh.attributes is
// neither empty nor one per triangle, when a triangle names a point that does not exist, and
// when the file misses the terrain altogether (no centroid on the raster, none inside any
// polygon: another place or another CRS), naming both extents; the mesh is then unchanged.

// Blocks the triangles whose centroid lies inside any polygon of layer `layer` (the first
// layer when empty) of the vector dataset: inside the exterior ring and outside its holes
// (even-odd rule; a centroid exactly on a ring may go either way). Polygon, MultiPolygon,
// curved polygons, polyhedral surfaces and collections of them count; other geometry types
// are an error. Never unblocks. Returns the number of triangles inside (blocked before or not).
uint64_t MarkBlockedByPolygons(MeshInput& mesh, const std::string& polygon_path,
                               const std::string& layer = "");

// Blocks the triangles whose centroid falls in a non-zero cell of band 1 of `mask_raster`.
// Zero and nodata cells, and centroids outside the raster, leave the triangle as it was. The
// raster is read within `max_memory_bytes` (0: DefaultMemoryBudget(), see ReadRaster).
// Returns the number of triangles whose centroid lies on the raster (in any cell).
uint64_t MarkBlockedByMask(MeshInput& mesh, const std::string& mask_raster,
                           uint64_t max_memory_bytes = 0);

// Sets each triangle's material to the value of band 1 of `class_raster` in the cell under its
// centroid, rounded and clamped to 0..127; nodata cells and centroids outside the raster leave
// it unchanged. The blocked flag is kept. Returns the number of triangles on the raster.
uint64_t SetMaterialsFromRaster(MeshInput& mesh, const std::string& class_raster,
                                uint64_t max_memory_bytes = 0);

}  // namespace terrain
