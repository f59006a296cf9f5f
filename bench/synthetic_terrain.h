// Terrains of a chosen size for the benchmark: regular DEM grids and irregular meshes.
#pragma once

#include <cstdint>

#include "terrain/height_grid.h"
#include "terrain/mesh_builder.h"

namespace terrain::bench {

// nx x ny cells with 2 nx ny as close to `triangles` as it gets (exactly, where the count
// factors well: 972 = 2 x 18 x 27) and 1 <= nx / ny <= 3, nearest 4 / 3 among the closest.
void GridShape(uint64_t triangles, uint32_t& nx, uint32_t& ny);

// A DEM-like grid of about `triangles` triangles (2 cells x cells rows), 10 m spacing, hilly
// heights; TriangulateGrid makes its mesh.
[[nodiscard]] HeightGrid SyntheticDem(uint64_t triangles);

// An irregular mesh of about `triangles` triangles: the grid's points jittered by up to a
// quarter of the spacing and every cell split on a random diagonal.
[[nodiscard]] MeshInput IrregularTerrain(uint64_t triangles, uint64_t seed);

}  // namespace terrain::bench
