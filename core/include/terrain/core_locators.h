// The core's locators: the brute-force oracle, the grid index on its own, and the neighbouring
// area search in the paper's order ("nas-zones") and ours ("nas").
#pragma once

#include "terrain/locator.h"

namespace terrain {

// Tests every triangle in index order and returns the first that contains the point: the
// oracle of the tests (Performer's collision detection in the paper's table, in spirit).
class BruteForceLocator final : public Locator {
  public:
    using Locator::Locator;
    [[nodiscard]] std::string_view name() const override { return "brute"; }
    [[nodiscard]] size_t MemoryBytes() const override { return 0; }

  protected:
    [[nodiscard]] Found Find(const Session& session, LatticePoint q,
                             LocateCost& cost) const override;
};

// Every query through the global grid index, ignoring the session: the first-query cost.
class GridIndexLocator final : public Locator {
  public:
    using Locator::Locator;
    [[nodiscard]] std::string_view name() const override { return "grid-index"; }
    [[nodiscard]] size_t MemoryBytes() const override { return terrain_.index.MemoryBytes(); }

  protected:
    [[nodiscard]] Found Find(const Session& session, LatticePoint q,
                             LocateCost& cost) const override;
};

// The paper's neighbouring area search, in its order: zone 1 (the last triangle), zone 2 (its
// edge-neighbours), zone 3 (the remaining triangles around its three vertices, found by turning
// through the edge-neighbours), then the intermediate path (a walk from the last position).
// Each triangle tested costs one test, as in the paper's table.
class NasZonesLocator final : public Locator {
  public:
    using Locator::Locator;
    [[nodiscard]] std::string_view name() const override { return "nas-zones"; }
    [[nodiscard]] size_t MemoryBytes() const override { return terrain_.index.MemoryBytes(); }

  protected:
    [[nodiscard]] Found Find(const Session& session, LatticePoint q,
                             LocateCost& cost) const override;
};

struct NasOptions {
    // A move longer than this many mean edge lengths goes to the grid index instead of walking
    // (without testing the last triangle first), when the terrain has no blocked triangles
    // (with them, the path must be walked). 0: never.
    double index_jump_edges = 0.75;
    // On a mesh of more than this many bytes, FollowBatch walks its entities side by side, one
    // memory read each per round, so that their cache misses overlap; on a mesh in cache that
    // only costs (4-8 ns a query at 13k-250k triangles). Negative: never.
    double batch_prefetch_above_bytes = 16 << 20;
};

// Ours: the last triangle, then straight on along the path across the edge the point lies
// beyond (one test per triangle entered), the grid index for a first query, a long move and a
// path that leaves the footprint. Applies the blocked rule along the path as it walks.
class NasLocator final : public Locator {
  public:
    explicit NasLocator(const Terrain& terrain, NasOptions options = {});
    [[nodiscard]] std::string_view name() const override { return "nas"; }
    [[nodiscard]] size_t MemoryBytes() const override { return terrain_.index.MemoryBytes(); }
    // Follow for each entity, the same answers and costs, with the entities' memory reads
    // overlapped on large meshes.
    void FollowBatch(std::span<Session* const> sessions, std::span<const Vec2> points,
                     std::span<LocateResult> results) const override;

  protected:
    [[nodiscard]] Found Find(const Session& session, LatticePoint q,
                             LocateCost& cost) const override;

  private:
    [[nodiscard]] bool LongJump(LatticePoint from, LatticePoint q) const;
    // The edge by which the path from the session's position to q leaves its triangle (q is not
    // in it), from the session's copy: the walk's first step reads no mesh memory.
    [[nodiscard]] int ExitFromSession(const Session& session, LatticePoint q,
                                      LocateCost& cost) const;
    // The rest of the walk, from the neighbour across `exit`.
    [[nodiscard]] Found StepOff(const Session& session, LatticePoint q, int exit,
                                LocateCost& cost) const;
    // The walk from `start` (entered by edge `entry`, or -1 at the session's own triangle),
    // then the index if the path leaves the footprint.
    [[nodiscard]] Found Walk(const Session& session, LatticePoint q, TriangleId start, int entry,
                             LocateCost& cost) const;

    double jump_lattice2_ = 0;  // squared index_jump_edges in lattice units, 0 for never
    bool batch_prefetch_ = false;
};

}  // namespace terrain
