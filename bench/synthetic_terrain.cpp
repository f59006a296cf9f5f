#include "synthetic_terrain.h"

#include <cmath>

#include "terrain/tools/synthetic_terrain.h"

namespace terrain::bench {
namespace {

double Hills(double x, double y) {
    return 500 + 120 * std::sin(x * 0.0021) * std::cos(y * 0.0017) +
           15 * std::sin(x * 0.031 + y * 0.027);
}

constexpr double kSpacing = 10;
constexpr Vec2 kOrigin{500000, 4000000};

}  // namespace

HeightGrid SyntheticDem(uint64_t triangles) {
    uint32_t nx = 0, ny = 0;
    tools::GridShape(triangles, nx, ny);
    HeightGrid grid;
    grid.columns = nx + 1;
    grid.rows = ny + 1;
    grid.dx = kSpacing;
    grid.dy = -kSpacing;
    grid.x0 = kOrigin.x;
    grid.y0 = kOrigin.y + kSpacing * ny;
    grid.heights.resize(size_t{grid.columns} * grid.rows);
    for (uint32_t r = 0; r < grid.rows; ++r)
        for (uint32_t c = 0; c < grid.columns; ++c)
            grid.heights[size_t{r} * grid.columns + c] =
                static_cast<float>(Hills(grid.x0 + c * grid.dx, grid.y0 + r * grid.dy));
    return grid;
}

MeshInput IrregularTerrain(uint64_t triangles, uint64_t seed) {
    uint32_t nx = 0, ny = 0;
    tools::GridShape(triangles, nx, ny);
    return tools::JitteredGridMesh(nx, ny, kSpacing, kOrigin, 0.25, Hills, seed);
}

}  // namespace terrain::bench
