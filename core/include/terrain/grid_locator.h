// "nas-grid": the neighbouring area search on the grid layout of a raster (GridSurface): the
// session's own triangle first, as "nas" does, then the cell under the point by arithmetic.
#pragma once

#include "terrain/grid_surface.h"
#include "terrain/locator.h"

namespace terrain {

struct NasGridOptions {
    // On a grid of more than this many bytes, FollowBatch first starts loading the cells of all
    // the entities that left their triangle, then answers them: their cache misses overlap
    // (2.1x faster at R = 1 on 16M triangles). On a grid in L2 the extra pass measured up to
    // 6% slower at R >= 0.25. Negative: never.
    double prefetch_above_bytes = 256 << 10;
};

// Answers from terrain.grid alone (the mesh is not read), with the same sessions as the mesh
// locators and answers equal to theirs bit for bit, blocked moves included (the path is walked
// across the cells, triangle by triangle, as on the mesh); its triangle ids are the grid
// layout's. Refuses (std::invalid_argument) a terrain without a grid layout, and a mesh with
// blocked triangles beside a grid without them.
class NasGridLocator final : public Locator {
  public:
    explicit NasGridLocator(const Terrain& terrain, NasGridOptions options = {});
    [[nodiscard]] std::string_view name() const override { return "nas-grid"; }
    [[nodiscard]] size_t MemoryBytes() const override { return grid_.MemoryBytes(); }

    [[nodiscard]] LocateResult Follow(Session& session, Vec2 p) const override;
    void FollowBatch(std::span<Session* const> sessions, std::span<const Vec2> points,
                     std::span<LocateResult> results) const override;

    [[nodiscard]] const GridSurface& grid() const { return grid_; }

  protected:
    // Unused: Follow is this locator's own.
    [[nodiscard]] Found Find(const Session& session, LatticePoint q,
                             LocateCost& cost) const override;

  private:
    // Answers from the session's copy of its triangle when q lies in it.
    [[nodiscard]] bool OnSessionTriangle(Session& session, LatticePoint q,
                                         LocateResult& result) const;
    // The triangle under q (into `tri`) by its cell, counted in result's cost; kNoTriangle
    // (result OUTSIDE) when there is none.
    [[nodiscard]] TriangleId CellTriangle(LatticePoint q, GridSurface::Triangle& tri,
                                          LocateResult& result) const;
    // Stands the session on t at q and answers it there.
    static void StandAndAnswer(Session& session, TriangleId t, const GridSurface::Triangle& tri,
                               LatticePoint q, LocateResult& result);
    // Answers from the cell under q, and stands the session there.
    void FromCell(Session& session, LatticePoint q, LocateResult& result) const;
    // FromCell on a grid with blocked triangles: the blocked rule along the path from the
    // session's position, as Locator::Complete applies it on a mesh.
    void FromCellChecked(Session& session, Vec2 p, LatticePoint q, LocateResult& result) const;

    const GridSurface& grid_;
    bool prefetch_;
};

}  // namespace terrain
