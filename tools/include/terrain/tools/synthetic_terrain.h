// Synthetic terrains for benchmarks and tests: regular grids of triangles and irregular meshes
// made from them by jittering their interior points (TINs whose triangles are neither
// right-angled nor aligned), and the grid shape that holds a given number of triangles.
#pragma once

#include <cstdint>
#include <functional>

#include "terrain/mesh_builder.h"
#include "terrain/types.h"

namespace terrain::tools {

using HeightFunction = std::function<double(double x, double y)>;

// A regular nx x ny-cell grid with spacing h from `origin` (its lower-left corner), heights
// from `height(x, y)`, each cell split on its (lower-left, upper-right) diagonal, or on a
// random one of its two when `diagonal_seed` is not 0.
[[nodiscard]] MeshInput GridMesh(uint32_t nx, uint32_t ny, double h, Vec2 origin,
                                 const HeightFunction& height, uint64_t diagonal_seed = 0);

// An irregular mesh: GridMesh with random diagonals, its interior points moved by up to
// `jitter` * h in x and y (heights taken at the moved points). Seeded by `seed` alone.
[[nodiscard]] MeshInput JitteredGridMesh(uint32_t nx, uint32_t ny, double h, Vec2 origin,
                                         double jitter, const HeightFunction& height,
                                         uint64_t seed);

// nx x ny cells with 2 nx ny as close to `triangles` as it gets (exactly, where the count
// factors well: 972 = 2 x 18 x 27) and 1 <= nx / ny <= 3, nearest 4 / 3 among the closest.
void GridShape(uint64_t triangles, uint32_t& nx, uint32_t& ny);

}  // namespace terrain::tools
