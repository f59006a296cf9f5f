#include "served_terrain.h"

#include <spdlog/spdlog.h>
#include <xxhash.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "catalogue.h"
#include "terrain/crs_identity.h"
#include "terrain/grid_surface.h"
#include "terrain/height_grid.h"
#include "terrain/locators.h"
#include "terrain/mesh_builder.h"
#include "terrain/text_safety.h"
#include "terrain_edits.h"

#if TERRAIN_SERVER_READERS
#include "terrain/prepare.h"
#endif

namespace terrain::server {
namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

#if !TERRAIN_SERVER_READERS
bool EndsWith(const std::string& text, const std::string& suffix) {
    return text.size() >= suffix.size() &&
           text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// An ESRI ASCII grid through the core's own reader (no GDAL), with the CRS of its .prj sidecar
// as PROJ identifies it from the WKT alone.
std::unique_ptr<ServedTerrain> LoadAsciiGrid(const std::string& path, const std::string& locator) {
    GridReadResult grid = ReadAsciiGrid(path);
    if (!grid.ok()) throw std::runtime_error(grid.error);
    BuildResult built = BuildMesh(TriangulateGrid(grid.grid));
    if (!built.ok()) throw std::runtime_error(EscapeForMessage(path) + ": " + built.message);
    auto served = MakeServedTerrain(Terrain::Make(std::move(built.mesh)), locator);
    PackMetadata metadata;
    metadata.source_name = EscapeForMessage(std::filesystem::path(path).filename().string());
    metadata.has_footprint = true;
    metadata.footprint = SampleFootprint(grid.grid);
    metadata.lone_samples = FindLoneSamples(grid.grid);
    std::string prj = path.substr(0, path.size() - 4) + ".prj";
    std::ifstream file(prj);
    std::stringstream wkt;
    wkt << file.rdbuf();
    const std::string text = wkt.str();
    if (!text.empty() && IsValidUtf8(text)) {
        // The EPSG code, name and kind by PROJ, as GDAL's catalogue would give them.
        try {
            metadata.crs = geo::IdentifyCrs(text);
        } catch (const geo::FrameError& error) {
            spdlog::warn("{}: the CRS is not readable ({}); serving without one",
                         EscapeForMessage(prj), error.what());
        }
    }
    served->SetMetadata(std::move(metadata));
    return served;
}
#endif

}  // namespace

uint64_t TerrainChecksum(const Terrain& terrain) {
    XXH3_state_t* state = XXH3_createState();
    XXH3_64bits_reset(state);
    if (terrain.grid_only()) {
        const GridSurface::Tables t = terrain.grid->tables();
        const double placement[] = {double(t.columns),
                                    double(t.rows),
                                    double(t.first_column),
                                    double(t.first_row),
                                    t.x0,
                                    t.y0,
                                    t.dx,
                                    t.dy};
        XXH3_64bits_update(state, placement, sizeof(placement));
        XXH3_64bits_update(state, t.heights.data(), sizeof(float) * t.heights.size());
        XXH3_64bits_update(state, t.blocked.data(), sizeof(uint64_t) * t.blocked.size());
    } else {
        const MeshTables& t = terrain.mesh.tables();
        XXH3_64bits_update(state, t.vertices, sizeof(MeshVertex) * t.vertex_count);
        XXH3_64bits_update(state, t.triangles, sizeof(TriangleRecord) * t.triangle_count);
        XXH3_64bits_update(state, t.attributes, sizeof(TriangleAttributes) * t.triangle_count);
    }
    const uint64_t hash = XXH3_64bits_digest(state);
    XXH3_freeState(state);
    return hash;
}

void ServedTerrain::SetMetadata(PackMetadata m) {
    metadata = std::move(m);
    source_crs = {pack_id, metadata.crs.wkt, metadata.crs.geographic};
    footprint.reset();
    if (metadata.has_footprint) footprint = metadata.footprint;
    ellipsoid.reset();
    if (!metadata.crs.geographic) return;
    ellipsoid = geo::Ellipsoid{};  // WGS 84 unless the CRS says otherwise
    if (metadata.crs.wkt.empty()) return;
    try {
        ellipsoid = geo::EllipsoidOf(metadata.crs.wkt);
    } catch (const geo::FrameError& error) {
        spdlog::warn("the terrain's CRS gives no ellipsoid ({}): normals use WGS 84's",
                     error.what());
    }
}

std::unique_ptr<ServedTerrain> MakeServedTerrain(Terrain terrain, const std::string& locator_name,
                                                 std::optional<uint64_t> pack_id) {
    auto served = std::make_unique<ServedTerrain>();
    served->terrain = std::move(terrain);
    served->pack_id = pack_id ? *pack_id : TerrainChecksum(served->terrain);
    served->source_crs.id = served->pack_id;
    served->null_answers = locator_name == kNullLocator;
    std::string name = served->null_answers ? "nas" : locator_name;
    if (served->terrain.grid_only()) {
        // The neighbouring area search on the grid layout is nas-grid; the other locators
        // answer from a mesh, which this terrain does not hold.
        if (name == "nas") name = NasFor(served->terrain);
        if (name != NasFor(served->terrain)) {
            throw std::runtime_error("locator '" + locator_name +
                                     "' answers from a triangle mesh, and this terrain is held "
                                     "in the grid layout (a raster's samples alone): serve it "
                                     "with --locator nas, or rebuild the pack with tf-pack build "
                                     "--layout mesh");
        }
    }
    served->locator = MakeLocator(name, served->terrain);
    if (!served->locator) throw std::runtime_error("unknown locator '" + locator_name + "'");
    return served;
}

std::unique_ptr<ServedTerrain> LoadServedTerrain(const DatasetSource& source,
                                                 const std::string& locator) {
    const auto start = std::chrono::steady_clock::now();
    std::unique_ptr<ServedTerrain> served;
    if (!source.pack_path.empty()) {
        OpenedPack pack = OpenPack(source.pack_path);
        // The pack's own id, as tf-pack info shows it.
        served = MakeServedTerrain(std::move(pack.terrain), locator, pack.info.pack_id);
        served->pack_format_version = pack.info.format_version;
        served->SetMetadata(std::move(pack.info.metadata));
        spdlog::info("dataset {}: pack {} opened in {:.2f} s", source.name,
                     EscapeForMessage(source.pack_path), SecondsSince(start));
    } else {
        // No input: the bundled default terrain, read like any other.
        const std::string input =
            source.terrain_path.empty() ? std::string(TERRAIN_DEFAULT_GRID) : source.terrain_path;
#if TERRAIN_SERVER_READERS
        PrepareOptions options;
        options.input = input;
        options.progress = [](std::string_view stage) { spdlog::info("terrain: {}", stage); };
        PreparedTerrain prepared = PrepareTerrain(options);
        served = MakeServedTerrain(std::move(prepared.terrain), locator);
        served->SetMetadata(std::move(prepared.metadata));
#else
        if (!EndsWith(input, ".asc")) {
            throw std::runtime_error(
                EscapeForMessage(input) +
                ": this tf-server reads packs and ESRI ASCII grids only (built without the "
                "input readers, TERRAIN_SERVER_READERS=OFF): make a pack with tf-pack build and "
                "serve it with --pack");
        }
        served = LoadAsciiGrid(input, locator);
#endif
        spdlog::info("dataset {}: terrain {} prepared in {:.2f} s", source.name,
                     EscapeForMessage(input), SecondsSince(start));
    }
    served->source_path = !source.pack_path.empty() ? source.pack_path : source.terrain_path;
    if (!source.edit_log.empty()) served = OpenEdits(std::move(served), source.edit_log);
    const Terrain& terrain = served->terrain;
    spdlog::info(
        "dataset {}: {} triangles ({} vertices, {} layout, {:.1f} B/triangle), pack id {:016x}, "
        "locator {}",
        source.name, terrain.surface_triangle_count(), terrain.vertex_count(),
        terrain.layout_name(), terrain.BytesPerTriangle(), served->pack_id, served->locator_name());
    return served;
}

std::unique_ptr<ServedTerrain> LoadServedTerrain(const ServerConfig& config) {
    return LoadServedTerrain(DatasetSources(config).front(), config.locator);
}

}  // namespace terrain::server
