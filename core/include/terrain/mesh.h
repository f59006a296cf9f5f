// TriangleMesh: an immutable triangulated terrain with its neighbour table.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "terrain/huge_page_allocator.h"
#include "terrain/predicates.h"
#include "terrain/types.h"

namespace terrain {

// One vertex: plan position on the lattice and height in the source's vertical unit.
// Heights are float: exact for every raster type (Int16, Int32 below 2^24, Float32) and within
// half a float ulp of a decimal TIN height (under 0.12 mm below 4096 m).
struct MeshVertex {
    LatticePoint xy;
    float z = 0;
};

// The frame that maps source-CRS plan coordinates to the integer lattice:
//   lattice = round((world - origin) / quantum)
// quantum is a power of two, chosen per mesh so that the footprint spans at most 2^30 lattice
// units. A 1 km terrain gets a quantum of 2^-20 m (about 1 um), so positions move by at most half
// of that when they are snapped: far below a millimetre even at eastings over 2 x 10^7 m,
// because the origin is the footprint's centre.
struct LatticeFrame {
    double origin_x = 0;
    double origin_y = 0;
    double quantum = 1;
    double inverse_quantum = 1;  // exact: quantum is a power of two

    [[nodiscard]] double ToLatticeX(double x) const { return (x - origin_x) * inverse_quantum; }
    [[nodiscard]] double ToLatticeY(double y) const { return (y - origin_y) * inverse_quantum; }
    [[nodiscard]] Vec2 ToWorld(double lx, double ly) const {
        return {origin_x + lx * quantum, origin_y + ly * quantum};
    }
    // Snaps a finite position that lies within the lattice's range (ties to even).
    [[nodiscard]] LatticePoint Snap(Vec2 p) const {
        return {RoundToLattice(ToLatticeX(p.x)), RoundToLattice(ToLatticeY(p.y))};
    }

  private:
    // Round to nearest by the 1.5 * 2^52 trick: two additions, no libm call, on the hot path of
    // every query (IEEE arithmetic keeps the compiler from folding it: no -ffast-math here).
    // Valid for |v| < 2^51; lattice values stay below 2^30.
    static int32_t RoundToLattice(double v) {
        constexpr double kMagic = 6755399441055744.0;
        return static_cast<int32_t>(static_cast<int64_t>((v + kMagic) - kMagic));
    }
};

// Triangles are counter-clockwise in plan view. neighbors(t)[i] is the triangle across edge
// (v_i, v_{i+1 mod 3}) of t, or kNoTriangle on the footprint's border (Detour's convention:
// "the entry at index n represents the edge data for vertex[n] to vertex[n+1]").
//
// Built only by BuildMesh (mesh_builder.h), which validates the input; immutable afterwards, so
// any number of threads may query one mesh without locks.
// One shard of a mesh: a square tile of the plan and the contiguous id ranges of the triangles
// (by centroid) and vertices (by the first triangle that uses them) that belong to it. A pack
// (loader/pack) stores each shard in its own file. Ranges start at multiples of kShardAlignment
// ids (unused ids are padding: a padding triangle contains no point), so that each shard's part
// of every table can be memory-mapped in place.
struct MeshShard {
    int32_t tile_x = 0, tile_y = 0;                   // the tile's column and row in the shard grid
    uint32_t first_triangle = 0, triangle_count = 0;  // with padding
    uint32_t first_vertex = 0, vertex_count = 0;      // with padding
};

// A triangle's corners and neighbours side by side: a walk step into a triangle reads one
// 24-byte record (and the one new vertex), not two tables.
struct TriangleRecord {
    std::array<uint32_t, 3> v;
    std::array<TriangleId, 3> n;
};

// The tables of a mesh, for building one from storage it does not own (a memory-mapped pack).
// A terrain's numbers, whatever holds it: a mesh's tables (MeshTables), a grid layout
// (GridSurface::summary), a pack's manifest (PackInfo), GetTerrainInfo's answer. Kept in one
// struct, embedded as a base (so its fields read as the holder's own) and copied whole.
struct TerrainSummary {
    LatticeFrame frame;
    Bounds bounds;  // of the vertices (the samples on triangles)
    uint32_t vertex_count = 0;
    uint32_t triangle_count = 0;          // ids, padding or voids included
    uint32_t surface_triangle_count = 0;  // real triangles
    double mean_edge_length = 0;
    bool has_blocked = false;  // any triangle blocked

    // The summary part of a holder, to copy whole: `info.summary() = tables.summary()`.
    [[nodiscard]] TerrainSummary& summary() { return *this; }
    [[nodiscard]] const TerrainSummary& summary() const { return *this; }
};

struct MeshTables : TerrainSummary {
    const MeshVertex* vertices = nullptr;
    const TriangleRecord* triangles = nullptr;
    const TriangleAttributes* attributes = nullptr;
    double shard_size = 0;  // tile side in source-CRS units; 0: one shard
    Vec2 shard_origin;      // lower-left corner of tile (0, 0)
    std::vector<MeshShard> shards;
    std::shared_ptr<const void> storage;  // keeps the tables alive
};

// Triangles are counter-clockwise in plan view. neighbors(t)[i] is the triangle across edge
// (v_i, v_{i+1 mod 3}) of t, or kNoTriangle on the footprint's border (Detour's convention:
// "the entry at index n represents the edge data for vertex[n] to vertex[n+1]").
//
// Built by BuildMesh (mesh_builder.h), which validates the input, or over the tables of a pack;
// immutable afterwards, so any number of threads may query one mesh without locks. Copies share
// the tables.
class TriangleMesh {
  public:
    static constexpr int32_t kLatticeLimit = 1 << 29;
    static constexpr uint32_t kShardAlignment = 4096;

    TriangleMesh() = default;
    // Over existing tables (checked by the caller: loader/pack validates a pack's).
    [[nodiscard]] static TriangleMesh FromTables(MeshTables tables);

    // Triangle ids run from 0 to triangle_count() - 1, padding between shards included.
    [[nodiscard]] uint32_t triangle_count() const { return t_.triangle_count; }
    // The triangles of the surface itself, without padding.
    [[nodiscard]] uint32_t surface_triangle_count() const { return t_.surface_triangle_count; }
    [[nodiscard]] uint32_t vertex_count() const { return t_.vertex_count; }
    [[nodiscard]] const LatticeFrame& frame() const { return t_.frame; }
    // Bounds of the vertices in the source CRS.
    [[nodiscard]] const Bounds& bounds() const { return t_.bounds; }
    [[nodiscard]] const MeshTables& tables() const { return t_; }

    [[nodiscard]] const std::array<uint32_t, 3>& triangle(TriangleId t) const {
        return t_.triangles[t].v;
    }
    [[nodiscard]] const std::array<TriangleId, 3>& neighbors(TriangleId t) const {
        return t_.triangles[t].n;
    }
    [[nodiscard]] const TriangleRecord& record(TriangleId t) const { return t_.triangles[t]; }
    [[nodiscard]] const MeshVertex& vertex(uint32_t v) const { return t_.vertices[v]; }
    [[nodiscard]] LatticePoint corner(TriangleId t, int i) const {
        return t_.vertices[t_.triangles[t].v[static_cast<size_t>(i)]].xy;
    }
    [[nodiscard]] TriangleAttributes attributes(TriangleId t) const { return t_.attributes[t]; }
    [[nodiscard]] bool blocked(TriangleId t) const { return t_.attributes[t].blocked(); }
    // Whether any triangle is blocked: locators skip path checks on meshes with none.
    [[nodiscard]] bool has_blocked() const { return t_.has_blocked; }

    // Whether lattice point p lies in triangle t, under the tie-break of EdgeAdmits: every point
    // of the footprint's interior lies in exactly one triangle; a point on the footprint's border
    // lies in at least one (at a border vertex, possibly two).
    [[nodiscard]] bool Contains(TriangleId t, LatticePoint p) const {
        const auto& v = t_.triangles[t].v;
        const auto& n = t_.triangles[t].n;
        const LatticePoint a = t_.vertices[v[0]].xy, b = t_.vertices[v[1]].xy,
                           c = t_.vertices[v[2]].xy;
        return EdgeAdmits(a, b, p, n[0] == kNoTriangle) &&
               EdgeAdmits(b, c, p, n[1] == kNoTriangle) && EdgeAdmits(c, a, p, n[2] == kNoTriangle);
    }

    // The index i with neighbors(n)[i] == t; -1 if t and n are not neighbours.
    [[nodiscard]] int EdgeTowards(TriangleId n, TriangleId t) const {
        const auto& nb = t_.triangles[n].n;
        return nb[0] == t ? 0 : nb[1] == t ? 1 : nb[2] == t ? 2 : -1;
    }

    // Mean plan length of the triangles' edges, in source-CRS units.
    [[nodiscard]] double mean_edge_length() const { return t_.mean_edge_length; }
    [[nodiscard]] const std::vector<MeshShard>& shards() const { return t_.shards; }

    // Bytes of the mesh's own tables (vertices, triangles, neighbours, attributes).
    [[nodiscard]] size_t MemoryBytes() const;

  private:
    friend class MeshAssembler;
    MeshTables t_;
};

}  // namespace terrain
