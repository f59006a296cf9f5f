// One locator over one walk: its time and costs per query (Pass), and its answers against the
// brute-force oracle's (OracleAnswers, Mismatches).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "terrain/locator.h"
#include "terrain/tools/random_waypoint.h"

namespace terrain::bench {

struct Run {
    double ns_per_query = 0;
    double tests = 0, nodes = 0, walked = 0;  // per query
    uint64_t not_ok = 0;
};

// One pass over the walk with fresh sessions seeded at the starts (not timed). Each round of
// the walkers (one position each) goes to the locator as one batch, as a simulation host sends
// one message per tick; locators without a batch path answer it one by one. First, untimed, the
// walk's first `warmup_queries` (at most a quarter of it) from fresh sessions too: the locators
// take turns, so without it each would start on caches the one before it filled (on the bundled
// 88k-triangle DEM a locator after CGAL's measured 8% slower than the same one after nas).
[[nodiscard]] Run Pass(const Locator& locator, const tools::Walk& walk,
                       std::vector<Session>& sessions, size_t warmup_queries = 0);

// The brute-force oracle's answer to each of the first `sample` queries: the first triangle
// (in index order) that contains it, or kNoTriangle. The benchmark's terrains have no blocked
// triangles, so the answer does not depend on the path, and one oracle run serves every locator.
[[nodiscard]] std::vector<TriangleId> OracleAnswers(const TriangleMesh& mesh,
                                                    const tools::Walk& walk, uint64_t sample);

struct Agreement {
    uint64_t mismatches = 0;
    uint64_t tolerated = 0;  // ray casters: a neighbour sharing a vertex, height within 1 mm
};

// Disagreements with the oracle's `answers` (to the walk's first queries), run with the walk's
// own sessions, one per walker.
[[nodiscard]] Agreement Mismatches(const Locator& locator, const tools::Walk& walk,
                                   const std::vector<TriangleId>& answers, size_t walkers);

// Whether a locator casts float32 rays (Embree, Bullet): on a shared edge it may answer the
// neighbouring triangle, a float rounding away (the tolerance tests/baseline states).
[[nodiscard]] inline bool IsRayCaster(std::string_view name) {
    return name == "embree" || name.starts_with("bullet-");
}

}  // namespace terrain::bench
