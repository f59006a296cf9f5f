// The builder's topology and overlap checks (internal).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "terrain/mesh.h"

namespace terrain::detail {

// Fills neighbors from the triangles in O(n) through per-vertex corner lists. Returns "" on
// success, else "non-manifold: ..." or "overlap: ..." with where.
std::string BuildNeighbors(const std::vector<std::array<uint32_t, 3>>& triangles,
                           std::vector<std::array<TriangleId, 3>>& neighbors);

// Checks that no two triangles overlap in plan view: every vertex fan winds at most once, the
// border does not cross itself, and no piece of the mesh lies over another. Returns "" or a
// message naming the place. Counts border edges and edge-connected components.
std::string CheckNoOverlap(const TriangleMesh& mesh, uint32_t& border_edges, uint32_t& components);

}  // namespace terrain::detail
