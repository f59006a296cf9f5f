// The computational-geometry baseline: CGAL's 2D triangulation and its `locate` with the entity's
// last face as the hint (a walk from it), what a GIS or geometry developer would reach for.
#pragma once

#include <cstddef>
#include <memory>
#include <string_view>

#include "terrain/locator.h"

namespace terrain {

// The mesh as a CGAL Constrained_Delaunay_triangulation_2 (exact predicates, inexact
// constructions) with every edge of the mesh a constraint, so that its faces are our triangles
// (plus faces filling holes and the convex hull, which answer outside). Points are the lattice
// positions, so CGAL's predicates are exact on the very points the oracle uses. A query calls
// locate(q, hint) with the face of the session's triangle (none for a first query: CGAL then
// starts from a face of its own). CGAL's walk reports an edge or a vertex when q lies on one;
// of the faces there, the one our tie-break admits answers, so the answers are exact.
//
// Building inserts every vertex and every edge as a constraint: seconds per million triangles,
// and about 100 bytes per triangle. The constructor throws std::runtime_error for an empty mesh.
// Queries are thread-safe (locate reads the triangulation only).
class CgalLocator final : public Locator {
  public:
    explicit CgalLocator(const Terrain& terrain);
    ~CgalLocator() override;
    [[nodiscard]] std::string_view name() const override { return "cgal"; }
    // The triangulation's vertices and faces (CGAL's records) and our triangle-to-face table.
    [[nodiscard]] size_t MemoryBytes() const override;

  protected:
    [[nodiscard]] Found Find(const Session& session, LatticePoint q,
                             LocateCost& cost) const override;

  private:
    struct Triangulation;  // CGAL's types stay in the .cpp: its headers compile slowly
    std::unique_ptr<Triangulation> t_;
};

}  // namespace terrain
