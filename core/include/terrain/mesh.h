// TriangleMesh: an immutable triangulated terrain with its neighbour table.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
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
class TriangleMesh {
  public:
    static constexpr int32_t kLatticeLimit = 1 << 29;

    TriangleMesh() = default;

    [[nodiscard]] uint32_t triangle_count() const {
        return static_cast<uint32_t>(triangles_.size());
    }
    [[nodiscard]] uint32_t vertex_count() const { return static_cast<uint32_t>(vertices_.size()); }
    [[nodiscard]] const LatticeFrame& frame() const { return frame_; }
    // Bounds of the vertices in the source CRS.
    [[nodiscard]] const Bounds& bounds() const { return bounds_; }

    [[nodiscard]] const std::array<uint32_t, 3>& triangle(TriangleId t) const {
        return triangles_[t].v;
    }
    [[nodiscard]] const std::array<TriangleId, 3>& neighbors(TriangleId t) const {
        return triangles_[t].n;
    }
    [[nodiscard]] const MeshVertex& vertex(uint32_t v) const { return vertices_[v]; }
    [[nodiscard]] LatticePoint corner(TriangleId t, int i) const {
        return vertices_[triangles_[t].v[static_cast<size_t>(i)]].xy;
    }
    [[nodiscard]] TriangleAttributes attributes(TriangleId t) const { return attributes_[t]; }
    [[nodiscard]] bool blocked(TriangleId t) const { return attributes_[t].blocked(); }
    // Whether any triangle is blocked: locators skip path checks on meshes with none.
    [[nodiscard]] bool has_blocked() const { return has_blocked_; }

    // Whether lattice point p lies in triangle t, under the tie-break of EdgeAdmits: every point
    // of the footprint's interior lies in exactly one triangle; a point on the footprint's border
    // lies in at least one (at a border vertex, possibly two).
    [[nodiscard]] bool Contains(TriangleId t, LatticePoint p) const {
        const auto& v = triangles_[t].v;
        const auto& n = triangles_[t].n;
        const LatticePoint a = vertices_[v[0]].xy, b = vertices_[v[1]].xy, c = vertices_[v[2]].xy;
        return EdgeAdmits(a, b, p, n[0] == kNoTriangle) &&
               EdgeAdmits(b, c, p, n[1] == kNoTriangle) && EdgeAdmits(c, a, p, n[2] == kNoTriangle);
    }

    // The index i with neighbors(n)[i] == t; -1 if t and n are not neighbours.
    [[nodiscard]] int EdgeTowards(TriangleId n, TriangleId t) const {
        const auto& nb = triangles_[n].n;
        return nb[0] == t ? 0 : nb[1] == t ? 1 : nb[2] == t ? 2 : -1;
    }

    // Mean plan length of the triangles' edges, in source-CRS units.
    [[nodiscard]] double mean_edge_length() const { return mean_edge_length_; }

    // Bytes of the mesh's own tables (vertices, triangles, neighbours, attributes).
    [[nodiscard]] size_t MemoryBytes() const;

  private:
    friend class MeshAssembler;

    LatticeFrame frame_;
    Bounds bounds_;
    // A triangle's corners and neighbours side by side: a walk step into a triangle reads one
    // 24-byte record (and the one new vertex), not two tables.
    struct TriangleRecord {
        std::array<uint32_t, 3> v;
        std::array<TriangleId, 3> n;
    };
    HugeVector<MeshVertex> vertices_;
    HugeVector<TriangleRecord> triangles_;
    HugeVector<TriangleAttributes> attributes_;
    bool has_blocked_ = false;
    double mean_edge_length_ = 0;
};

}  // namespace terrain
