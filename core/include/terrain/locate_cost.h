// What one query cost: the counters the paper reports and a little more.
#pragma once

#include <cstdint>

namespace terrain {

// Which part of a locator answered (the paper's zones, then ours).
enum class Zone : uint8_t {
    kNone = 0,
    kLastTriangle = 1,    // zone 1: the entity's last triangle
    kEdgeNeighbor = 2,    // zone 2: one of its 3 edge-neighbours
    kVertexNeighbor = 3,  // zone 3: one of the remaining triangles around its vertices
    kPath = 4,            // the intermediate path: a walk from the last position
    kIndex = 5,           // a global search structure (grid index, quadtree, ray cast)
    kScan = 6,            // testing every triangle
};

[[nodiscard]] const char* ToString(Zone zone);

struct LocateCost {
    uint32_t triangle_tests = 0;  // point-in-triangle tests (the paper's "comparisons")
    uint32_t node_tests = 0;      // bounding-box, tree-node or grid-cell tests
    uint32_t walk_triangles = 0;  // triangles entered by a walk (the intermediate path)
    uint32_t turn_tests = 0;      // extra orientation tests a walk used to choose an exit edge
    Zone zone = Zone::kNone;
};

}  // namespace terrain
