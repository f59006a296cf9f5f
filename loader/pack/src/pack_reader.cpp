#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "pack_checks.h"
#include "pack_format.h"
#include "terrain/grid_surface.h"
#include "terrain/pack.h"

namespace terrain {
namespace {

using pack::FileHeader;

std::string Errno() { return std::strerror(errno); }

// A file descriptor that closes itself.
struct File {
    int fd = -1;
    File() = default;
    File(File&& other) noexcept : fd(std::exchange(other.fd, -1)) {}
    File(const File&) = delete;
    File& operator=(const File&) = delete;
    File& operator=(File&&) = delete;
    ~File() {
        if (fd >= 0) close(fd);
    }
};

// The address space the tables are mapped into: one reservation per table, each shard's part
// mapped over it in place. Unmapped when the last mesh using it goes.
struct Mapping {
    void* base = MAP_FAILED;
    size_t bytes = 0;
    ~Mapping() {
        if (base != MAP_FAILED) munmap(base, bytes);
    }
};

const char* KindOf(mode_t mode) {
    if (S_ISDIR(mode)) return "a folder";
    if (S_ISFIFO(mode)) return "a FIFO";
    if (S_ISSOCK(mode)) return "a socket";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    return "not a file";
}

// Opens a pack file (or an input to checksum) for reading; `missing` is the fault when it does
// not exist. O_NONBLOCK: a FIFO in a pack's place would otherwise block open() until a writer
// came, for ever; it makes no difference to a regular file's reads. Anything but a regular file
// is refused before a byte is read.
File OpenRegular(const std::string& path, const std::string& missing, struct stat& st) {
    File f;
    f.fd = open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
    if (f.fd < 0) throw PackError(path + ": " + missing + " (" + Errno() + ")");
    if (fstat(f.fd, &st) != 0) throw PackError(path + ": cannot stat (" + Errno() + ")");
    if (!S_ISREG(st.st_mode))
        throw PackError(path + " is not a regular file (" + KindOf(st.st_mode) + ")");
    return f;
}

std::string ReadWhole(const std::string& path) {
    struct stat st {};
    const File f = OpenRegular(path, "cannot open", st);
    if (st.st_size > (int64_t{1} << 34)) throw PackError(path + ": implausibly large");
    std::string bytes(static_cast<size_t>(st.st_size), '\0');
    size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n =
            pread(f.fd, bytes.data() + done, bytes.size() - done, static_cast<off_t>(done));
        if (n <= 0)
            throw PackError(path + ": read failed (" + (n == 0 ? "end of file" : Errno()) + ")");
        done += static_cast<size_t>(n);
    }
    return bytes;
}

// Checks a file's header against what the manifest expects; returns it.
FileHeader CheckHeader(const std::string& path, std::string_view head, const char (&magic)[8],
                       uint64_t file_bytes) {
    if (head.size() < sizeof(FileHeader)) {
        throw PackError(path + ": truncated: " + std::to_string(head.size()) +
                        " bytes, shorter than its 64-byte header");
    }
    FileHeader h;
    std::memcpy(&h, head.data(), sizeof(h));
    if (std::memcmp(h.magic, magic, sizeof(h.magic)) != 0) {
        throw PackError(path + ": not a terrain pack file of this kind (bad magic number)");
    }
    if (h.format_version < kOldestPackFormatVersion || h.format_version > kPackFormatVersion) {
        throw PackError(path + ": pack format version " + std::to_string(h.format_version) +
                        ", this build reads versions " + std::to_string(kOldestPackFormatVersion) +
                        " to " + std::to_string(kPackFormatVersion) +
                        " (rebuild the pack with this tf-pack)");
    }
    // Compared without adding: offset + bytes wraps around for a payload size near 2^64, which
    // a file shorter than a page could then match, and its payload would be read past the end.
    if (h.payload_offset != pack::kPage || file_bytes < pack::kPage ||
        h.payload_bytes != file_bytes - pack::kPage) {
        throw PackError(path + ": truncated or padded: the header describes a payload of " +
                        std::to_string(h.payload_bytes) + " bytes at " +
                        std::to_string(h.payload_offset) + ", the file has " +
                        std::to_string(file_bytes) + " bytes");
    }
    return h;
}

void Reserve(Mapping& m, size_t bytes, const std::string& what) {
    m.bytes = std::max<size_t>(bytes, pack::kPage);
    m.base = mmap(nullptr, m.bytes, PROT_NONE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    if (m.base == MAP_FAILED)
        throw PackError("cannot reserve address space for the " + what + " (" + Errno() + ")");
}

void MapAt(const Mapping& m, size_t offset, size_t bytes, int fd, uint64_t file_offset,
           const std::string& path) {
    if (bytes == 0) return;
    void* at = static_cast<char*>(m.base) + offset;
    if (mmap(at, bytes, PROT_READ, MAP_SHARED | MAP_FIXED, fd, static_cast<off_t>(file_offset)) ==
        MAP_FAILED) {
        throw PackError(path + ": cannot map (" + Errno() + ")");
    }
}

struct PackStorage {
    Mapping vertices, triangles, attributes;
};

PackInfo ReadManifest(const std::string& dir) {
    const std::string path = (std::filesystem::path(dir) / pack::kManifestFile).string();
    if (!std::filesystem::exists(path)) {
        throw PackError(path + ": no manifest: not a terrain pack, or an unfinished one");
    }
    const std::string bytes = ReadWhole(path);
    const FileHeader h = CheckHeader(path, bytes, pack::kManifestMagic, bytes.size());
    pack::CheckPadding(bytes, path);
    const std::string_view payload(bytes.data() + h.payload_offset, h.payload_bytes);
    if (pack::Checksum(payload.data(), payload.size()) != h.payload_checksum) {
        throw PackError(path + ": checksum mismatch: the manifest is corrupted");
    }
    PackInfo info = pack::ParseManifest(payload, path, h.format_version);
    pack::CheckManifestValues(info, path);
    info.format_version = h.format_version;
    info.pack_id = h.pack_id;
    if (info.layout == PackLayout::kGrid) return info;  // checked against its grid at open
    // The shards must tile the id ranges in order, aligned for mapping.
    uint64_t next_t = 0, next_v = 0;
    for (const PackShardEntry& e : info.shards) {
        const MeshShard& s = e.shard;
        const bool aligned = s.first_triangle % TriangleMesh::kShardAlignment == 0 &&
                             s.triangle_count % TriangleMesh::kShardAlignment == 0 &&
                             s.first_vertex % TriangleMesh::kShardAlignment == 0 &&
                             s.vertex_count % TriangleMesh::kShardAlignment == 0;
        if (!aligned || s.first_triangle != next_t || s.first_vertex != next_v) {
            throw PackError(path + ": bad manifest: shard " + e.file +
                            " does not follow the one before it");
        }
        next_t += s.triangle_count;
        next_v += s.vertex_count;
    }
    if (next_t != info.triangle_count || next_v != info.vertex_count ||
        info.surface_triangle_count > info.triangle_count) {
        throw PackError(path + ": bad manifest: the shards' counts do not add up to the pack's");
    }
    return info;
}

// A grid-layout pack: its samples read into a grid surface, which is then checked against the
// manifest (a checksum cannot tell that the writer recorded the wrong counts or frame).
Terrain OpenGrid(const std::string& dir, const PackInfo& info) {
    const PackGridEntry& g = info.grid;
    const std::string path = (std::filesystem::path(dir) / g.file).string();
    const std::string bytes = ReadWhole(path);
    const FileHeader h = CheckHeader(path, bytes, pack::kGridMagic, bytes.size());
    pack::CheckPadding(bytes, path);
    const std::string_view payload(bytes.data() + h.payload_offset, h.payload_bytes);
    if (h.pack_id != info.pack_id || bytes.size() != g.file_bytes ||
        pack::Checksum(payload.data(), payload.size()) != g.checksum) {
        throw PackError(path + ": checksum mismatch: the grid is corrupted or from another pack");
    }
    // Below 2^31 each, the products cannot wrap around. The heights, then one bit per
    // triangle id when some are blocked.
    if (g.columns < 2 || g.rows < 2 || g.columns >= (1u << 31) || g.rows >= (1u << 31)) {
        throw PackError(path + ": a grid of " + std::to_string(g.columns) + " x " +
                        std::to_string(g.rows) + " samples");
    }
    const uint64_t height_bytes = uint64_t{g.columns} * g.rows * sizeof(float);
    const uint64_t ids = 2 * uint64_t{g.columns - 1} * (g.rows - 1);
    const uint64_t blocked_bytes = info.has_blocked ? (ids + 63) / 64 * 8 : 0;
    if (payload.size() != height_bytes + blocked_bytes) {
        throw PackError(path + ": " + std::to_string(payload.size()) + " bytes of samples, the " +
                        "manifest's " + std::to_string(g.columns) + " x " + std::to_string(g.rows) +
                        " need " + std::to_string(height_bytes + blocked_bytes));
    }
    GridSurface::Tables t;
    t.columns = g.columns;
    t.rows = g.rows;
    t.first_column = g.first_column;
    t.first_row = g.first_row;
    t.x0 = g.x0, t.y0 = g.y0, t.dx = g.dx, t.dy = g.dy;
    t.heights.resize(size_t{g.columns} * g.rows);
    std::memcpy(t.heights.data(), payload.data(), height_bytes);
    if (blocked_bytes > 0) {  // memcpy from or to an empty vector's null data() is undefined
        t.blocked.resize(blocked_bytes / 8);
        std::memcpy(t.blocked.data(), payload.data() + height_bytes, blocked_bytes);
    }
    std::shared_ptr<const GridSurface> grid;
    try {
        grid = std::make_shared<const GridSurface>(GridSurface::FromTables(std::move(t)));
    } catch (const std::invalid_argument& e) {
        throw PackError(path + ": not a usable grid: " + e.what());
    }
    const LatticeFrame& f = grid->frame();
    const Bounds& b = grid->bounds();
    if (grid->vertex_count() != info.vertex_count || grid->has_blocked() != info.has_blocked ||
        grid->triangle_count() != info.triangle_count ||
        grid->surface_triangle_count() != info.surface_triangle_count ||
        f.origin_x != info.frame.origin_x || f.origin_y != info.frame.origin_y ||
        f.quantum != info.frame.quantum || b.min_x != info.bounds.min_x ||
        b.min_y != info.bounds.min_y || b.max_x != info.bounds.max_x ||
        b.max_y != info.bounds.max_y) {
        throw PackError(path +
                        ": the grid does not match the manifest (its counts, bounds or lattice)");
    }
    return Terrain::FromGrid(std::move(grid));
}

}  // namespace

PackInfo ReadPackInfo(const std::string& dir) { return ReadManifest(dir); }

uint64_t FileChecksum(const std::string& path) {
    // Streamed: an input is as large as the raster it holds, and is checksummed while the built
    // mesh is in memory.
    struct stat st {};
    const File f = OpenRegular(path, "cannot open", st);
    std::unique_ptr<XXH3_state_t, decltype(&XXH3_freeState)> state(XXH3_createState(),
                                                                   &XXH3_freeState);
    if (!state) throw std::bad_alloc();
    XXH3_64bits_reset(state.get());
    std::vector<char> buffer(size_t{1} << 20);
    for (;;) {
        const ssize_t n = read(f.fd, buffer.data(), buffer.size());
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) throw PackError(path + ": read failed (" + Errno() + ")");
        if (n == 0) break;
        XXH3_64bits_update(state.get(), buffer.data(), static_cast<size_t>(n));
    }
    return XXH3_64bits_digest(state.get());
}

OpenedPack OpenPack(const std::string& dir, const PackOpenOptions& options) {
    OpenedPack opened;
    opened.info = ReadManifest(dir);
    const PackInfo& info = opened.info;
    if (info.layout == PackLayout::kGrid) {
        opened.terrain = OpenGrid(dir, info);
        return opened;
    }
    auto storage = std::make_shared<PackStorage>();
    Reserve(storage->vertices, size_t{info.vertex_count} * sizeof(MeshVertex), "vertices");
    Reserve(storage->triangles, size_t{info.triangle_count} * sizeof(TriangleRecord), "triangles");
    Reserve(storage->attributes, size_t{info.triangle_count}, "attributes");
    pack::TableTally tally;

    for (uint32_t i = 0; i < info.shards.size(); ++i) {
        const PackShardEntry& e = info.shards[i];
        const MeshShard& s = e.shard;
        const std::string path = (std::filesystem::path(dir) / e.file).string();
        struct stat st {};
        const File f = OpenRegular(path, "missing shard " + std::to_string(i), st);
        const auto size = static_cast<uint64_t>(st.st_size);
        if (size != e.file_bytes) {
            throw PackError(path + ": " + (size < e.file_bytes ? "truncated" : "wrong size") +
                            ": " + std::to_string(size) + " bytes, the manifest says " +
                            std::to_string(e.file_bytes));
        }
        // The header's page, padding included (sizes are checked: the file has at least 64 bytes
        // here only if the manifest says so, and CheckHeader says when it has fewer).
        std::string page(std::min<uint64_t>(size, pack::kPage), '\0');
        if (pread(f.fd, page.data(), page.size(), 0) != static_cast<ssize_t>(page.size()))
            throw PackError(path + ": cannot read the header (" + Errno() + ")");
        const FileHeader h = CheckHeader(path, page, pack::kShardMagic, size);
        pack::CheckPadding(page, path);
        const uint64_t vbytes = uint64_t{s.vertex_count} * sizeof(MeshVertex);
        const uint64_t tbytes = uint64_t{s.triangle_count} * sizeof(TriangleRecord);
        const uint64_t abytes = s.triangle_count;
        if (h.shard != i || h.pack_id != info.pack_id || h.payload_checksum != e.checksum ||
            h.payload_bytes != vbytes + tbytes + abytes) {
            throw PackError(path +
                            ": this shard belongs to another pack or another place in it "
                            "(its header does not match the manifest)");
        }
        MapAt(storage->vertices, size_t{s.first_vertex} * sizeof(MeshVertex), vbytes, f.fd,
              pack::kPage, path);
        MapAt(storage->triangles, size_t{s.first_triangle} * sizeof(TriangleRecord), tbytes, f.fd,
              pack::kPage + vbytes, path);
        MapAt(storage->attributes, s.first_triangle, abytes, f.fd, pack::kPage + vbytes + tbytes,
              path);
        if (options.verify_checksums) {
            XXH3_state_t* state = XXH3_createState();
            XXH3_64bits_reset(state);
            XXH3_64bits_update(
                state, static_cast<char*>(storage->vertices.base) + size_t{s.first_vertex} * 12,
                vbytes);
            XXH3_64bits_update(
                state, static_cast<char*>(storage->triangles.base) + size_t{s.first_triangle} * 24,
                tbytes);
            XXH3_64bits_update(
                state, static_cast<char*>(storage->attributes.base) + s.first_triangle, abytes);
            const uint64_t sum = XXH3_64bits_digest(state);
            XXH3_freeState(state);
            if (sum != e.checksum)
                throw PackError(path + ": checksum mismatch: the shard is corrupted");
            pack::CheckShardTables(info, s, static_cast<const MeshVertex*>(storage->vertices.base),
                                   static_cast<const TriangleRecord*>(storage->triangles.base),
                                   static_cast<const TriangleAttributes*>(storage->attributes.base),
                                   path, tally);
        }
    }
    if (options.verify_checksums) {
        pack::CheckBlockedAgrees(info, tally,
                                 (std::filesystem::path(dir) / pack::kManifestFile).string());
    }

    MeshTables t;
    t.summary() = info.summary();
    t.vertices = static_cast<const MeshVertex*>(storage->vertices.base);
    t.triangles = static_cast<const TriangleRecord*>(storage->triangles.base);
    t.attributes = static_cast<const TriangleAttributes*>(storage->attributes.base);
    t.shard_size = info.shard_size;
    t.shard_origin = info.shard_origin;
    for (const PackShardEntry& e : info.shards) t.shards.push_back(e.shard);
    t.storage = storage;
    opened.terrain.mesh = TriangleMesh::FromTables(std::move(t));

    const std::string index_path = (std::filesystem::path(dir) / info.index_file).string();
    const std::string bytes = ReadWhole(index_path);
    const FileHeader h = CheckHeader(index_path, bytes, pack::kIndexMagic, bytes.size());
    pack::CheckPadding(bytes, index_path);
    const std::string_view payload(bytes.data() + h.payload_offset, h.payload_bytes);
    if (h.pack_id != info.pack_id || bytes.size() != info.index_bytes ||
        pack::Checksum(payload.data(), payload.size()) != info.index_checksum) {
        throw PackError(index_path +
                        ": checksum mismatch: the index is corrupted or from another pack");
    }
    pack::Reader r(payload, index_path);
    GridIndexTables it;
    it.min_x = r.Get<int64_t>();
    it.min_y = r.Get<int64_t>();
    it.cell = r.Get<int64_t>();
    it.nx = r.Get<uint32_t>();
    it.ny = r.Get<uint32_t>();
    for (auto* list : {&it.cells, &it.border_offsets, &it.border_items}) {
        const auto n = r.Get<uint64_t>();
        if (n > payload.size() / 4) r.Fail("a list longer than the file");
        list->resize(n);
        for (uint32_t& v : *list) v = r.Get<uint32_t>();
    }
    if (!r.done()) r.Fail("unexpected bytes after the index's last list");
    std::string error;
    opened.terrain.index = GridIndex::FromTables(std::move(it), info.triangle_count, error);
    if (!error.empty()) throw PackError(index_path + ": bad index: " + error);
    return opened;
}

std::vector<std::string> VerifyPack(const std::string& dir) {
    std::vector<std::string> faults;
    OpenedPack opened;
    try {
        opened = OpenPack(dir, {.verify_checksums = true});
    } catch (const PackError& e) {
        return {e.what()};
    }
    // A grid's triangles and neighbours are computed from its cells: opening checked them.
    if (opened.terrain.grid_only()) return faults;
    const TriangleMesh& mesh = opened.terrain.mesh;
    const auto info_name = [&](const std::string& file) {
        return (std::filesystem::path(dir) / file).string();
    };
    auto fault = [&](const std::string& f) {
        if (faults.size() < 20) faults.push_back(EscapeForMessage(f));
    };
    uint32_t surface = 0;
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t) {
        const auto& v = mesh.triangle(t);
        const auto& n = mesh.neighbors(t);
        const bool padding = v[0] == v[1] && v[1] == v[2] && n[0] == t && n[1] == t && n[2] == t;
        if (padding) continue;
        ++surface;
        if (DoubleArea(mesh.corner(t, 0), mesh.corner(t, 1), mesh.corner(t, 2)) <= 0)
            fault("triangle " + std::to_string(t) + " is not counter-clockwise");
        for (int k = 0; k < 3; ++k) {
            const TriangleId u = n[static_cast<size_t>(k)];
            if (u == kNoTriangle) continue;
            const int back = mesh.EdgeTowards(u, t);
            if (back < 0 ||
                mesh.triangle(u)[static_cast<size_t>(back)] != v[static_cast<size_t>((k + 1) % 3)])
                fault("triangles " + std::to_string(t) + " and " + std::to_string(u) +
                      " disagree about their shared edge");
        }
    }
    if (surface != mesh.surface_triangle_count())
        fault(std::to_string(surface) + " triangles, the manifest says " +
              std::to_string(mesh.surface_triangle_count()));
    // The index's seeds: a cell that no border touches names the triangle holding its centre
    // (GridIndex::Find walks from there and trusts it), or none.
    const GridIndexTables index = opened.terrain.index.Tables();
    constexpr uint32_t kBorderBit = 0x80000000u, kEmpty = 0x7fffffffu;
    for (uint32_t cy = 0; cy < index.ny; ++cy) {
        for (uint32_t cx = 0; cx < index.nx; ++cx) {
            const uint32_t seed = index.cells[size_t{cy} * index.nx + cx];
            if (seed == kEmpty || (seed & kBorderBit) != 0) continue;
            const LatticePoint centre{
                static_cast<int32_t>(index.min_x + int64_t{cx} * index.cell + index.cell / 2),
                static_cast<int32_t>(index.min_y + int64_t{cy} * index.cell + index.cell / 2)};
            if (!mesh.Contains(seed, centre))
                fault(info_name(opened.info.index_file) + ": cell (" + std::to_string(cx) + ", " +
                      std::to_string(cy) + ") names triangle " + std::to_string(seed) +
                      ", which does not hold the cell's centre");
        }
    }
    return faults;
}

}  // namespace terrain
