#include "synthetic_terrain.h"

#include <cmath>
#include <random>

#include "terrain/height_grid.h"

namespace terrain::bench {

void GridShape(uint64_t triangles, uint32_t& nx, uint32_t& ny) {
    const double cells = std::max(1.0, double(triangles) / 2);
    double best_error = INFINITY, best_aspect = INFINITY;
    for (uint32_t y = std::max(1u, static_cast<uint32_t>(std::sqrt(cells / 3)));
         double(y) * y <= cells; ++y) {
        const auto x = static_cast<uint32_t>(std::max(1.0, std::round(cells / y)));
        const double error = std::abs(2.0 * x * y - double(triangles));
        const double aspect = std::abs(double(x) / y - 4.0 / 3);
        if (error < best_error || (error == best_error && aspect < best_aspect)) {
            best_error = error;
            best_aspect = aspect;
            nx = x;
            ny = y;
        }
    }
}

namespace {

double Hills(double x, double y) {
    return 500 + 120 * std::sin(x * 0.0021) * std::cos(y * 0.0017) +
           15 * std::sin(x * 0.031 + y * 0.027);
}

// The grid's interior points jittered by up to a quarter of the spacing, every cell split on a
// random diagonal.
MeshInput Jittered(uint32_t nx, uint32_t ny, uint64_t seed) {
    constexpr double kSpacing = 10, kJitter = 0.25;
    MeshInput input;
    input.points.reserve(size_t{nx + 1} * (ny + 1));
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-kJitter * kSpacing, kJitter * kSpacing);
    for (uint32_t r = 0; r <= ny; ++r)
        for (uint32_t c = 0; c <= nx; ++c) {
            double x = 500000 + c * kSpacing, y = 4000000 + r * kSpacing;
            if (r > 0 && c > 0 && r < ny && c < nx) {
                x += u(rng);
                y += u(rng);
            }
            input.points.push_back({x, y, Hills(x, y)});
        }
    input.triangles.reserve(size_t{nx} * ny * 2);
    for (uint32_t r = 0; r < ny; ++r)
        for (uint32_t c = 0; c < nx; ++c) {
            const uint32_t a = r * (nx + 1) + c, b = a + 1, d = a + nx + 1, e = d + 1;
            if (rng() & 1) {
                input.triangles.push_back({a, b, d});
                input.triangles.push_back({b, e, d});
            } else {
                input.triangles.push_back({a, b, e});
                input.triangles.push_back({a, e, d});
            }
        }
    return input;
}

}  // namespace

HeightGrid SyntheticDem(uint64_t triangles) {
    uint32_t nx = 0, ny = 0;
    GridShape(triangles, nx, ny);
    HeightGrid grid;
    grid.columns = nx + 1;
    grid.rows = ny + 1;
    grid.dx = 10;
    grid.dy = -10;
    grid.x0 = 500000;
    grid.y0 = 4000000 + 10.0 * ny;
    grid.heights.resize(size_t{grid.columns} * grid.rows);
    for (uint32_t r = 0; r < grid.rows; ++r)
        for (uint32_t c = 0; c < grid.columns; ++c)
            grid.heights[size_t{r} * grid.columns + c] =
                static_cast<float>(Hills(grid.x0 + c * grid.dx, grid.y0 + r * grid.dy));
    return grid;
}

MeshInput IrregularTerrain(uint64_t triangles, uint64_t seed) {
    uint32_t nx = 0, ny = 0;
    GridShape(triangles, nx, ny);
    return Jittered(nx, ny, seed);
}

}  // namespace terrain::bench
