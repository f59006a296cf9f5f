// libFuzzer target: OpenPack and VerifyPack on a pack made from the input. The input is a pack
// image: its files' payloads, each after a little-endian u32 length, in the order manifest,
// index, shard 0, shard 1, ... for the mesh layout, or manifest, grid for the grid layout
// (fuzz/make_seeds.py turns a real pack into one). The target writes each with a valid header
// around it, the second as the grid file when the manifest parses as a grid layout's.
//
// The first byte's low bit picks the mode. Fixed up: the manifest's entries for the index and
// the shards (sizes, checksums) are set to match the payloads given, so that mutations reach
// the value checks behind the checksums, where a corrupted but re-checksummed pack must still
// be refused. Raw: every byte as given, for the header and checksum checks themselves. Either
// way OpenPack may fail only with PackError, VerifyPack only by listing faults.
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_support.h"
#include "pack_format.h"
#include "terrain/pack.h"

namespace {

using namespace terrain;

constexpr uint64_t kPackId = 0x7465727261696e31;  // any: OpenPack checks that the files agree

void WriteFile(const std::string& path, const char (&magic)[8], uint32_t shard,
               std::string_view payload) {
    pack::FileHeader h{};
    std::copy(std::begin(magic), std::end(magic), h.magic);
    h.format_version = kPackFormatVersion;
    h.shard = shard;
    h.payload_offset = pack::kPage;
    h.payload_bytes = payload.size();
    h.payload_checksum = pack::Checksum(payload.data(), payload.size());
    h.pack_id = kPackId;
    std::string bytes(pack::kPage, '\0');
    std::memcpy(bytes.data(), &h, sizeof h);
    bytes.append(payload);
    (void)fuzz::WriteInput(std::filesystem::relative(path, fuzz::InputFolder()).string(), bytes);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1) return 0;
    const bool fix_up = (data[0] & 1) != 0;
    std::vector<std::string_view> payloads;
    for (size_t at = 1; at + 4 <= size && payloads.size() < 64;) {
        uint32_t length = 0;
        std::memcpy(&length, data + at, 4);
        at += 4;
        length = static_cast<uint32_t>(std::min<size_t>(length, size - at));
        payloads.emplace_back(reinterpret_cast<const char*>(data) + at, length);
        at += length;
    }
    if (payloads.size() < 2) return 0;

    const std::string dir = fuzz::InputFolder() + "/pack";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    std::string manifest(payloads[0]);
    bool grid = false;
    try {
        grid = pack::ParseManifest(manifest, "manifest").layout == PackLayout::kGrid;
    } catch (const PackError&) {
        // Written as a mesh's.
    }
    if (fix_up) {
        try {
            PackInfo info = pack::ParseManifest(manifest, "manifest");
            info.grid.file = pack::kGridFile;
            info.grid.file_bytes = pack::kPage + payloads[1].size();
            info.grid.checksum = pack::Checksum(payloads[1].data(), payloads[1].size());
            info.index_file = pack::kIndexFile;
            info.index_bytes = pack::kPage + payloads[1].size();
            info.index_checksum = pack::Checksum(payloads[1].data(), payloads[1].size());
            for (size_t i = 0; i < info.shards.size() && i + 2 < payloads.size(); ++i) {
                PackShardEntry& e = info.shards[i];
                e.file = pack::ShardFileName(static_cast<uint32_t>(i));
                e.file_bytes = pack::kPage + payloads[i + 2].size();
                e.checksum = pack::Checksum(payloads[i + 2].data(), payloads[i + 2].size());
            }
            if (grid) info.index_file.clear();
            manifest = pack::SerializeManifest(info);
        } catch (const PackError&) {
            // Not a manifest that parses: write it as it is.
        }
    }
    WriteFile(dir + "/" + pack::kManifestFile, pack::kManifestMagic, 0, manifest);
    if (grid) {
        WriteFile(dir + "/" + pack::kGridFile, pack::kGridMagic, 0, payloads[1]);
    } else {
        WriteFile(dir + "/" + pack::kIndexFile, pack::kIndexMagic, 0, payloads[1]);
    }
    for (size_t i = 2; i < payloads.size(); ++i) {
        const auto shard = static_cast<uint32_t>(i - 2);
        WriteFile(dir + "/" + pack::ShardFileName(shard), pack::kShardMagic, shard, payloads[i]);
    }
    try {
        const OpenedPack opened = OpenPack(dir);
        if (opened.terrain.triangle_count() != opened.info.triangle_count) fuzz::Fault();
    } catch (const PackError&) {
        return 0;  // refused with a message: fine (VerifyPack would open it the same way)
    }
    (void)VerifyPack(dir);  // the topology checks on top; lists faults, never throws
    return 0;
}
