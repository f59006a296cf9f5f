#include "terrain/raster_reader.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <vector>

#include "gdal_support.h"
#include "terrain/load_error.h"
#include "terrain/mesh_builder.h"

namespace terrain {
namespace {

// The core's meshes hold at most 2^31 triangles, two per cell.
constexpr uint64_t kMaxSamples = uint64_t{1} << 30;
// Rows are read in chunks of about this many samples (as doubles: 32 MB).
constexpr uint64_t kChunkSamples = uint64_t{1} << 22;

std::string Num(double v) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.17g", v);
    return buffer;
}

std::string Short(double v) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.3g", v);
    return buffer;
}

// Plan coordinates beyond this are nobody's terrain, and BuildMesh refuses them.
constexpr double kMaxCoordinate = kMaxPlanCoordinate;
// Pixels must be this much larger than the ulp of their coordinates, else neighbouring
// samples round to the same position (2^-40: 40 bits of the 52 left for the fraction).
constexpr double kMinRelativePixel = 1.0 / double(uint64_t{1} << 40);

// A north-up geotransform the mesh can use: finite terms, non-zero pixel sizes, an extent whose
// coordinates are finite and within kMaxCoordinate, pixels larger than their precision. The
// message names the user's numbers, not what would fail later inside the build.
void CheckGeoTransform(const std::string& path, const double (&gt)[6], int columns, int rows) {
    const std::string pixel = "pixel size " + Short(gt[1]) + " x " + Short(std::fabs(gt[5]));
    const std::string unusable = ": not a usable geotransform";
    if (!std::isfinite(gt[0]) || !std::isfinite(gt[3]) || !std::isfinite(gt[1]) ||
        !std::isfinite(gt[5]))
        throw LoadError(path + ": origin (" + Short(gt[0]) + ", " + Short(gt[3]) + "), " + pixel +
                        " has a non-finite term" + unusable);
    if (gt[1] == 0 || gt[5] == 0) throw LoadError(path + ": " + pixel + " is zero" + unusable);
    const double width = std::fabs(gt[1]) * columns, height = std::fabs(gt[5]) * rows;
    if (!(width <= kMaxCoordinate && height <= kMaxCoordinate)) {
        const bool wide = !(height > width);
        throw LoadError(path + ": " + pixel + " makes the raster " + Short(wide ? width : height) +
                        " units " + (wide ? "wide" : "high") + unusable);
    }
    const double x1 = gt[0] + gt[1] * columns, y1 = gt[3] + gt[5] * rows;
    const double reach =
        std::max({std::fabs(gt[0]), std::fabs(x1), std::fabs(gt[3]), std::fabs(y1)});
    if (!(reach <= kMaxCoordinate))
        throw LoadError(path + ": the raster spans x " + Short(std::min(gt[0], x1)) + " .. " +
                        Short(std::max(gt[0], x1)) + ", y " + Short(std::min(gt[3], y1)) + " .. " +
                        Short(std::max(gt[3], y1)) + ": coordinates beyond " +
                        Short(kMaxCoordinate) + " units" + unusable);
    if (std::min(std::fabs(gt[1]), std::fabs(gt[5])) < reach * kMinRelativePixel)
        throw LoadError(path + ": " + pixel + " is too small for coordinates near " + Short(reach) +
                        " (samples would share positions)" + unusable);
}

}  // namespace

namespace {

// The memory limit of this process's cgroup (a container's), when it has one: cgroup v2's
// memory.max, else v1's memory.limit_in_bytes; 0 when there is none.
uint64_t CgroupMemoryLimit() {
    for (const char* path :
         {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
        std::ifstream file(path);
        std::string text;
        if (!(file >> text) || text == "max") continue;
        char* end = nullptr;
        const unsigned long long limit = std::strtoull(text.c_str(), &end, 10);
        // v1 reports "no limit" as a huge number near 2^63.
        if (end != text.c_str() && *end == '\0' && limit > 0 && limit < (1ull << 60)) {
            return limit;
        }
    }
    return 0;
}

}  // namespace

uint64_t DefaultMemoryBudget() {
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    uint64_t memory = pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page)
                                            : uint64_t{8} << 30;  // unknown: a small machine
    // In a container the cgroup's limit is what the kernel enforces, not the machine's size.
    if (const uint64_t limit = CgroupMemoryLimit(); limit != 0) memory = std::min(memory, limit);
    return memory / 2;
}

std::string FormatBytes(double bytes) {
    static constexpr const char* kUnits[] = {"KiB", "MiB", "GiB", "TiB", "PiB"};
    if (bytes < 1024) return std::to_string(static_cast<uint64_t>(bytes)) + " bytes";
    size_t unit = 0;
    bytes /= 1024;
    while (bytes >= 1024 && unit + 1 < std::size(kUnits)) {
        bytes /= 1024;
        ++unit;
    }
    return Short(bytes) + " " + kUnits[unit];
}

RasterTerrain ReadRaster(const std::string& path, int band_number) {
    return ReadRaster(path, RasterReadOptions{.band = band_number});
}

RasterTerrain ReadRaster(const std::string& path, const RasterReadOptions& options) {
    const int band_number = options.band;
    detail::GdalErrorCapture errors;
    GDALDatasetUniquePtr ds = detail::OpenRasterDataset(path, errors);
    RasterTerrain out;
    out.source = path;

    const int band_count = ds->GetRasterCount();
    if (band_number < 1 || band_number > band_count)
        throw LoadError(path + ": band " + std::to_string(band_number) +
                        " does not exist (the raster has " + std::to_string(band_count) +
                        (band_count == 1 ? " band)" : " bands)"));
    GDALRasterBand* band = ds->GetRasterBand(band_number);
    const std::string where = path + ": band " + std::to_string(band_number);

    double gt[6];
    if (ds->GetGeoTransform(gt) != CE_None)
        throw LoadError(path + ": the raster has no geotransform (no georeferencing)");
    if (gt[2] != 0 || gt[4] != 0)
        throw LoadError(path + ": the geotransform is rotated or sheared (rotation terms " +
                        Num(gt[2]) + ", " + Num(gt[4]) +
                        "); only north-up grids are read: warp it first (gdalwarp)");

    const int columns = ds->GetRasterXSize(), rows = ds->GetRasterYSize();
    if (columns < 1 || rows < 1) throw LoadError(path + ": the raster has no samples");
    CheckGeoTransform(path, gt, columns, rows);
    const uint64_t samples = uint64_t(unsigned(columns)) * unsigned(rows);
    if (samples > kMaxSamples)
        throw LoadError(path + ": " + std::to_string(columns) + " x " + std::to_string(rows) +
                        " samples is more than the 2^30 a mesh can hold: read a window or "
                        "resample it first");
    // The declared size against the budget, before the first allocation: a GeoTIFF of a few
    // kilobytes (sparse, or compressed) may declare 2^30 samples.
    const int chunk_rows = static_cast<int>(
        std::clamp<uint64_t>(kChunkSamples / unsigned(columns), 1, unsigned(rows)));
    const double read_bytes =
        double(samples) * sizeof(float) + double(chunk_rows) * double(columns) * sizeof(double);
    const double need = std::max(read_bytes, double(samples) * options.bytes_per_sample);
    const uint64_t budget =
        options.max_memory_bytes != 0 ? options.max_memory_bytes : DefaultMemoryBudget();
    if (need > double(budget))
        throw LoadError(path + ": " + std::to_string(columns) + " x " + std::to_string(rows) +
                        " samples (" + Short(double(samples)) + ") would need about " +
                        FormatBytes(need) + " to " + options.purpose +
                        ", over the memory budget of " + FormatBytes(double(budget)) +
                        (options.max_memory_bytes != 0
                             ? " (--max-memory)"
                             : " (half of this machine's memory; tf-pack build --max-memory "
                               "sets another)"));

    HeightGrid& grid = out.grid;
    grid.columns = static_cast<uint32_t>(columns);
    grid.rows = static_cast<uint32_t>(rows);
    grid.x0 = gt[0] + 0.5 * gt[1];
    grid.y0 = gt[3] + 0.5 * gt[5];
    grid.dx = gt[1];
    grid.dy = gt[5];

    out.crs = detail::CrsFromSpatialRef(ds->GetSpatialRef());
    if (const char* unit = band->GetUnitType(); unit != nullptr && *unit != '\0')
        out.crs.vertical_unit = unit;
    // Formats whose definition fixes the datum: SRTM HGT heights are on EGM96 (NASA's SRTM
    // documentation), DTED says which in its header.
    const std::string driver = ds->GetDriver() != nullptr ? ds->GetDriver()->GetDescription() : "";
    if (out.crs.vertical_datum.empty() && driver == "SRTMHGT")
        out.crs.vertical_datum = "EGM96 height";
    if (out.crs.vertical_datum.empty() && driver == "DTED") {
        const char* datum = ds->GetMetadataItem("DTED_VerticalDatum");
        const std::string_view d = datum != nullptr ? datum : "";
        if (d == "E96")
            out.crs.vertical_datum = "EGM96 height";
        else if (d == "MSL")
            out.crs.vertical_datum = "mean sea level";
    }
    int has_scale = 0, has_offset = 0, has_nodata = 0;
    const double scale = band->GetScale(&has_scale);
    const double offset = band->GetOffset(&has_offset);
    out.crs.scale = has_scale ? scale : 1;
    out.crs.offset = has_offset ? offset : 0;
    if (!std::isfinite(out.crs.scale) || !std::isfinite(out.crs.offset))
        throw LoadError(where + ": non-finite scale or offset");
    const double nodata = band->GetNoDataValue(&has_nodata);
    // A Float32 band's nodata value may be written with fewer digits than a float has: compare
    // as float there, as GDAL's own mask bands do. Other types convert to double exactly.
    const bool float_band = band->GetRasterDataType() == GDT_Float32;
    const float nodata_float = has_nodata && std::isfinite(nodata) &&
                                       std::fabs(nodata) <= std::numeric_limits<float>::max()
                                   ? static_cast<float>(nodata)
                                   : std::numeric_limits<float>::quiet_NaN();
    const bool apply = out.crs.scale != 1 || out.crs.offset != 0;

    grid.heights.resize(samples);
    std::vector<double> buffer(size_t(unsigned(chunk_rows)) * unsigned(columns));
    for (int r0 = 0; r0 < rows; r0 += chunk_rows) {
        const int n = std::min(chunk_rows, rows - r0);
        // Float64 holds every sample type exactly (64-bit integers aside), so nodata compares
        // and the scale apply to the stored values.
        if (band->RasterIO(GF_Read, 0, r0, columns, n, buffer.data(), columns, n, GDT_Float64, 0, 0,
                           nullptr) != CE_None)
            throw LoadError(where + ": cannot read rows " + std::to_string(r0) + ".." +
                            std::to_string(r0 + n - 1) + errors.Suffix());
        float* dst = grid.heights.data() + size_t(unsigned(r0)) * unsigned(columns);
        const size_t count = size_t(unsigned(n)) * unsigned(columns);
        for (size_t i = 0; i < count; ++i) {
            const double v = buffer[i];
            bool missing = !std::isfinite(v);
            if (has_nodata && !missing)
                missing = float_band ? static_cast<float>(v) == nodata_float : v == nodata;
            if (missing) {
                dst[i] = std::numeric_limits<float>::quiet_NaN();
                ++out.nodata_samples;
                continue;
            }
            const double h = apply ? v * out.crs.scale + out.crs.offset : v;
            dst[i] = static_cast<float>(h);
            if (!std::isfinite(dst[i]))
                throw LoadError(where + ": sample (" + std::to_string(i % unsigned(columns)) +
                                ", " + std::to_string(unsigned(r0) + i / unsigned(columns)) +
                                ") = " + Num(h) + " does not fit a float height");
        }
    }
    return out;
}

}  // namespace terrain
