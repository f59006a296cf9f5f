// The pack's on-disk layout (internal): file headers, little-endian fields, the manifest.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "terrain/pack.h"

namespace terrain::pack {

static_assert(
    std::endian::native == std::endian::little,
    "packs are little-endian and mapped in place: a big-endian host would need a converter");
static_assert(sizeof(MeshVertex) == 12 && sizeof(TriangleRecord) == 24 &&
                  sizeof(TriangleAttributes) == 1,
              "the mapped tables' layout is the file format");

inline constexpr uint64_t kPage = 4096;
inline constexpr uint64_t kHeaderBytes = 64;
inline constexpr char kManifestMagic[8] = {'T', 'F', 'P', 'A', 'C', 'K', 'M', '1'};
inline constexpr char kShardMagic[8] = {'T', 'F', 'P', 'A', 'C', 'K', 'S', '1'};
inline constexpr char kIndexMagic[8] = {'T', 'F', 'P', 'A', 'C', 'K', 'I', '1'};
inline constexpr char kGridMagic[8] = {'T', 'F', 'P', 'A', 'C', 'K', 'G', '1'};
inline constexpr const char* kManifestFile = kPackManifestFile;
inline constexpr const char* kIndexFile = "index.tfp";
inline constexpr const char* kGridFile = "grid.tfp";

// The first 64 bytes of every pack file.
struct FileHeader {
    char magic[8];
    uint32_t format_version;
    uint32_t shard;  // the shard's number (shard files), else 0
    uint64_t payload_offset;
    uint64_t payload_bytes;
    uint64_t payload_checksum;  // XXH3-64 of the payload
    uint64_t pack_id;
    uint8_t reserved[16];
};
static_assert(sizeof(FileHeader) == kHeaderBytes);

uint64_t Checksum(const void* data, size_t bytes);
std::string ShardFileName(uint32_t shard);

// Appends little-endian fields to a byte string.
class Writer {
  public:
    template <class T>
    void Put(T v) {
        char b[sizeof(T)];
        std::memcpy(b, &v, sizeof(T));
        bytes_.append(b, sizeof(T));
    }
    void PutString(std::string_view s) {
        Put(static_cast<uint32_t>(s.size()));
        bytes_.append(s);
    }
    [[nodiscard]] const std::string& bytes() const { return bytes_; }

  private:
    std::string bytes_;
};

// Reads them back, throwing PackError (naming `file`) when the bytes run out.
class Reader {
  public:
    Reader(std::string_view bytes, std::string file) : bytes_(bytes), file_(std::move(file)) {}
    template <class T>
    T Get() {
        Need(sizeof(T));
        T v;
        std::memcpy(&v, bytes_.data() + at_, sizeof(T));
        at_ += sizeof(T);
        return v;
    }
    std::string GetString() {
        const auto n = Get<uint32_t>();
        Need(n);
        std::string s(bytes_.substr(at_, n));
        at_ += n;
        return s;
    }
    [[nodiscard]] bool done() const { return at_ == bytes_.size(); }
    [[noreturn]] void Fail(const std::string& what) const { throw PackError(file_ + ": " + what); }

  private:
    void Need(size_t n) const {
        if (bytes_.size() - at_ < n) Fail("the payload ends early (truncated or corrupted)");
    }
    std::string_view bytes_;
    std::string file_;
    size_t at_ = 0;
};

std::string SerializeManifest(const PackInfo& info);
// `version`: the file header's (version 1 has no vertical datum).
PackInfo ParseManifest(std::string_view payload, const std::string& file,
                       uint32_t version = kPackFormatVersion);

}  // namespace terrain::pack
