// Test helpers that edit a written pack behind the writer's back, recomputing every checksum that
// covers the edit (the file's header and the manifest's entry), so that only a value check can
// catch it. They use the pack's internal format (loader/pack/src/pack_format.h).
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "terrain/pack.h"

namespace terrain::testing {

// A new folder path for this test alone (removed if it exists; not created): ctest runs tests in
// parallel, so the name carries the test's.
[[nodiscard]] std::string Fresh(const std::string& name);

// Parses the manifest of the pack in `dir`, lets `edit` change its fields, and writes it back
// with a fresh payload checksum (the pack id stays).
void RewriteManifest(const std::string& dir, const std::function<void(PackInfo&)>& edit);

// Lets `edit` change shard `shard`'s payload (its vertices, triangles and attributes back to
// back; same size), then writes the shard's header checksum and the manifest's entry anew.
void RewriteShardPayload(const std::string& dir, uint32_t shard,
                         const std::function<void(std::string&)>& edit);

// The same for the index file (the manifest holds its checksum and size).
void RewriteIndexPayload(const std::string& dir, const std::function<void(std::string&)>& edit);

// Sets the height of vertex `vertex` (a global id; it must be in shard `shard`) to `z`.
void SetVertexHeight(const std::string& dir, uint32_t shard, uint32_t vertex, float z);

// Lets `edit` change the manifest's payload bytes (any size), then writes it back with a fresh
// header checksum: for mutations that need not parse.
void RewriteManifestBytes(const std::string& dir, const std::function<void(std::string&)>& edit);

// Overwrites bytes of a file in place at `offset`, checksums untouched.
void PatchBytes(const std::string& path, uint64_t offset, const std::string& bytes);

}  // namespace terrain::testing
