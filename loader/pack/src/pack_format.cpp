#include "pack_format.h"

#include <xxhash.h>

#include <cstdio>

namespace terrain::pack {

uint64_t Checksum(const void* data, size_t bytes) { return XXH3_64bits(data, bytes); }

}  // namespace terrain::pack

namespace terrain {

const char* ToString(PackLayout layout) { return layout == PackLayout::kGrid ? "grid" : "mesh"; }

}  // namespace terrain

namespace terrain::pack {

std::string ShardFileName(uint32_t shard) {
    char name[32];
    std::snprintf(name, sizeof(name), "shard-%05u.tfp", shard);
    return name;
}

std::string SerializeManifest(const PackInfo& info) {
    Writer w;
    w.Put(info.vertex_count);
    w.Put(info.triangle_count);
    w.Put(info.surface_triangle_count);
    w.Put(info.frame.origin_x);
    w.Put(info.frame.origin_y);
    w.Put(info.frame.quantum);
    w.Put(info.bounds.min_x);
    w.Put(info.bounds.min_y);
    w.Put(info.bounds.max_x);
    w.Put(info.bounds.max_y);
    w.Put(info.mean_edge_length);
    w.Put(static_cast<uint8_t>(info.has_blocked));
    w.Put(info.shard_size);
    w.Put(info.shard_origin.x);
    w.Put(info.shard_origin.y);
    w.Put(static_cast<uint32_t>(info.shards.size()));
    for (const PackShardEntry& e : info.shards) {
        w.PutString(e.file);
        w.Put(e.shard.tile_x);
        w.Put(e.shard.tile_y);
        w.Put(e.shard.first_triangle);
        w.Put(e.shard.triangle_count);
        w.Put(e.shard.first_vertex);
        w.Put(e.shard.vertex_count);
        w.Put(e.file_bytes);
        w.Put(e.checksum);
    }
    w.PutString(info.index_file);
    w.Put(info.index_bytes);
    w.Put(info.index_checksum);
    const PackMetadata& m = info.metadata;
    w.PutString(m.source_name);
    w.Put(m.source_checksum);
    w.PutString(m.build_options);
    w.PutString(m.crs.wkt);
    w.Put(m.crs.epsg);
    w.PutString(m.crs.name);
    w.Put(static_cast<uint8_t>(m.crs.geographic));
    w.PutString(m.crs.horizontal_unit);
    w.PutString(m.crs.vertical_unit);
    w.Put(m.crs.scale);
    w.Put(m.crs.offset);
    w.PutString(m.crs.vertical_datum);
    w.Put(static_cast<uint8_t>(m.has_footprint));
    w.Put(m.footprint.min_x);
    w.Put(m.footprint.min_y);
    w.Put(m.footprint.max_x);
    w.Put(m.footprint.max_y);
    const LoneSamples& lone = m.lone_samples;
    w.Put(lone.x0);
    w.Put(lone.y0);
    w.Put(lone.dx);
    w.Put(lone.dy);
    w.Put(static_cast<uint64_t>(lone.samples.size()));
    for (const LoneSamples::Sample& sample : lone.samples) {
        w.Put(sample.column);
        w.Put(sample.row);
        w.Put(sample.height);
    }
    w.Put(static_cast<uint8_t>(info.layout));
    const PackGridEntry& g = info.grid;
    w.Put(g.columns);
    w.Put(g.rows);
    w.Put(g.first_column);
    w.Put(g.first_row);
    w.Put(g.x0);
    w.Put(g.y0);
    w.Put(g.dx);
    w.Put(g.dy);
    w.PutString(g.file);
    w.Put(g.file_bytes);
    w.Put(g.checksum);
    return w.bytes();
}

PackInfo ParseManifest(std::string_view payload, const std::string& file, uint32_t version) {
    Reader r(payload, file);
    PackInfo info;
    info.vertex_count = r.Get<uint32_t>();
    info.triangle_count = r.Get<uint32_t>();
    info.surface_triangle_count = r.Get<uint32_t>();
    info.frame.origin_x = r.Get<double>();
    info.frame.origin_y = r.Get<double>();
    info.frame.quantum = r.Get<double>();
    info.frame.inverse_quantum = 1 / info.frame.quantum;
    info.bounds.min_x = r.Get<double>();
    info.bounds.min_y = r.Get<double>();
    info.bounds.max_x = r.Get<double>();
    info.bounds.max_y = r.Get<double>();
    info.mean_edge_length = r.Get<double>();
    info.has_blocked = r.Get<uint8_t>() != 0;
    info.shard_size = r.Get<double>();
    info.shard_origin.x = r.Get<double>();
    info.shard_origin.y = r.Get<double>();
    const auto shards = r.Get<uint32_t>();
    if (shards > 1'000'000) r.Fail(std::to_string(shards) + " shards");
    for (uint32_t i = 0; i < shards; ++i) {
        PackShardEntry e;
        e.file = r.GetString();
        e.shard.tile_x = r.Get<int32_t>();
        e.shard.tile_y = r.Get<int32_t>();
        e.shard.first_triangle = r.Get<uint32_t>();
        e.shard.triangle_count = r.Get<uint32_t>();
        e.shard.first_vertex = r.Get<uint32_t>();
        e.shard.vertex_count = r.Get<uint32_t>();
        e.file_bytes = r.Get<uint64_t>();
        e.checksum = r.Get<uint64_t>();
        info.shards.push_back(std::move(e));
    }
    info.index_file = r.GetString();
    info.index_bytes = r.Get<uint64_t>();
    info.index_checksum = r.Get<uint64_t>();
    PackMetadata& m = info.metadata;
    m.source_name = r.GetString();
    m.source_checksum = r.Get<uint64_t>();
    m.build_options = r.GetString();
    m.crs.wkt = r.GetString();
    m.crs.epsg = r.Get<int32_t>();
    m.crs.name = r.GetString();
    m.crs.geographic = r.Get<uint8_t>() != 0;
    m.crs.horizontal_unit = r.GetString();
    m.crs.vertical_unit = r.GetString();
    m.crs.scale = r.Get<double>();
    m.crs.offset = r.Get<double>();
    if (version >= 2) {
        m.crs.vertical_datum = r.GetString();
        m.has_footprint = r.Get<uint8_t>() != 0;
        m.footprint.min_x = r.Get<double>();
        m.footprint.min_y = r.Get<double>();
        m.footprint.max_x = r.Get<double>();
        m.footprint.max_y = r.Get<double>();
    }
    if (version >= 3) {
        LoneSamples& lone = m.lone_samples;
        lone.x0 = r.Get<double>();
        lone.y0 = r.Get<double>();
        lone.dx = r.Get<double>();
        lone.dy = r.Get<double>();
        const auto count = r.Get<uint64_t>();
        // Each takes 12 bytes: a count the payload cannot hold is a corrupted one.
        if (count > payload.size() / 12) r.Fail(std::to_string(count) + " lone samples");
        lone.samples.resize(count);
        for (LoneSamples::Sample& sample : lone.samples) {
            sample.column = r.Get<uint32_t>();
            sample.row = r.Get<uint32_t>();
            sample.height = r.Get<float>();
        }
    }
    if (version >= 4) {
        const auto layout = r.Get<uint8_t>();
        if (layout > 1) r.Fail("unknown layout " + std::to_string(layout));
        info.layout = static_cast<PackLayout>(layout);
        PackGridEntry& g = info.grid;
        g.columns = r.Get<uint32_t>();
        g.rows = r.Get<uint32_t>();
        g.first_column = r.Get<uint32_t>();
        g.first_row = r.Get<uint32_t>();
        g.x0 = r.Get<double>();
        g.y0 = r.Get<double>();
        g.dx = r.Get<double>();
        g.dy = r.Get<double>();
        g.file = r.GetString();
        g.file_bytes = r.Get<uint64_t>();
        g.checksum = r.Get<uint64_t>();
    }
    // A mesh has shards; a grid has its file and none.
    if (info.layout == PackLayout::kMesh && shards == 0) r.Fail("0 shards");
    if (info.layout == PackLayout::kGrid && (shards != 0 || info.grid.file.empty()))
        r.Fail("a grid-layout manifest with shards or without its grid file");
    if (!r.done()) r.Fail("unexpected bytes after the manifest's last field");
    return info;
}

}  // namespace terrain::pack
