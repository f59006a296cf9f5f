// BuildMesh: validates an indexed triangle list and builds a TriangleMesh with its tables.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "terrain/mesh.h"
#include "terrain/types.h"

namespace terrain {

// Plan coordinates beyond this are refused (kNonFinitePoint): 1e15 m is 7000 astronomical units,
// and past it areas overflow and a double holds a position only to an eighth of a unit. Heights
// must fit a float (the mesh stores them as one).
inline constexpr double kMaxPlanCoordinate = 1e15;

// An indexed triangle list in the source CRS. Triangles may be given in either winding.
struct MeshInput {
    std::vector<Vec3> points;
    std::vector<std::array<uint32_t, 3>> triangles;
    // Empty, or one per input triangle.
    std::vector<TriangleAttributes> attributes;
};

struct BuildOptions {
    // Sort vertices and triangles in Morton (Z-curve) order of their plan position, so that
    // triangles near each other on the ground are near each other in memory.
    bool reorder = true;
    // Split the mesh into square shards of this side (source-CRS units), each triangle in the
    // shard of its centroid and each vertex in the shard of the first triangle that uses it;
    // ids of a shard are contiguous and start at a multiple of TriangleMesh::kShardAlignment.
    // 0: one shard, no padding.
    double shard_size = 0;
};

// What the builder repaired, counted; repairs never change the surface.
struct BuildReport {
    uint32_t merged_duplicate_points = 0;  // same plan position and height: one vertex kept
    uint32_t removed_degenerate = 0;       // zero area in plan view (repeated or collinear points)
    uint32_t flipped_orientation = 0;      // clockwise in plan view: turned counter-clockwise
    uint32_t unused_points = 0;            // referenced by no triangle: dropped
    uint32_t border_edges = 0;
    uint32_t components = 0;  // edge-connected pieces of the footprint
    // input_triangle[t] is the input index of mesh triangle t (UINT32_MAX for padding).
    std::vector<uint32_t> input_triangle;
};

enum class BuildError : uint8_t {
    kNone,
    kEmptyInput,
    kBadAttributes,       // attributes given, but not one per triangle
    kNonFinitePoint,      // NaN or infinite coordinate, or one beyond kMaxPlanCoordinate or float
    kIndexOutOfRange,     // a triangle names a point that does not exist
    kTooLarge,            // more than 2^31 triangles or points
    kConflictingHeights,  // two points at one plan position with different heights
    kNonManifoldEdge,     // an edge shared by more than two triangles
    kOverlap,             // triangles overlap in plan view (folded edge, fan over 360 deg, ...)
};

[[nodiscard]] const char* ToString(BuildError error);

struct BuildResult {
    BuildError error = BuildError::kNone;
    std::string message;  // what is wrong and where, for a person; empty on success
    TriangleMesh mesh;
    BuildReport report;
    [[nodiscard]] bool ok() const { return error == BuildError::kNone; }
};

// Validates `input` and builds the mesh in O(n log n). Never throws for bad input: the result
// names the fault. Degenerate triangles, duplicate points and clockwise triangles are repaired
// and counted; everything else that is not a terrain (a single-valued surface over the plan)
// is an error.
// The lattice BuildMesh puts a mesh on, from the bounds of its triangles' points: the origin at
// their centre and the smallest power-of-two quantum that keeps them within the lattice's range.
[[nodiscard]] LatticeFrame LatticeFrameFor(const Bounds& bounds);

[[nodiscard]] BuildResult BuildMesh(const MeshInput& input, const BuildOptions& options = {});

}  // namespace terrain
