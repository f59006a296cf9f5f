// Terrains of a chosen size for the benchmark: regular DEM grids and irregular meshes.
#pragma once

#include <cstdint>

#include "terrain/height_grid.h"
#include "terrain/mesh_builder.h"

namespace terrain::bench {

// A DEM-like grid of about `triangles` triangles (tools::GridShape's cells), 10 m spacing,
// hilly heights; TriangulateGrid makes its mesh.
[[nodiscard]] HeightGrid SyntheticDem(uint64_t triangles);

// An irregular mesh of about `triangles` triangles: tools::JitteredGridMesh of that grid, its
// interior points moved by up to a quarter of the spacing.
[[nodiscard]] MeshInput IrregularTerrain(uint64_t triangles, uint64_t seed);

}  // namespace terrain::bench
