// The value checks of a pack (internal): what a checksum cannot catch, because the writer (or a
// corrupted one, or a hand-made file) checksummed bad values. A pack that passes them cannot make
// a query read out of range, lose the exactness of the lattice predicates, or answer NaN.
#pragma once

#include <string>
#include <string_view>

#include "pack_format.h"
#include "terrain/grid_index.h"
#include "terrain/pack.h"

namespace terrain::pack {

// The first page of a pack file past its header: FileHeader::reserved and bytes 64..4095 must
// be zero (a later format version may give them a meaning). `page` is at least 4096 bytes, or
// the whole file when shorter (the header check reports that). Throws PackError naming `path`.
void CheckPadding(std::string_view page, const std::string& path);

// The manifest's own values, cheap enough for every open: the lattice frame (origin finite,
// quantum a finite power of two with an exact inverse), bounds (finite, ordered, inside the
// lattice's range), mean edge length, shard grid, vertical scale and offset, EPSG code; every
// string valid UTF-8 (they become proto string fields); file names plain names in the pack's
// folder. Throws PackError naming `path`.
void CheckManifestValues(const PackInfo& info, const std::string& path);

// Counts what CheckShardTables found across shards, for the checks that need every shard.
struct TableTally {
    uint64_t blocked = 0;
    uint64_t first_blocked = 0;  // a blocked triangle's id, when blocked > 0
    std::string first_blocked_file;
};

// A shard's part of the tables, mapped: every vertex with a finite height, lattice coordinates
// within +-TriangleMesh::kLatticeLimit and a world position inside the manifest's bounds
// (within a quantum); every triangle's vertex and neighbour ids in range. Adds its blocked
// triangles to `tally`. Throws PackError naming `path` and the vertex or triangle.
void CheckShardTables(const PackInfo& info, const MeshShard& shard, const MeshVertex* vertices,
                      const TriangleRecord* triangles, const TriangleAttributes* attributes,
                      const std::string& path, TableTally& tally);

// After every shard: the manifest's has_blocked agrees with the triangles. Throws PackError
// naming `manifest_path`.
void CheckBlockedAgrees(const PackInfo& info, const TableTally& tally,
                        const std::string& manifest_path);

}  // namespace terrain::pack
