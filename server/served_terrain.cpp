#include "served_terrain.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "terrain/height_grid.h"
#include "terrain/locators.h"
#include "terrain/mesh_builder.h"
#include "terrain/prepare.h"

namespace terrain::server {
namespace {

uint64_t Fnv1a(uint64_t hash, const void* data, size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < bytes; ++i) {
        hash ^= p[i];
        hash *= 0x100000001b3ull;
    }
    return hash;
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

Terrain LoadDefaultTerrain() {
    const std::string path = TERRAIN_DEFAULT_GRID;
    GridReadResult grid = ReadAsciiGrid(path);
    if (!grid.ok()) throw std::runtime_error(grid.error);
    BuildResult built = BuildMesh(TriangulateGrid(grid.grid));
    if (!built.ok()) throw std::runtime_error(path + ": " + built.message);
    return Terrain::Make(std::move(built.mesh));
}

}  // namespace

uint64_t MeshChecksum(const TriangleMesh& mesh) {
    const MeshTables& t = mesh.tables();
    uint64_t hash = 0xcbf29ce484222325ull;
    hash = Fnv1a(hash, t.vertices, sizeof(MeshVertex) * t.vertex_count);
    hash = Fnv1a(hash, t.triangles, sizeof(TriangleRecord) * t.triangle_count);
    hash = Fnv1a(hash, t.attributes, sizeof(TriangleAttributes) * t.triangle_count);
    return hash;
}

std::unique_ptr<ServedTerrain> MakeServedTerrain(Terrain terrain, const std::string& locator_name) {
    auto served = std::make_unique<ServedTerrain>();
    served->terrain = std::move(terrain);
    served->pack_id = MeshChecksum(served->terrain.mesh);
    served->null_answers = locator_name == kNullLocator;
    served->locator = MakeLocator(served->null_answers ? "nas" : locator_name, served->terrain);
    if (!served->locator) throw std::runtime_error("unknown locator '" + locator_name + "'");
    return served;
}

std::unique_ptr<ServedTerrain> LoadServedTerrain(const ServerConfig& config) {
    const auto start = std::chrono::steady_clock::now();
    std::unique_ptr<ServedTerrain> served;
    if (!config.pack_path.empty()) {
        OpenedPack pack = OpenPack(config.pack_path);
        served = MakeServedTerrain(std::move(pack.terrain), config.locator);
        served->pack_id = pack.info.pack_id;  // the pack's own id, as tf-pack info shows it
        served->pack_format_version = pack.info.format_version;
        served->metadata = std::move(pack.info.metadata);
        spdlog::info("pack {} opened in {:.2f} s", config.pack_path, SecondsSince(start));
    } else if (!config.terrain_path.empty()) {
        PrepareOptions options;
        options.input = config.terrain_path;
        options.progress = [](std::string_view stage) { spdlog::info("terrain: {}", stage); };
        PreparedTerrain prepared = PrepareTerrain(options);
        served = MakeServedTerrain(std::move(prepared.terrain), config.locator);
        served->metadata = std::move(prepared.metadata);
        spdlog::info("terrain {} prepared in {:.2f} s", config.terrain_path, SecondsSince(start));
    } else {
        served = MakeServedTerrain(LoadDefaultTerrain(), config.locator);
        served->metadata.source_name = "default_terrain.asc";
        // Its CRS sits beside it as an ESRI .prj (WKT); the core's reader does not read it.
        std::string prj = TERRAIN_DEFAULT_GRID;
        prj.replace(prj.size() - 4, 4, ".prj");
        std::ifstream file(prj);
        std::stringstream wkt;
        wkt << file.rdbuf();
        served->metadata.crs_wkt = wkt.str();
        spdlog::info("default terrain {} loaded in {:.2f} s", TERRAIN_DEFAULT_GRID,
                     SecondsSince(start));
    }
    const TriangleMesh& mesh = served->terrain.mesh;
    spdlog::info(
        "serving {} triangles ({} vertices, {:.1f} B/triangle), pack id {:016x}, "
        "locator {}",
        mesh.surface_triangle_count(), mesh.vertex_count(), served->terrain.BytesPerTriangle(),
        served->pack_id, served->locator_name());
    return served;
}

}  // namespace terrain::server
