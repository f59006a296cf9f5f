#include "pack_checks.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

namespace terrain::pack {
namespace {

// %g: "nan", "inf", "1e+300", as a person reads them.
std::string Num(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", v);
    return text;
}

std::string FileName(const std::string& path) {
    return std::filesystem::path(path).filename().string();
}

[[noreturn]] void Fail(const std::string& path, const std::string& fault) {
    throw PackError(path + ": " + fault);
}

void RequireFinite(const std::string& path, const char* what, double v) {
    if (!std::isfinite(v)) Fail(path, std::string("bad manifest: ") + what + " is " + Num(v));
}

void RequireUtf8(const std::string& path, const char* what, const std::string& text) {
    if (!IsValidUtf8(text))
        Fail(path, std::string("bad manifest: the ") + what +
                       " is not valid UTF-8 (the pack is corrupted, or was written by a tool that "
                       "does not check): '" +
                       text.substr(0, 80) + "'");
}

// A name in the pack's folder: no path separator, not "." or "..", no NUL (c_str() would cut it).
void RequirePlainName(const std::string& path, const char* what, const std::string& name) {
    RequireUtf8(path, what, name);
    if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos ||
        name.find('\0') != std::string::npos)
        Fail(path, std::string("bad manifest: the ") + what + " '" + name +
                       "' is not a file name in the pack's folder");
}

}  // namespace

void CheckPadding(std::string_view page, const std::string& path) {
    if (page.size() < sizeof(FileHeader)) return;  // CheckHeader reports the truncation
    FileHeader h;
    std::memcpy(&h, page.data(), sizeof h);
    for (uint8_t b : h.reserved)
        if (b != 0)
            Fail(path,
                 "the header's reserved bytes (48..63) are not zero: corrupted, or a format "
                 "this build does not know");
    const size_t end = std::min<size_t>(page.size(), kPage);
    for (size_t i = sizeof(FileHeader); i < end; ++i)
        if (page[i] != 0)
            Fail(path, "byte " + std::to_string(i) +
                           " of the header page is not zero (bytes 64..4095 are padding): "
                           "corrupted");
}

void CheckManifestValues(const PackInfo& info, const std::string& path) {
    const LatticeFrame& f = info.frame;
    RequireFinite(path, "the lattice origin x", f.origin_x);
    RequireFinite(path, "the lattice origin y", f.origin_y);
    // The lattice needs a power of two: then snapping and ToWorld are exact scalings, and the
    // inverse is exact (the reader computes it; it must neither overflow nor round).
    int exponent = 0;
    const bool power_of_two =
        std::isfinite(f.quantum) && f.quantum > 0 && std::frexp(f.quantum, &exponent) == 0.5;
    if (!power_of_two || !std::isfinite(f.inverse_quantum) || f.quantum * f.inverse_quantum != 1)
        Fail(path, "bad manifest: the lattice quantum " + Num(f.quantum) +
                       " is not a finite, positive power of two with an exact inverse");

    const Bounds& b = info.bounds;
    for (const double v : {b.min_x, b.min_y, b.max_x, b.max_y})
        if (!std::isfinite(v))
            Fail(path, "bad manifest: the bounds (x " + Num(b.min_x) + " .. " + Num(b.max_x) +
                           ", y " + Num(b.min_y) + " .. " + Num(b.max_y) + ") are not finite");
    if (!(b.min_x <= b.max_x && b.min_y <= b.max_y))
        Fail(path, "bad manifest: the bounds' minimum exceeds their maximum (x " + Num(b.min_x) +
                       " .. " + Num(b.max_x) + ", y " + Num(b.min_y) + " .. " + Num(b.max_y) + ")");
    // The bounds on the lattice: the vertices in them must be within the limit that keeps the
    // int64 orientation predicates exact (one unit of slack for the snap).
    const double limit = double(TriangleMesh::kLatticeLimit) + 1;
    for (const double lx : {f.ToLatticeX(b.min_x), f.ToLatticeX(b.max_x)})
        for (const double ly : {f.ToLatticeY(b.min_y), f.ToLatticeY(b.max_y)})
            if (!(std::fabs(lx) <= limit && std::fabs(ly) <= limit))
                Fail(path, "bad manifest: the bounds lie outside the lattice's range (quantum " +
                               Num(f.quantum) + ", origin " + Num(f.origin_x) + ", " +
                               Num(f.origin_y) + ")");

    if (!std::isfinite(info.mean_edge_length) || info.mean_edge_length < 0)
        Fail(path, "bad manifest: the mean edge length is " + Num(info.mean_edge_length));
    if (!std::isfinite(info.shard_size) || info.shard_size < 0)
        Fail(path, "bad manifest: the shard size is " + Num(info.shard_size));
    RequireFinite(path, "the shard grid's origin x", info.shard_origin.x);
    RequireFinite(path, "the shard grid's origin y", info.shard_origin.y);
    if (info.vertex_count == 0 || info.triangle_count == 0 || info.surface_triangle_count == 0)
        Fail(path, "bad manifest: " + std::to_string(info.vertex_count) + " vertices and " +
                       std::to_string(info.triangle_count) + " triangles: an empty terrain");

    const PackMetadata& m = info.metadata;
    RequireFinite(path, "the vertical scale", m.crs.scale);
    RequireFinite(path, "the vertical offset", m.crs.offset);
    if (m.crs.epsg < 0 || m.crs.epsg > 999'999)
        Fail(path, "bad manifest: EPSG code " + std::to_string(m.crs.epsg) + " is not one");
    RequireUtf8(path, "source name", m.source_name);
    RequireUtf8(path, "build options", m.build_options);
    RequireUtf8(path, "CRS WKT", m.crs.wkt);
    RequireUtf8(path, "CRS name", m.crs.name);
    RequireUtf8(path, "horizontal unit", m.crs.horizontal_unit);
    RequireUtf8(path, "vertical unit", m.crs.vertical_unit);
    RequireUtf8(path, "vertical datum", m.crs.vertical_datum);
    const Bounds& fp = m.footprint;
    if (m.has_footprint &&
        !(std::isfinite(fp.min_x) && std::isfinite(fp.min_y) && std::isfinite(fp.max_x) &&
          std::isfinite(fp.max_y) && fp.min_x <= fp.max_x && fp.min_y <= fp.max_y)) {
        throw PackError(path + ": the footprint is not a finite rectangle");
    }
    if (!m.lone_samples.WellFormed())
        throw PackError(path + ": the lone samples are not sorted, unique and finite");
    for (const PackShardEntry& e : info.shards) RequirePlainName(path, "shard file name", e.file);
    if (info.layout == PackLayout::kGrid) {
        RequirePlainName(path, "grid file name", info.grid.file);
    } else {
        RequirePlainName(path, "index file name", info.index_file);
    }
}

void CheckShardTables(const PackInfo& info, const MeshShard& s, const MeshVertex* vertices,
                      const TriangleRecord* triangles, const TriangleAttributes* attributes,
                      const std::string& path, TableTally& tally) {
    const LatticeFrame& f = info.frame;
    const Bounds& b = info.bounds;
    const int32_t limit = TriangleMesh::kLatticeLimit;
    for (uint32_t v = s.first_vertex; v < s.first_vertex + s.vertex_count; ++v) {
        const MeshVertex& mv = vertices[v];
        if (!std::isfinite(mv.z))
            Fail(path,
                 "vertex " + std::to_string(v) + " has a non-finite height (" + Num(mv.z) + ")");
        if (mv.xy.x < -limit || mv.xy.x > limit || mv.xy.y < -limit || mv.xy.y > limit)
            Fail(path, "vertex " + std::to_string(v) + " lies at lattice position (" +
                           std::to_string(mv.xy.x) + ", " + std::to_string(mv.xy.y) +
                           "), beyond the lattice's limit of +-" + std::to_string(limit));
        // Snapping moves a point by at most half a quantum: a vertex more than a quantum outside
        // the bounds was not written from them.
        const Vec2 w = f.ToWorld(mv.xy.x, mv.xy.y);
        if (w.x < b.min_x - f.quantum || w.x > b.max_x + f.quantum || w.y < b.min_y - f.quantum ||
            w.y > b.max_y + f.quantum)
            Fail(path, "vertex " + std::to_string(v) + " at (" + Num(w.x) + ", " + Num(w.y) +
                           ") lies outside the manifest's bounds (x " + Num(b.min_x) + " .. " +
                           Num(b.max_x) + ", y " + Num(b.min_y) + " .. " + Num(b.max_y) + ")");
    }
    for (uint32_t t = s.first_triangle; t < s.first_triangle + s.triangle_count; ++t) {
        for (size_t k = 0; k < 3; ++k) {
            const uint32_t v = triangles[t].v[k];
            const TriangleId n = triangles[t].n[k];
            if (v >= info.vertex_count)
                Fail(path, "triangle " + std::to_string(t) + " names vertex " + std::to_string(v) +
                               ", out of range (the pack has " + std::to_string(info.vertex_count) +
                               ")");
            if (n != kNoTriangle && n >= info.triangle_count)
                Fail(path, "triangle " + std::to_string(t) + " names neighbour " +
                               std::to_string(n) + ", out of range (the pack has " +
                               std::to_string(info.triangle_count) + ")");
        }
        if (attributes[t].blocked()) {
            if (tally.blocked++ == 0) {
                tally.first_blocked = t;
                tally.first_blocked_file = FileName(path);
            }
        }
    }
}

void CheckBlockedAgrees(const PackInfo& info, const TableTally& tally,
                        const std::string& manifest_path) {
    if (!info.has_blocked && tally.blocked > 0)
        Fail(manifest_path, "the manifest says no triangle is blocked, but " +
                                std::to_string(tally.blocked) + " are (the first is triangle " +
                                std::to_string(tally.first_blocked) + ", in " +
                                tally.first_blocked_file + ")");
    if (info.has_blocked && tally.blocked == 0)
        Fail(manifest_path, "the manifest says some triangles are blocked, but none is");
}

}  // namespace terrain::pack
