#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "pack_format.h"
#include "terrain/grid_surface.h"
#include "terrain/pack.h"

namespace terrain {
namespace {

using pack::FileHeader;

// Writes header + payload, the payload at a page-aligned offset so that it can be mapped in
// place. Returns the file's size.
uint64_t WriteFile(const std::filesystem::path& path, const char (&magic)[8], uint32_t shard,
                   uint64_t pack_id, const std::string& payload) {
    FileHeader h{};
    std::memcpy(h.magic, magic, sizeof(h.magic));
    h.format_version = kPackFormatVersion;
    h.shard = shard;
    h.payload_offset = pack::kPage;
    h.payload_bytes = payload.size();
    h.payload_checksum = pack::Checksum(payload.data(), payload.size());
    h.pack_id = pack_id;
    // Written beside and renamed over: a server that has the old file mapped keeps reading the
    // old inode instead of faulting on a truncated one.
    const std::filesystem::path temp = path.string() + ".tmp";
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out)
        throw PackError(temp.string() + ": cannot create the file (" + std::strerror(errno) + ")");
    std::string head(pack::kPage, '\0');
    std::memcpy(head.data(), &h, sizeof(h));
    out.write(head.data(), static_cast<std::streamsize>(head.size()));
    out.write(payload.data(), static_cast<std::streamsize>(payload.size()));
    out.close();
    if (!out) throw PackError(temp.string() + ": write failed (" + std::strerror(errno) + ")");
    std::error_code ec;
    std::filesystem::rename(temp, path, ec);
    if (ec) throw PackError(path.string() + ": cannot replace the file (" + ec.message() + ")");
    return pack::kPage + payload.size();
}

template <class T>
void Append(std::string& bytes, const T* data, size_t count) {
    if (count > 0) bytes.append(reinterpret_cast<const char*>(data), count * sizeof(T));
}

// Every string becomes a proto string field in the server's answers, which must be UTF-8 (a
// client fails to parse the whole message otherwise): refused here, so no pack holds one.
void RequireUtf8Strings(const std::string& dir, const PackMetadata& metadata) {
    const std::pair<const char*, const std::string*> strings[] = {
        {"source name", &metadata.source_name},
        {"build options", &metadata.build_options},
        {"CRS WKT", &metadata.crs.wkt},
        {"CRS name", &metadata.crs.name},
        {"horizontal unit", &metadata.crs.horizontal_unit},
        {"vertical unit", &metadata.crs.vertical_unit},
        {"vertical datum", &metadata.crs.vertical_datum}};
    for (const auto& [what, text] : strings)
        if (!IsValidUtf8(*text))
            throw PackError(dir + ": the " + what + " is not valid UTF-8: '" + *text + "'");
}

void CreateFolder(const std::string& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw PackError(dir + ": cannot create the pack's folder (" + ec.message() + ")");
}

// Files of an older pack in the folder that this one does not use.
void RemoveStale(const std::filesystem::path& folder, uint32_t first_unused_shard, bool grid) {
    for (auto i = first_unused_shard;; ++i) {
        std::error_code gone;
        if (!std::filesystem::remove(folder / pack::ShardFileName(i), gone)) break;
    }
    std::error_code gone;
    std::filesystem::remove(folder / (grid ? pack::kIndexFile : pack::kGridFile), gone);
}

// The grid layout: one file of samples, the placement in the manifest.
PackInfo WriteGridPack(const std::string& dir, const GridSurface& grid,
                       const PackMetadata& metadata) {
    const GridSurface::Tables t = grid.tables();
    PackInfo info;
    info.format_version = kPackFormatVersion;
    info.layout = PackLayout::kGrid;
    info.summary() = grid.summary();
    info.metadata = metadata;
    PackGridEntry& g = info.grid;
    g.columns = t.columns;
    g.rows = t.rows;
    g.first_column = t.first_column;
    g.first_row = t.first_row;
    g.x0 = t.x0, g.y0 = t.y0, g.dx = t.dx, g.dy = t.dy;
    std::string payload;
    Append(payload, t.heights.data(), t.heights.size());
    Append(payload, t.blocked.data(), t.blocked.size());  // none when nothing is blocked
    g.file = pack::kGridFile;
    g.checksum = pack::Checksum(payload.data(), payload.size());
    // The pack's name: the samples and their placement.
    pack::Writer placement;
    for (const uint32_t v : {g.columns, g.rows, g.first_column, g.first_row}) placement.Put(v);
    for (const double v : {g.x0, g.y0, g.dx, g.dy}) placement.Put(v);
    info.pack_id =
        g.checksum ^ pack::Checksum(placement.bytes().data(), placement.bytes().size()) * 31;
    const std::filesystem::path folder(dir);
    g.file_bytes = WriteFile(folder / g.file, pack::kGridMagic, 0, info.pack_id, payload);
    WriteFile(folder / pack::kManifestFile, pack::kManifestMagic, 0, info.pack_id,
              pack::SerializeManifest(info));
    RemoveStale(folder, 0, true);
    return info;
}

}  // namespace

PackInfo WritePack(const std::string& dir, const Terrain& terrain, const PackMetadata& metadata,
                   const std::function<void(uint32_t, uint32_t)>& on_shard) {
    CreateFolder(dir);
    RequireUtf8Strings(dir, metadata);
    if (terrain.grid_only()) {
        return WriteGridPack(dir, *terrain.grid, metadata);
    }
    const TriangleMesh& mesh = terrain.mesh;
    const MeshTables& t = mesh.tables();
    for (const MeshShard& s : t.shards) {
        if (s.first_triangle % TriangleMesh::kShardAlignment != 0 ||
            s.first_vertex % TriangleMesh::kShardAlignment != 0 ||
            s.triangle_count % TriangleMesh::kShardAlignment != 0 ||
            s.vertex_count % TriangleMesh::kShardAlignment != 0) {
            throw PackError(dir +
                            ": the mesh's shards are not aligned for mapping (build it with "
                            "BuildOptions::shard_size)");
        }
    }

    PackInfo info;
    info.format_version = kPackFormatVersion;
    info.summary() = t.summary();
    info.shard_size = t.shard_size;
    info.shard_origin = t.shard_origin;
    info.metadata = metadata;
    // The pack's name: a checksum of all its tables, so that a rebuild from the same input
    // gets the same id and any change gets another.
    uint64_t id = pack::Checksum(t.vertices, size_t{t.vertex_count} * sizeof(MeshVertex));
    id ^= pack::Checksum(t.triangles, size_t{t.triangle_count} * sizeof(TriangleRecord)) * 31;
    id ^= pack::Checksum(t.attributes, t.triangle_count) * 131;
    info.pack_id = id;

    const std::filesystem::path folder(dir);
    for (uint32_t i = 0; i < t.shards.size(); ++i) {
        const MeshShard& s = t.shards[i];
        std::string payload;
        payload.reserve(size_t{s.vertex_count} * 12 + size_t{s.triangle_count} * 25);
        Append(payload, t.vertices + s.first_vertex, s.vertex_count);
        Append(payload, t.triangles + s.first_triangle, s.triangle_count);
        Append(payload, t.attributes + s.first_triangle, s.triangle_count);
        PackShardEntry e;
        e.file = pack::ShardFileName(i);
        e.shard = s;
        e.checksum = pack::Checksum(payload.data(), payload.size());
        e.file_bytes = WriteFile(folder / e.file, pack::kShardMagic, i, id, payload);
        info.shards.push_back(e);
        if (on_shard) on_shard(i + 1, static_cast<uint32_t>(t.shards.size()));
    }

    const GridIndexTables index = terrain.index.Tables();
    pack::Writer w;
    w.Put(index.min_x);
    w.Put(index.min_y);
    w.Put(index.cell);
    w.Put(index.nx);
    w.Put(index.ny);
    for (const auto* list : {&index.cells, &index.border_offsets, &index.border_items}) {
        w.Put(static_cast<uint64_t>(list->size()));
        for (uint32_t v : *list) w.Put(v);
    }
    info.index_file = pack::kIndexFile;
    info.index_checksum = pack::Checksum(w.bytes().data(), w.bytes().size());
    info.index_bytes = WriteFile(folder / info.index_file, pack::kIndexMagic, 0, id, w.bytes());

    // The manifest last: a pack whose manifest is there is complete.
    WriteFile(folder / pack::kManifestFile, pack::kManifestMagic, 0, id,
              pack::SerializeManifest(info));
    // Shards an older, larger pack left behind, and an older grid layout's file.
    RemoveStale(folder, static_cast<uint32_t>(t.shards.size()), false);
    return info;
}

}  // namespace terrain
