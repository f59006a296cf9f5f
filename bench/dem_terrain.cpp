#include "dem_terrain.h"

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>

#include "terrain/load_error.h"
#include "terrain/tools/synthetic_terrain.h"

namespace terrain::bench {
namespace {

// WGS 84: metres per degree of longitude and of latitude at latitude `phi` (degrees), from the
// radii of curvature in the prime vertical and in the meridian.
void MetresPerDegree(double phi, double& along_x, double& along_y) {
    constexpr double a = 6378137.0, f = 1 / 298.257223563, e2 = f * (2 - f);
    const double s = std::sin(phi * std::numbers::pi / 180), w = 1 - e2 * s * s;
    const double prime = a / std::sqrt(w), meridian = a * (1 - e2) / (w * std::sqrt(w));
    along_x = std::numbers::pi / 180 * prime * std::cos(phi * std::numbers::pi / 180);
    along_y = std::numbers::pi / 180 * meridian;
}

uint64_t Cells(const HeightGrid& g) { return uint64_t{g.columns - 1} * (g.rows - 1); }

// Samples a side of the raster resampled by `factor`: (n - 1) factor + 1, rounded, at least n.
uint32_t Side(uint32_t n, double factor) {
    return static_cast<uint32_t>(std::max<double>(n, std::round((n - 1) * factor) + 1));
}

// The whole raster resampled by about `factor`.
DemGrid ResampledBy(const HeightGrid& grid, double factor) {
    DemGrid out;
    out.grid = Resample(grid, Side(grid.columns, factor), Side(grid.rows, factor));
    out.resample = double(out.grid.columns - 1) / (grid.columns - 1);
    return out;
}

}  // namespace

DemSource ReadDem(const std::string& path, const std::string& label) {
    DemSource dem;
    dem.raster = ReadRaster(path);
    const HeightGrid& g = dem.raster.grid;
    if (g.columns < 2 || g.rows < 2) throw LoadError(path + ": fewer than 2 x 2 samples");
    dem.label = label.empty() ? std::filesystem::path(path).stem().string() : label;
    if (dem.raster.crs.geographic) {
        dem.origin_x = g.x0 + g.dx * (g.columns - 1) / 2;
        dem.origin_y = g.y0 + g.dy * (g.rows - 1) / 2;
        MetresPerDegree(dem.origin_y, dem.scale_x, dem.scale_y);
    }
    return dem;
}

HeightGrid Resample(const HeightGrid& grid, uint32_t columns, uint32_t rows) {
    HeightGrid out;
    out.columns = columns;
    out.rows = rows;
    const double su = double(grid.columns - 1) / (columns - 1);
    const double sv = double(grid.rows - 1) / (rows - 1);
    out.x0 = grid.x0;
    out.y0 = grid.y0;
    out.dx = grid.dx * su;
    out.dy = grid.dy * sv;
    out.heights.resize(size_t{columns} * rows);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (uint32_t r = 0; r < rows; ++r) {
        const double v = r * sv;
        const uint32_t r0 = std::min(static_cast<uint32_t>(v), grid.rows - 2);
        const double tv = v - r0;
        for (uint32_t c = 0; c < columns; ++c) {
            const double u = c * su;
            const uint32_t c0 = std::min(static_cast<uint32_t>(u), grid.columns - 2);
            const double tu = u - c0;
            const double h00 = grid.at(c0, r0), h10 = grid.at(c0 + 1, r0);
            const double h01 = grid.at(c0, r0 + 1), h11 = grid.at(c0 + 1, r0 + 1);
            const double h =
                (1 - tv) * ((1 - tu) * h00 + tu * h10) + tv * ((1 - tu) * h01 + tu * h11);
            // NaN propagates through the weights, even a zero one: next to nodata is nodata.
            out.heights[size_t{r} * columns + c] = std::isfinite(h) ? static_cast<float>(h) : nan;
        }
    }
    return out;
}

DemGrid DemWindow(const DemSource& dem, uint64_t triangles, bool allow_resample, bool& resampled) {
    const HeightGrid& g = dem.raster.grid;
    const uint32_t max_x = g.columns - 1, max_y = g.rows - 1;
    uint32_t nx = 0, ny = 0;
    tools::GridShape(triangles, nx, ny);
    if (max_y > max_x) std::swap(nx, ny);  // a portrait raster: a portrait window
    const uint64_t cells = std::max<uint64_t>(1, (triangles + 1) / 2);
    const auto rounded = [](double v) {
        return static_cast<uint32_t>(std::max(1.0, std::round(v)));
    };
    if (nx > max_x || ny > max_y) {  // as wide as the raster allows in the short direction
        if (ny > max_y) {
            ny = max_y;
            nx = rounded(double(cells) / ny);
        }
        if (nx > max_x) {
            nx = max_x;
            ny = rounded(double(cells) / nx);
        }
    }
    resampled = nx > max_x || ny > max_y;
    if (resampled) {
        if (!allow_resample) return {};
        return ResampledBy(g, std::sqrt(double(cells) / double(Cells(g))));
    }
    DemGrid out;
    HeightGrid& w = out.grid;
    const uint32_t c0 = (max_x - nx) / 2, r0 = (max_y - ny) / 2;
    w.columns = nx + 1;
    w.rows = ny + 1;
    w.dx = g.dx;
    w.dy = g.dy;
    w.x0 = g.x0 + c0 * g.dx;
    w.y0 = g.y0 + r0 * g.dy;
    w.heights.reserve(size_t{w.columns} * w.rows);
    for (uint32_t r = 0; r < w.rows; ++r)
        for (uint32_t c = 0; c < w.columns; ++c) w.heights.push_back(g.at(c0 + c, r0 + r));
    return out;
}

DemGrid TinSource(const DemSource& dem, uint64_t triangles, bool allow_resample, bool& resampled) {
    const HeightGrid& g = dem.raster.grid;
    const double samples = double(g.columns) * g.rows;
    resampled = samples < double(triangles);
    if (!resampled) return {g, 1};
    if (!allow_resample) return {};
    double factor = std::sqrt(double(triangles) / samples);
    while (double(Side(g.columns, factor)) * Side(g.rows, factor) < double(triangles))
        factor *= 1.0005;
    return ResampledBy(g, factor);
}

HeightGrid InMetres(const DemSource& dem, HeightGrid grid) {
    if (!dem.scaled()) return grid;
    grid.x0 = (grid.x0 - dem.origin_x) * dem.scale_x;
    grid.y0 = (grid.y0 - dem.origin_y) * dem.scale_y;
    grid.dx *= dem.scale_x;
    grid.dy *= dem.scale_y;
    return grid;
}

void ToMetres(const DemSource& dem, MeshInput& mesh) {
    if (!dem.scaled()) return;
    for (Vec3& p : mesh.points) {
        p.x = (p.x - dem.origin_x) * dem.scale_x;
        p.y = (p.y - dem.origin_y) * dem.scale_y;
    }
}

void WriteGeoTiff(const HeightGrid& grid, const CrsInfo& crs, const std::string& path) {
    GDALAllRegister();
    CPLErrorReset();
    GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
    if (driver == nullptr) throw LoadError(path + ": GDAL has no GTiff driver");
    const char* options[] = {"TILED=YES", "BIGTIFF=IF_SAFER", nullptr};
    GDALDatasetUniquePtr ds(driver->Create(path.c_str(), static_cast<int>(grid.columns),
                                           static_cast<int>(grid.rows), 1, GDT_Float32,
                                           const_cast<char**>(options)));
    if (!ds) throw LoadError(path + ": GDAL cannot create it: " + CPLGetLastErrorMsg());
    // The reader puts sample (c, r) at the pixel's centre: the geotransform is half a pixel off.
    double gt[6] = {grid.x0 - grid.dx / 2, grid.dx, 0, grid.y0 - grid.dy / 2, 0, grid.dy};
    bool ok = ds->SetGeoTransform(gt) == CE_None;
    if (!crs.wkt.empty()) {
        OGRSpatialReference srs;
        ok = ok && srs.importFromWkt(crs.wkt.c_str()) == OGRERR_NONE &&
             ds->SetSpatialRef(&srs) == CE_None;
    }
    GDALRasterBand* band = ds->GetRasterBand(1);
    ok = ok && band->SetNoDataValue(std::numeric_limits<double>::quiet_NaN()) == CE_None;
    ok = ok &&
         band->RasterIO(GF_Write, 0, 0, static_cast<int>(grid.columns), static_cast<int>(grid.rows),
                        const_cast<float*>(grid.heights.data()), static_cast<int>(grid.columns),
                        static_cast<int>(grid.rows), GDT_Float32, 0, 0, nullptr) == CE_None;
    if (!ok) throw LoadError(path + ": GDAL cannot write it: " + CPLGetLastErrorMsg());
    ds.reset();  // flushes and closes
    if (CPLGetLastErrorType() == CE_Failure)
        throw LoadError(path + ": GDAL cannot finish it: " + CPLGetLastErrorMsg());
}

}  // namespace terrain::bench
