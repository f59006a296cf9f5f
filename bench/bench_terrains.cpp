#include "bench_terrains.h"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "synthetic_terrain.h"
#include "terrain/load_error.h"
#include "terrain/tin_simplifier.h"

namespace terrain::bench {
namespace {

using Clock = std::chrono::steady_clock;

double Millis(Clock::time_point since) {
    return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

std::string Factor(double f) {
    char text[32];
    std::snprintf(text, sizeof text, "x%.3g", f);
    return text;
}

}  // namespace

Prepared Prepare(const Spec& spec, const Options& o, const DemSource* dem) {
    const auto t0 = Clock::now();
    Prepared p;
    if (spec.size == 0) {
        const GridReadResult grid = ReadAsciiGrid(o.real);
        if (!grid.ok()) throw LoadError(grid.error);
        p.input = TriangulateGrid(grid.grid);
        p.grid = grid.grid;
        p.name = "real";
        p.source = std::filesystem::path(o.real).filename().string();
    } else if (dem == nullptr) {
        if (spec.kind == "dem") {
            p.grid = SyntheticDem(spec.size);
            p.input = TriangulateGrid(*p.grid);
        } else {
            p.input = IrregularTerrain(spec.size, o.seed);
        }
        p.name = spec.kind;
    } else {
        bool resampled = false;
        DemGrid grid = spec.kind == "dem" ? DemWindow(*dem, spec.size, o.resample, resampled)
                                          : TinSource(*dem, spec.size, o.resample, resampled);
        if (resampled && !o.resample) {
            std::fprintf(stderr,
                         "tf-bench: %s: %s of %llu triangles would need resampling "
                         "(--no-resample): skipped\n",
                         dem->label.c_str(), spec.kind.c_str(),
                         static_cast<unsigned long long>(spec.size));
            p.skip = true;
            return p;
        }
        p.resample = grid.resample;
        p.source = std::filesystem::path(dem->raster.source).filename().string();
        p.name = spec.kind + "-" + dem->label + (resampled ? "-" + Factor(grid.resample) : "");
        const HeightGrid metric = InMetres(*dem, grid.grid);
        if (spec.kind == "dem") {
            p.input = TriangulateGrid(metric);
            p.grid = metric;
        } else {
            SimplifyResult tin = SimplifyGrid(metric, {.target_triangles = spec.size});
            if (!tin.ok()) throw LoadError(dem->raster.source + ": " + tin.error);
            p.input = std::move(tin.mesh);
            p.tin_max_error = tin.max_error;
            p.tin_rms_error = tin.rms_error;
        }
        p.prepare_ms = Millis(t0);
        if (!o.write_grids.empty() && (spec.kind == "dem" || resampled)) {
            // In the raster's own CRS (the metric scale is the benchmark's, not the data's).
            const std::string count = std::to_string(spec.size);
            p.grid_file = (std::filesystem::path(o.write_grids) /
                           (p.name + "-" + count + (spec.kind == "dem" ? ".tif" : ".source.tif")))
                              .string();
            WriteGeoTiff(grid.grid, dem->raster.crs, p.grid_file);
        }
        return p;
    }
    p.prepare_ms = Millis(t0);
    return p;
}

}  // namespace terrain::bench
