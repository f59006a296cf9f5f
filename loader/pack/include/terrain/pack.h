// The terrain pack: a mesh with its tables and index, preprocessed once and memory-mapped by the
// server at start instead of rebuilt. Format: docs/pack-format.md.
#pragma once

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "terrain/crs_info.h"
#include "terrain/height_grid.h"
#include "terrain/locator.h"
#include "terrain/text_safety.h"

namespace terrain {

// Version 2 added the vertical datum and footprint to the manifest, version 3 the lone samples,
// version 4 the grid layout; older packs still open (without them).
inline constexpr uint32_t kPackFormatVersion = 4;
inline constexpr uint32_t kOldestPackFormatVersion = 1;

// What a pack records of its source, besides the mesh.
struct PackMetadata {
    std::string source_name;       // the input's file name
    uint64_t source_checksum = 0;  // XXH3-64 of the input file
    std::string build_options;     // how it was built, for people ("band=1 shard=1000 ...")
    // The source CRS (coordinates stay in it) and the heights' unit, datum ("" in packs of
    // format version 1), scale and offset (already applied to the heights).
    CrsInfo crs;
    // Where the source has samples (a raster's extent, pixel centres); none for a TIN. Inside
    // it, a point without ground is a void (NODATA), beyond it OUTSIDE (format version 2).
    bool has_footprint = false;
    Bounds footprint;
    // A raster's valid samples that no triangle touches (format version 3).
    LoneSamples lone_samples;
};

// How a pack holds its terrain: a triangle mesh (shards of vertex, triangle and neighbour
// tables, and the index), or a raster's grid layout (its samples alone: one grid file, no
// neighbour tables; triangle ids come from cells, GridSurface's).
enum class PackLayout : uint8_t { kMesh = 0, kGrid = 1 };

[[nodiscard]] const char* ToString(PackLayout layout);

// The grid file of a grid-layout pack: GridSurface::Tables' placement here, its heights in the
// file (float32, row-major).
struct PackGridEntry {
    uint32_t columns = 0, rows = 0, first_column = 0, first_row = 0;
    double x0 = 0, y0 = 0, dx = 1, dy = -1;
    std::string file;  // relative to the pack's folder
    uint64_t file_bytes = 0;
    uint64_t checksum = 0;  // XXH3-64 of the file's payload
};

struct PackShardEntry {
    std::string file;  // relative to the pack's folder
    MeshShard shard;
    uint64_t file_bytes = 0;
    uint64_t checksum = 0;  // XXH3-64 of the file's payload
};

// The manifest: everything about a pack but its tables.
// The manifest: the terrain's summary (TerrainSummary, whose fields are the manifest's), the
// pack's id and layout, where its tables are, and its metadata.
struct PackInfo : TerrainSummary {
    uint32_t format_version = 0;
    uint64_t pack_id = 0;  // XXH3-64 of the tables: names the pack (hints carry it)
    double shard_size = 0;
    Vec2 shard_origin;
    std::vector<PackShardEntry> shards;  // none in the grid layout
    std::string index_file;              // "" in the grid layout
    uint64_t index_bytes = 0, index_checksum = 0;
    PackMetadata metadata;
    PackLayout layout = PackLayout::kMesh;  // format version 4; older packs are meshes
    PackGridEntry grid;                     // the grid layout's
};

// A pack that cannot be written or read: the message names the file and the fault. Escaped by
// EscapeForMessage here (as LoadError is), so that a path or a manifest's bytes cannot put
// control sequences or invalid UTF-8 into a terminal or a log.
class PackError : public std::runtime_error {
  public:
    explicit PackError(const std::string& message)
        : std::runtime_error(EscapeForMessage(message)) {}
};

// Writes `terrain` as a pack into the folder `dir` (created; files of an older pack there are
// replaced; the manifest last, so a pack with a manifest is complete). A terrain held as a grid
// alone (Terrain::grid_only) is written in the grid layout; else the mesh must have been built
// with BuildOptions::shard_size. `on_shard(done, total)` reports progress. Throws PackError.
PackInfo WritePack(const std::string& dir, const Terrain& terrain, const PackMetadata& metadata,
                   const std::function<void(uint32_t, uint32_t)>& on_shard = {});

struct PackOpenOptions {
    // Check every shard's checksum and every table value at open (reads the whole pack once):
    // finite heights, lattice positions within the limit and the bounds, ids in range, blocked
    // bits that agree with the manifest. Off (the lazy mode, for packs larger than memory): only
    // the manifest's values, the files' headers and sizes and the index are checked, and pages
    // are read when first used, so a corrupted table is trusted as it is.
    bool verify_checksums = true;
};

struct OpenedPack {
    // The mesh's tables are the pack's files, memory-mapped read-only; a grid-layout pack opens
    // as a terrain held as a grid alone (Terrain::grid_only).
    Terrain terrain;
    PackInfo info;
};

// Opens the pack in `dir`. Throws PackError for a missing, truncated, corrupted or
// wrong-version file, a file that is not a regular one (never blocking on a FIFO), a manifest
// that does not match its shards, and values no writer makes (see PackOpenOptions).
[[nodiscard]] OpenedPack OpenPack(const std::string& dir, const PackOpenOptions& options = {});

// The file in a pack folder that makes it a pack (written last).
inline constexpr const char* kPackManifestFile = "manifest.tfp";

// The manifest alone (cheap). Throws PackError.
[[nodiscard]] PackInfo ReadPackInfo(const std::string& dir);

// The full check: opens with checksums (and so every value check), then checks the topology
// (neighbours symmetric, triangles counter-clockwise, the surface count) and the index's seeds
// (each names the triangle holding its cell's centre). Returns the faults found, empty when the
// pack is sound; a pack that does not open gives its PackError message.
[[nodiscard]] std::vector<std::string> VerifyPack(const std::string& dir);

// XXH3-64 of a file's bytes, read in chunks. Throws PackError (for a file that is not a regular
// one too).
[[nodiscard]] uint64_t FileChecksum(const std::string& path);

}  // namespace terrain
