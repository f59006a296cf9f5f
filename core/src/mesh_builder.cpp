#include "terrain/mesh_builder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>
#include <utility>

#include "mesh_checks.h"
#include "terrain/predicates.h"

namespace terrain {

const char* ToString(BuildError error) {
    switch (error) {
        case BuildError::kNone:
            return "ok";
        case BuildError::kEmptyInput:
            return "empty input";
        case BuildError::kBadAttributes:
            return "bad attributes";
        case BuildError::kNonFinitePoint:
            return "non-finite point";
        case BuildError::kIndexOutOfRange:
            return "index out of range";
        case BuildError::kTooLarge:
            return "too large";
        case BuildError::kConflictingHeights:
            return "conflicting heights";
        case BuildError::kNonManifoldEdge:
            return "non-manifold edge";
        case BuildError::kOverlap:
            return "overlapping triangles";
    }
    return "unknown";
}

size_t TriangleMesh::MemoryBytes() const {
    return size_t{t_.vertex_count} * sizeof(MeshVertex) +
           size_t{t_.triangle_count} * (sizeof(TriangleRecord) + sizeof(TriangleAttributes));
}

TriangleMesh TriangleMesh::FromTables(MeshTables tables) {
    TriangleMesh mesh;
    mesh.t_ = std::move(tables);
    return mesh;
}

namespace {

BuildResult Fail(BuildError error, std::string message) {
    BuildResult result;
    result.error = error;
    result.message = std::string(ToString(error)) + ": " + std::move(message);
    return result;
}

// A power of two such that the footprint, centred on the origin, spans at most
// +-(kLatticeLimit - 2) lattice units; the margin leaves room for queries snapped just outside.
double ChooseQuantum(const Bounds& b) {
    // Floored so that 1 / quantum stays finite: a footprint narrower than 2^-900 units (pixels of
    // denormal size in a damaged GeoTIFF, found by fuzzing) merges its points instead of
    // overflowing the lattice arithmetic.
    const double half = std::max({b.width(), b.height(), 0x1p-900}) / 2;
    const double limit = TriangleMesh::kLatticeLimit - 2;
    double q = std::exp2(std::ceil(std::log2(half / limit)));
    while (half / q > limit) q *= 2;
    return q;
}

uint64_t Spread(uint32_t v) {
    uint64_t x = v;
    x = (x | (x << 16)) & 0x0000FFFF0000FFFFull;
    x = (x | (x << 8)) & 0x00FF00FF00FF00FFull;
    x = (x | (x << 4)) & 0x0F0F0F0F0F0F0F0Full;
    x = (x | (x << 2)) & 0x3333333333333333ull;
    x = (x | (x << 1)) & 0x5555555555555555ull;
    return x;
}

uint64_t Morton(int64_t x, int64_t y) {
    // Lattice coordinates are in [-2^29, 2^29]: shift them to unsigned 30-bit values.
    const auto ux = static_cast<uint32_t>(x + TriangleMesh::kLatticeLimit);
    const auto uy = static_cast<uint32_t>(y + TriangleMesh::kLatticeLimit);
    return Spread(ux) | (Spread(uy) << 1);
}

std::string Num(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", v);
    return text;
}

std::string PointText(const Vec3& p) {
    return "(" + std::to_string(p.x) + ", " + std::to_string(p.y) + ")";
}

}  // namespace

LatticeFrame LatticeFrameFor(const Bounds& bounds) {
    LatticeFrame frame;
    frame.origin_x = (bounds.min_x + bounds.max_x) / 2;
    frame.origin_y = (bounds.min_y + bounds.max_y) / 2;
    frame.quantum = ChooseQuantum(bounds);
    frame.inverse_quantum = 1 / frame.quantum;
    return frame;
}

// Fills a TriangleMesh's private tables; the only writer of TriangleMesh.
class MeshAssembler {
  public:
    static BuildResult Build(const MeshInput& input, const BuildOptions& options);

  private:
    struct Storage {
        HugeVector<MeshVertex> vertices;
        HugeVector<TriangleRecord> triangles;
        HugeVector<TriangleAttributes> attributes;
    };
    static void Publish(MeshTables& tables, const std::shared_ptr<Storage>& storage,
                        uint32_t surface_triangles);
    static void PadShards(MeshTables& tables, Storage& storage,
                          const std::vector<uint32_t>& tile_of, uint32_t tiles_x,
                          BuildReport& report);
};

BuildResult MeshAssembler::Build(const MeshInput& input, const BuildOptions& options) {
    const auto& pts = input.points;
    const auto& tris = input.triangles;
    if (pts.empty() || tris.empty()) {
        return Fail(BuildError::kEmptyInput,
                    "the input has " + std::to_string(pts.size()) + " points and " +
                        std::to_string(tris.size()) +
                        " triangles; a terrain needs at least one of each");
    }
    if (!input.attributes.empty() && input.attributes.size() != tris.size()) {
        return Fail(BuildError::kBadAttributes, std::to_string(input.attributes.size()) +
                                                    " attributes for " +
                                                    std::to_string(tris.size()) + " triangles");
    }
    if (pts.size() >= (1u << 31) || tris.size() >= (1u << 31)) {
        return Fail(BuildError::kTooLarge, "at most 2^31 - 1 points and triangles");
    }

    // Referenced points: bounds, finiteness.
    std::vector<uint8_t> used(pts.size(), 0);
    for (size_t t = 0; t < tris.size(); ++t) {
        for (uint32_t v : tris[t]) {
            if (v >= pts.size()) {
                return Fail(BuildError::kIndexOutOfRange, "triangle " + std::to_string(t) +
                                                              " names point " + std::to_string(v) +
                                                              " of " + std::to_string(pts.size()));
            }
            used[v] = 1;
        }
    }
    BuildResult result;
    BuildReport& report = result.report;
    Bounds bounds{INFINITY, INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < pts.size(); ++i) {
        if (!used[i]) {
            ++report.unused_points;
            continue;
        }
        const Vec3& p = pts[i];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
            return Fail(BuildError::kNonFinitePoint,
                        "point " + std::to_string(i) + " has a NaN or infinite coordinate");
        }
        if (std::fabs(p.x) > kMaxPlanCoordinate || std::fabs(p.y) > kMaxPlanCoordinate) {
            return Fail(BuildError::kNonFinitePoint,
                        "point " + std::to_string(i) + " lies at (" + Num(p.x) + ", " + Num(p.y) +
                            "), beyond the 1e15 units a terrain's coordinates may reach");
        }
        if (!std::isfinite(static_cast<float>(p.z))) {
            return Fail(BuildError::kNonFinitePoint,
                        "point " + std::to_string(i) + " has height " + Num(p.z) +
                            ", beyond a float's range (heights are stored as float)");
        }
        bounds.min_x = std::min(bounds.min_x, p.x);
        bounds.max_x = std::max(bounds.max_x, p.x);
        bounds.min_y = std::min(bounds.min_y, p.y);
        bounds.max_y = std::max(bounds.max_y, p.y);
    }

    TriangleMesh& mesh = result.mesh;
    MeshTables& tables = mesh.t_;
    tables.bounds = bounds;
    LatticeFrame& frame = tables.frame;
    frame = LatticeFrameFor(bounds);
    auto storage = std::make_shared<Storage>();
    auto& vertices = storage->vertices;

    // Snap, then merge points that share a lattice position.
    std::vector<uint32_t> order;
    order.reserve(pts.size());
    std::vector<LatticePoint> snapped(pts.size());
    for (uint32_t i = 0; i < pts.size(); ++i) {
        if (!used[i]) continue;
        snapped[i] = frame.Snap({pts[i].x, pts[i].y});
        order.push_back(i);
    }
    auto lattice_less = [&](uint32_t a, uint32_t b) {
        const LatticePoint pa = snapped[a], pb = snapped[b];
        if (options.reorder) {
            const uint64_t ma = Morton(pa.x, pa.y), mb = Morton(pb.x, pb.y);
            if (ma != mb) return ma < mb;
            return a < b;
        }
        return pa.y != pb.y ? pa.y < pb.y : pa.x != pb.x ? pa.x < pb.x : a < b;
    };
    std::sort(order.begin(), order.end(), lattice_less);
    std::vector<uint32_t> remap(pts.size(), 0);
    std::vector<std::pair<uint32_t, uint32_t>> first_of;  // (new vertex, first input point)
    for (size_t k = 0; k < order.size(); ++k) {
        const uint32_t i = order[k];
        if (k > 0 && snapped[order[k - 1]] == snapped[i]) {
            const uint32_t keep = first_of.back().second;
            if (static_cast<float>(pts[keep].z) != static_cast<float>(pts[i].z)) {
                return Fail(BuildError::kConflictingHeights,
                            "points " + std::to_string(keep) + " and " + std::to_string(i) +
                                " share the plan position " + PointText(pts[i]) +
                                " but have heights " + std::to_string(pts[keep].z) + " and " +
                                std::to_string(pts[i].z) +
                                "; a terrain has one height per position");
            }
            ++report.merged_duplicate_points;
            remap[i] = first_of.back().first;
            continue;
        }
        const auto v = static_cast<uint32_t>(vertices.size());
        vertices.push_back({snapped[i], static_cast<float>(pts[i].z)});
        first_of.emplace_back(v, i);
        remap[i] = v;
    }

    // The shard grid: square tiles of shard_size from the bounds' lower-left corner.
    const bool sharded = options.shard_size > 0 && std::isfinite(options.shard_size);
    const auto tiles_x =
        sharded ? static_cast<int64_t>(bounds.width() / options.shard_size) + 1 : 1;
    const auto tiles_y =
        sharded ? static_cast<int64_t>(bounds.height() / options.shard_size) + 1 : 1;
    if (tiles_x * tiles_y > 1'000'000) {
        return Fail(BuildError::kTooLarge, "shard size " + std::to_string(options.shard_size) +
                                               " makes more than 10^6 shards");
    }

    // Triangles: drop degenerate ones, turn clockwise ones.
    struct Candidate {
        std::array<uint32_t, 3> v;
        uint32_t input;
        uint32_t tile;
        uint64_t key;
    };
    std::vector<Candidate> kept;
    kept.reserve(tris.size());
    for (uint32_t t = 0; t < tris.size(); ++t) {
        std::array<uint32_t, 3> v{remap[tris[t][0]], remap[tris[t][1]], remap[tris[t][2]]};
        const LatticePoint a = vertices[v[0]].xy, b = vertices[v[1]].xy, c = vertices[v[2]].xy;
        const int64_t area2 = DoubleArea(a, b, c);
        if (area2 == 0) {
            ++report.removed_degenerate;
            continue;
        }
        if (area2 < 0) {
            std::swap(v[1], v[2]);
            ++report.flipped_orientation;
        }
        const int64_t cx = (int64_t{a.x} + b.x + c.x) / 3, cy = (int64_t{a.y} + b.y + c.y) / 3;
        uint32_t tile = 0;
        if (sharded) {
            const Vec2 w = frame.ToWorld(double(cx), double(cy));
            const int64_t tx = std::clamp<int64_t>(
                static_cast<int64_t>((w.x - bounds.min_x) / options.shard_size), 0, tiles_x - 1);
            const int64_t ty = std::clamp<int64_t>(
                static_cast<int64_t>((w.y - bounds.min_y) / options.shard_size), 0, tiles_y - 1);
            tile = static_cast<uint32_t>(ty * tiles_x + tx);
        }
        kept.push_back({v, t, tile, options.reorder ? Morton(cx, cy) : t});
    }
    if (kept.empty()) {
        return Fail(BuildError::kEmptyInput, "every triangle has zero area in plan view");
    }
    if (options.reorder || sharded) {
        std::stable_sort(kept.begin(), kept.end(), [](const Candidate& a, const Candidate& b) {
            return a.tile != b.tile ? a.tile < b.tile : a.key < b.key;
        });
    }
    const auto n = static_cast<uint32_t>(kept.size());
    std::vector<std::array<uint32_t, 3>> corners(n);
    std::vector<uint32_t> tile_of(n);
    auto& attributes = storage->attributes;
    attributes.resize(n);
    report.input_triangle.resize(n);
    for (uint32_t t = 0; t < n; ++t) {
        corners[t] = kept[t].v;
        tile_of[t] = kept[t].tile;
        report.input_triangle[t] = kept[t].input;
        if (!input.attributes.empty()) attributes[t] = input.attributes[kept[t].input];
        tables.has_blocked = tables.has_blocked || attributes[t].blocked();
    }
    kept = {};

    // Drop vertices that only degenerate triangles used, keeping the order; with shards, put
    // each vertex in the shard of the first triangle that uses it.
    {
        std::vector<uint32_t> owner(vertices.size(), UINT32_MAX);
        for (uint32_t t = 0; t < n; ++t)
            for (uint32_t v : corners[t]) owner[v] = std::min(owner[v], tile_of[t]);
        std::vector<uint32_t> keep;
        for (uint32_t v = 0; v < vertices.size(); ++v) {
            if (owner[v] == UINT32_MAX) {
                ++report.unused_points;
            } else {
                keep.push_back(v);
            }
        }
        if (sharded) {
            std::stable_sort(keep.begin(), keep.end(),
                             [&](uint32_t a, uint32_t b) { return owner[a] < owner[b]; });
        }
        std::vector<uint32_t> vmap(vertices.size(), 0);
        HugeVector<MeshVertex> ordered(keep.size());
        for (uint32_t k = 0; k < keep.size(); ++k) {
            ordered[k] = vertices[keep[k]];
            vmap[keep[k]] = k;
        }
        vertices = std::move(ordered);
        for (auto& tri : corners)
            for (uint32_t& v : tri) v = vmap[v];
    }

    std::vector<std::array<TriangleId, 3>> neighbors;
    std::string fault = detail::BuildNeighbors(corners, neighbors);
    auto& records = storage->triangles;
    records.resize(n);
    for (uint32_t t = 0; t < n; ++t) records[t] = {corners[t], neighbors[t]};
    corners = {};
    neighbors = {};
    Publish(tables, storage, n);
    if (!fault.empty()) {
        const bool overlap = fault.rfind("overlap", 0) == 0;
        return Fail(overlap ? BuildError::kOverlap : BuildError::kNonManifoldEdge,
                    fault.substr(fault.find(':') + 2));
    }
    if (std::string overlap = detail::CheckNoOverlap(mesh, report.border_edges, report.components);
        !overlap.empty()) {
        return Fail(BuildError::kOverlap, std::move(overlap));
    }

    double length_sum = 0;
    for (TriangleId t = 0; t < n; ++t) {
        for (int i = 0; i < 3; ++i) {
            const LatticePoint a = mesh.corner(t, i), b = mesh.corner(t, (i + 1) % 3);
            length_sum += std::hypot(double(b.x) - a.x, double(b.y) - a.y);
        }
    }
    tables.mean_edge_length = length_sum / (3.0 * n) * frame.quantum;
    if (sharded) {
        tables.shard_size = options.shard_size;
        tables.shard_origin = {bounds.min_x, bounds.min_y};
        PadShards(tables, *storage, tile_of, static_cast<uint32_t>(tiles_x), report);
        Publish(tables, storage, n);
    }
    return result;
}

void MeshAssembler::Publish(MeshTables& tables, const std::shared_ptr<Storage>& storage,
                            uint32_t surface_triangles) {
    tables.vertices = storage->vertices.data();
    tables.vertex_count = static_cast<uint32_t>(storage->vertices.size());
    tables.triangles = storage->triangles.data();
    tables.attributes = storage->attributes.data();
    tables.triangle_count = static_cast<uint32_t>(storage->triangles.size());
    tables.surface_triangle_count = surface_triangles;
    if (tables.shards.empty())
        tables.shards = {{0, 0, 0, tables.triangle_count, 0, tables.vertex_count}};
    tables.storage = storage;
}

// Spreads the shards' id ranges to multiples of kShardAlignment, filling the gaps with padding:
// a padding triangle's corners are one vertex and its neighbours itself, so its edges are not
// border edges and no point lies in it; a padding vertex is a copy of a real one, used by none.
void MeshAssembler::PadShards(MeshTables& tables, Storage& storage,
                              const std::vector<uint32_t>& tile_of, uint32_t tiles_x,
                              BuildReport& report) {
    constexpr uint32_t kAlign = TriangleMesh::kShardAlignment;
    auto align = [](uint64_t v) { return (v + kAlign - 1) / kAlign * kAlign; };
    const auto n = static_cast<uint32_t>(storage.triangles.size());
    // Vertex owners, in the (already sorted) vertex order: the tile of the first triangle.
    std::vector<uint32_t> vertex_tile(storage.vertices.size(), UINT32_MAX);
    for (uint32_t t = 0; t < n; ++t)
        for (uint32_t v : storage.triangles[t].v)
            vertex_tile[v] = std::min(vertex_tile[v], tile_of[t]);

    std::vector<MeshShard> shards;
    std::vector<uint32_t> tmap(n), vmap(storage.vertices.size());
    uint64_t next_t = 0, next_v = 0;
    uint32_t t = 0, v = 0;
    while (t < n) {
        const uint32_t tile = tile_of[t];
        MeshShard shard;
        shard.tile_x = static_cast<int32_t>(tile % tiles_x);
        shard.tile_y = static_cast<int32_t>(tile / tiles_x);
        shard.first_triangle = static_cast<uint32_t>(next_t);
        shard.first_vertex = static_cast<uint32_t>(next_v);
        for (; t < n && tile_of[t] == tile; ++t) tmap[t] = static_cast<uint32_t>(next_t++);
        for (; v < vertex_tile.size() && vertex_tile[v] == tile; ++v)
            vmap[v] = static_cast<uint32_t>(next_v++);
        next_t = align(next_t);
        next_v = align(next_v);
        shard.triangle_count = static_cast<uint32_t>(next_t) - shard.first_triangle;
        shard.vertex_count = static_cast<uint32_t>(next_v) - shard.first_vertex;
        shards.push_back(shard);
    }
    HugeVector<TriangleRecord> records(next_t);
    HugeVector<TriangleAttributes> attributes(next_t);
    HugeVector<MeshVertex> vertices(next_v);
    std::vector<uint32_t> input(next_t, UINT32_MAX);
    for (const MeshShard& shard : shards) {
        // A shard may own no vertex (every corner of its triangles belongs to an earlier one);
        // its first_vertex is then the next shard's, or past the last vertex for the last shard,
        // so its padding uses vertex 0, which the first shard always owns.
        const uint32_t corner = shard.vertex_count > 0 ? shard.first_vertex : 0;
        for (uint32_t k = 0; k < shard.triangle_count; ++k) {
            const TriangleId id = shard.first_triangle + k;
            records[id] = {{corner, corner, corner}, {id, id, id}};
        }
    }
    for (uint32_t old = 0; old < n; ++old) {
        TriangleRecord r = storage.triangles[old];
        for (uint32_t& c : r.v) c = vmap[c];
        for (TriangleId& nb : r.n)
            if (nb != kNoTriangle) nb = tmap[nb];
        records[tmap[old]] = r;
        attributes[tmap[old]] = storage.attributes[old];
        input[tmap[old]] = report.input_triangle[old];
    }
    std::vector<uint8_t> real(next_v, 0);
    for (uint32_t old = 0; old < storage.vertices.size(); ++old) {
        vertices[vmap[old]] = storage.vertices[old];
        real[vmap[old]] = 1;
    }
    // Padding vertices copy a real one, so that the vertices' bounds stay the surface's.
    for (uint32_t k = 0; k < next_v; ++k)
        if (!real[k]) vertices[k] = vertices[vmap[0]];
    storage.triangles = std::move(records);
    storage.attributes = std::move(attributes);
    storage.vertices = std::move(vertices);
    report.input_triangle = std::move(input);
    tables.shards = std::move(shards);
}

BuildResult BuildMesh(const MeshInput& input, const BuildOptions& options) {
    return MeshAssembler::Build(input, options);
}

}  // namespace terrain
