#include "terrain/prepare.h"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "terrain/blocked_areas.h"
#include "terrain/grid_surface.h"
#include "terrain/load_error.h"
#include "terrain/raster_reader.h"
#include "terrain/terrain_reader.h"
#include "terrain/text_safety.h"
#include "terrain/tin_simplifier.h"

namespace terrain {
namespace {

void Stage(const PrepareOptions& o, std::string_view stage) {
    if (o.progress) o.progress(stage);
}

// A side raster that covers some triangles but not all: a mask or class raster of a smaller
// area is legitimate, but a wrong window or CRS looks the same, so the user is told.
void WarnPartial(const PrepareOptions& o, const std::string& path, uint64_t covered,
                 size_t triangles, const char* rest) {
    if (!o.warning || covered >= triangles) return;
    o.warning(EscapeForMessage(path) + " covers " + std::to_string(covered) + " of the terrain's " +
              std::to_string(triangles) + " triangles; " + rest);
}

// A tile side that puts about 2^20 triangles in a shard: big enough that padding (under 4096
// ids a shard) stays below half a percent, small enough that a shard maps in a few milliseconds.
double AutoShardSize(const MeshInput& input) {
    double min_x = INFINITY, min_y = INFINITY, max_x = -INFINITY, max_y = -INFINITY;
    for (const Vec3& p : input.points) {
        if (!std::isfinite(p.z)) continue;
        min_x = std::min(min_x, p.x);
        max_x = std::max(max_x, p.x);
        min_y = std::min(min_y, p.y);
        max_y = std::max(max_y, p.y);
    }
    // sqrt(area / triangles * 2^20), as a product of square roots: the area of a wide footprint
    // overflows where its sides do not. BuildMesh refuses coordinates that are not usable.
    const double side =
        std::sqrt(std::max(max_x - min_x, 1e-150)) * std::sqrt(std::max(max_y - min_y, 1e-150)) *
        std::sqrt(double(1u << 20) / std::max<double>(1, double(input.triangles.size())));
    return std::isfinite(side) ? side : 0;
}

// A file's name as the pack records it: proto string fields must be UTF-8, and a name in
// Latin-1 (or any other bytes) is escaped ("h\xE4me.asc") rather than refused: it only names
// the source, for people.
std::string NameOf(const std::string& path) {
    const std::string name = std::filesystem::path(path).filename().string();
    return IsValidUtf8(name) ? name : EscapeForMessage(name);
}

// CRS text is data that clients parse (PROJ, the server's transforms): escaping it would name
// another CRS, so text that is not UTF-8 is refused with the way out.
void RequireUtf8(const std::string& input, const char* what, const std::string& text) {
    if (IsValidUtf8(text)) return;
    throw LoadError(input + ": the " + what + " the file gives is not valid UTF-8 ('" +
                    text.substr(0, 120) +
                    "'): re-save its CRS definition (a .prj, the file's metadata) as UTF-8");
}

// Whether a raster kept whole goes into the grid layout; refuses kGrid with what it lacks.
bool GridLayoutChosen(const PrepareOptions& o) {
    if (o.layout == PackLayout::kGrid && !o.materials.empty()) {
        throw LoadError(o.input +
                        ": the grid layout holds no materials yet: build with the mesh layout "
                        "(tf-pack build --layout mesh)");
    }
    if (o.layout) return *o.layout == PackLayout::kGrid;
    return o.materials.empty();
}

}  // namespace

PreparedTerrain PrepareTerrain(const PrepareOptions& o) {
    PreparedTerrain prepared;
    PackMetadata& meta = prepared.metadata;
    Stage(o, "reading");
    const TerrainFormat format = DetectTerrainFormat(o.input);
    MeshInput input;
    std::optional<HeightGrid> grid;  // the grid layout's samples, when it is chosen
    CrsInfo crs;
    std::ostringstream options;
    options << "format=" << ToString(format);
    if (format == TerrainFormat::kRaster) {
        RasterTerrain raster = ReadRaster(o.input, {.band = o.band,
                                                    .max_memory_bytes = o.max_memory_bytes,
                                                    .bytes_per_sample = kBuildBytesPerSample,
                                                    .purpose = "build"});
        crs = raster.crs;
        options << " band=" << o.band;
        // The samples' rectangle: a point inside it without ground is a void.
        meta.has_footprint = true;
        meta.footprint = SampleFootprint(raster.grid);
        if (o.tin_max_error > 0 || o.tin_triangles > 0) {
            Stage(o, "simplifying into a TIN");
            SimplifyResult tin = SimplifyGrid(raster.grid, {.max_vertical_error = o.tin_max_error,
                                                            .target_triangles = o.tin_triangles});
            if (!tin.error.empty()) throw LoadError(o.input + ": " + tin.error);
            input = std::move(tin.mesh);
            prepared.tin_max_error = tin.max_error;
            prepared.tin_rms_error = tin.rms_error;
            options << " tin_max_error=" << o.tin_max_error << " tin_triangles=" << o.tin_triangles;
        } else if (GridLayoutChosen(o)) {
            meta.lone_samples = FindLoneSamples(raster.grid);
            options << " layout=grid diagonal=(c,r)-(c+1,r+1)";
            grid = std::move(raster.grid);
            // Blocked areas are marked on the grid's triangles as on a mesh's, then kept as bits.
            if (!o.blocked_polygons.empty() || !o.blocked_mask.empty()) {
                Stage(o, "triangulating the grid");
                input = TriangulateGrid(*grid);
            }
        } else {
            Stage(o, "triangulating the grid");
            input = TriangulateGrid(raster.grid);
            meta.lone_samples = FindLoneSamples(raster.grid);
            options << " diagonal=(c,r)-(c+1,r+1)";
        }
    } else {
        if (o.tin_max_error > 0 || o.tin_triangles > 0)
            throw LoadError(o.input +
                            ": --tin options simplify rasters; this input is a TIN already");
        if (o.layout == PackLayout::kGrid)
            throw LoadError(o.input +
                            ": the grid layout keeps a raster's samples; this input is "
                            "a TIN (use the mesh layout)");
        AnyTerrain any = ReadTerrain(o.input);
        input = std::move(any.mesh);
        crs = any.crs;
    }
    if (!o.blocked_polygons.empty()) {
        Stage(o, "marking blocked areas");
        MarkBlockedByPolygons(input, o.blocked_polygons);
        options << " blocked=" << NameOf(o.blocked_polygons);
    }
    if (!o.blocked_mask.empty()) {
        Stage(o, "marking blocked areas");
        WarnPartial(o, o.blocked_mask, MarkBlockedByMask(input, o.blocked_mask, o.max_memory_bytes),
                    input.triangles.size(), "the others stay as they were (not blocked)");
        options << " blocked_mask=" << NameOf(o.blocked_mask);
    }
    if (!o.materials.empty()) {
        Stage(o, "reading materials");
        WarnPartial(o, o.materials, SetMaterialsFromRaster(input, o.materials, o.max_memory_bytes),
                    input.triangles.size(), "the others keep class 0");
        options << " materials=" << NameOf(o.materials);
    }
    // Before the long stages: the CRS strings go into the pack as they are.
    RequireUtf8(o.input, "CRS WKT", crs.wkt);
    RequireUtf8(o.input, "CRS name", crs.name);
    RequireUtf8(o.input, "horizontal unit", crs.horizontal_unit);
    RequireUtf8(o.input, "vertical unit", crs.vertical_unit);
    RequireUtf8(o.input, "vertical datum", crs.vertical_datum);

    if (grid) {
        Stage(o, "building the grid layout");
        try {
            prepared.terrain = Terrain::FromGrid(
                std::make_shared<const GridSurface>(GridSurface::Build(*grid, input.attributes)));
        } catch (const std::invalid_argument& e) {
            throw LoadError(o.input + ": " + e.what());
        }
        grid.reset();
        input = {};
    } else {
        const double shard = o.shard_size > 0 ? o.shard_size : AutoShardSize(input);
        options << " shard_size=" << shard;
        Stage(o, "building the neighbour tables");
        BuildResult built = BuildMesh(input, {.reorder = true, .shard_size = shard});
        input = {};
        if (!built.ok()) throw LoadError(o.input + ": " + built.message);
        prepared.report = std::move(built.report);
        Stage(o, "building the index");
        prepared.terrain = Terrain::Make(std::move(built.mesh));
    }

    Stage(o, "checksumming the input");
    meta.source_name = NameOf(o.input);
    meta.source_checksum = FileChecksum(o.input);
    meta.build_options = options.str();
    meta.crs = crs;
    return prepared;
}

}  // namespace terrain
