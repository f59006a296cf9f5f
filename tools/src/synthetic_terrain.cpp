#include "terrain/tools/synthetic_terrain.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace terrain::tools {

MeshInput GridMesh(uint32_t nx, uint32_t ny, double h, Vec2 origin, const HeightFunction& height,
                   uint64_t diagonal_seed) {
    MeshInput input;
    input.points.reserve(size_t{nx + 1} * (ny + 1));
    for (uint32_t r = 0; r <= ny; ++r) {
        for (uint32_t c = 0; c <= nx; ++c) {
            const double x = origin.x + c * h, y = origin.y + r * h;
            input.points.push_back({x, y, height(x, y)});
        }
    }
    std::mt19937_64 rng(diagonal_seed);
    input.triangles.reserve(size_t{nx} * ny * 2);
    for (uint32_t r = 0; r < ny; ++r) {
        for (uint32_t c = 0; c < nx; ++c) {
            const uint32_t a = r * (nx + 1) + c, b = a + 1, d = a + nx + 1, e = d + 1;
            if (diagonal_seed != 0 && (rng() & 1)) {
                input.triangles.push_back({a, b, d});
                input.triangles.push_back({b, e, d});
            } else {
                input.triangles.push_back({a, b, e});
                input.triangles.push_back({a, e, d});
            }
        }
    }
    return input;
}

MeshInput JitteredGridMesh(uint32_t nx, uint32_t ny, double h, Vec2 origin, double jitter,
                           const HeightFunction& height, uint64_t seed) {
    MeshInput input = GridMesh(nx, ny, h, origin, height, seed);
    std::mt19937_64 rng(seed * 7919 + 1);
    std::uniform_real_distribution<double> u(-jitter * h, jitter * h);
    for (uint32_t r = 1; r < ny; ++r) {
        for (uint32_t c = 1; c < nx; ++c) {
            Vec3& p = input.points[size_t{r} * (nx + 1) + c];
            p.x += u(rng);
            p.y += u(rng);
            p.z = height(p.x, p.y);
        }
    }
    return input;
}

void GridShape(uint64_t triangles, uint32_t& nx, uint32_t& ny) {
    const double cells = std::max(1.0, double(triangles) / 2);
    double best_error = std::numeric_limits<double>::infinity();
    double best_aspect = best_error;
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

}  // namespace terrain::tools
