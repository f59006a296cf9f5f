#include "pack_test_support.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "pack_format.h"

namespace terrain::testing {

std::string Fresh(const std::string& name) {
    namespace fs = std::filesystem;
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    const fs::path dir = fs::path(::testing::TempDir()) /
                         (std::string(test->test_suite_name()) + "." + test->name() + "." + name);
    fs::remove_all(dir);
    return dir.string();
}
namespace {

namespace fs = std::filesystem;

std::string ReadFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path + ": cannot read");
    std::stringstream bytes;
    bytes << in.rdbuf();
    return bytes.str();
}

void WriteFile(const std::string& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw std::runtime_error(path + ": cannot write");
}

// Replaces the payload of the pack file at `path` (its first page kept, the header's size and
// checksum updated); returns the new payload's checksum.
uint64_t ReplacePayload(const std::string& path, const std::string& payload) {
    std::string bytes = ReadFile(path);
    pack::FileHeader h;
    std::memcpy(&h, bytes.data(), sizeof h);
    h.payload_bytes = payload.size();
    h.payload_checksum = pack::Checksum(payload.data(), payload.size());
    std::memcpy(bytes.data(), &h, sizeof h);
    bytes.resize(pack::kPage);
    WriteFile(path, bytes + payload);
    return h.payload_checksum;
}

std::string Payload(const std::string& path) { return ReadFile(path).substr(pack::kPage); }

std::string ManifestPath(const std::string& dir) { return (fs::path(dir) / pack::kManifestFile); }

}  // namespace

void RewriteManifest(const std::string& dir, const std::function<void(PackInfo&)>& edit) {
    const std::string path = ManifestPath(dir);
    PackInfo info = pack::ParseManifest(Payload(path), path);
    edit(info);
    ReplacePayload(path, pack::SerializeManifest(info));
}

void RewriteManifestBytes(const std::string& dir, const std::function<void(std::string&)>& edit) {
    const std::string path = ManifestPath(dir);
    std::string payload = Payload(path);
    edit(payload);
    ReplacePayload(path, payload);
}

void RewriteShardPayload(const std::string& dir, uint32_t shard,
                         const std::function<void(std::string&)>& edit) {
    const std::string path = fs::path(dir) / pack::ShardFileName(shard);
    std::string payload = Payload(path);
    const size_t size = payload.size();
    edit(payload);
    if (payload.size() != size) throw std::logic_error("a shard's payload keeps its size");
    const uint64_t sum = ReplacePayload(path, payload);
    RewriteManifest(dir, [&](PackInfo& info) { info.shards.at(shard).checksum = sum; });
}

void RewriteIndexPayload(const std::string& dir, const std::function<void(std::string&)>& edit) {
    const std::string path = fs::path(dir) / pack::kIndexFile;
    std::string payload = Payload(path);
    edit(payload);
    const uint64_t sum = ReplacePayload(path, payload);
    RewriteManifest(dir, [&](PackInfo& info) {
        info.index_checksum = sum;
        info.index_bytes = pack::kPage + payload.size();
    });
}

void SetVertexHeight(const std::string& dir, uint32_t shard, uint32_t vertex, float z) {
    const PackInfo info = ReadPackInfo(dir);
    const MeshShard& s = info.shards.at(shard).shard;
    if (vertex < s.first_vertex || vertex >= s.first_vertex + s.vertex_count)
        throw std::logic_error("vertex not in the shard");
    RewriteShardPayload(dir, shard, [&](std::string& payload) {
        const size_t at = size_t{vertex - s.first_vertex} * sizeof(MeshVertex) + 8;
        std::memcpy(payload.data() + at, &z, sizeof z);
    });
}

void PatchBytes(const std::string& path, uint64_t offset, const std::string& bytes) {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(offset));
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!f) throw std::runtime_error(path + ": cannot patch");
}

}  // namespace terrain::testing
