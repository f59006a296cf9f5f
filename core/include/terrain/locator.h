// The locator interface: every way of finding the ground under an entity (the neighbouring area
// search, its baselines, the oracle) answers through it, so they are compared on identical work.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "terrain/grid_index.h"
#include "terrain/locate_cost.h"
#include "terrain/mesh.h"
#include "terrain/predicates.h"
#include "terrain/surface.h"
#include "terrain/types.h"

namespace terrain {

class GridSurface;  // terrain/grid_surface.h

// A mesh with its global index: what a locator needs, built once and shared read-only. A
// terrain triangulated from a raster may also carry the raster's grid layout, which "nas-grid"
// answers from instead of the mesh, or carry the grid layout alone (a grid-layout pack: no mesh,
// no index). The accessors below answer from either layout, for what serves both.
struct Terrain {
    TriangleMesh mesh;
    GridIndex index;
    std::shared_ptr<const GridSurface> grid;  // or null

    [[nodiscard]] static Terrain Make(TriangleMesh mesh, double triangles_per_cell = 4);
    // The grid layout alone: only "nas-grid" answers from it.
    [[nodiscard]] static Terrain FromGrid(std::shared_ptr<const GridSurface> grid);
    // Bytes per triangle of the layout answered from (the mesh's tables and the index, or the
    // grid's samples), everything included.
    [[nodiscard]] double BytesPerTriangle() const;

    // Whether the terrain holds the grid layout alone (mesh locators need a mesh).
    [[nodiscard]] bool grid_only() const { return grid && mesh.triangle_count() == 0; }
    [[nodiscard]] const char* layout_name() const { return grid_only() ? "grid" : "mesh"; }
    // The numbers of the layout answered from (the grid's when grid_only, else the mesh's).
    [[nodiscard]] const TerrainSummary& summary() const;
    [[nodiscard]] const Bounds& bounds() const { return summary().bounds; }
    [[nodiscard]] const LatticeFrame& frame() const { return summary().frame; }
    [[nodiscard]] uint32_t triangle_count() const { return summary().triangle_count; }
    [[nodiscard]] uint32_t surface_triangle_count() const {
        return summary().surface_triangle_count;
    }
    [[nodiscard]] uint32_t vertex_count() const { return summary().vertex_count; }
    [[nodiscard]] double mean_edge_length() const { return summary().mean_edge_length; }
    [[nodiscard]] bool has_blocked() const { return summary().has_blocked; }
    // Whether t names a triangle the ground can be on (false for padding ids and voids).
    [[nodiscard]] bool IsTriangle(TriangleId t) const;
    // Triangle t's corners (counter-clockwise) and their heights; t must be a triangle.
    struct Corners {
        LatticePoint xy[3];
        float z[3];
    };
    [[nodiscard]] Corners CornersOf(TriangleId t) const;
    // The triangles across t's edges (kNoTriangle on the border or a void's edge); t must be a
    // triangle.
    [[nodiscard]] std::array<TriangleId, 3> NeighborsOf(TriangleId t) const;
};

enum class LocateStatus : uint8_t {
    kOk,
    kOutside,          // not over the terrain (beyond its border or in a hole)
    kBlocked,          // the move would enter or cross a blocked triangle
    kInvalidPosition,  // NaN or infinite coordinate
};

[[nodiscard]] const char* ToString(LocateStatus status);

// What a locator remembers of one entity between queries. [Size: 64 bytes]
// Only Locator::Follow writes it; a fresh Session (no triangle) starts from the global index.
// It keeps a copy of its triangle's corners, heights and border edges, so that the most common
// query (still on the same triangle) reads no mesh memory at all: on a mesh of hundreds of MiB
// that read is a cache and TLB miss.
struct Session {
    TriangleId triangle = kNoTriangle;  // the last triangle the entity stood on, or none yet
    LatticePoint lattice;               // where it stood, snapped; in or on `triangle`
    LatticePoint corner[3];             // triangle's corners, counter-clockwise
    float z[3] = {0, 0, 0};             // their heights
    TriangleId neighbor[3] = {kNoTriangle, kNoTriangle, kNoTriangle};  // across each edge
    uint8_t border_edges = 0;  // bit i: edge (corner i, corner i+1) has no neighbour

    // Whether q lies in the session's triangle (TriangleMesh::Contains on the copy).
    [[nodiscard]] bool TriangleContains(LatticePoint q) const {
        return EdgeAdmits(corner[0], corner[1], q, border_edges & 1) &&
               EdgeAdmits(corner[1], corner[2], q, border_edges & 2) &&
               EdgeAdmits(corner[2], corner[0], q, border_edges & 4);
    }
};

struct LocateResult {
    LocateStatus status = LocateStatus::kOutside;
    // kOk: the triangle under the position. kBlocked: the last allowed triangle (kNoTriangle if
    // the entity had none). Otherwise kNoTriangle.
    TriangleId triangle = kNoTriangle;
    // kOk: the queried position. kBlocked: where the path meets the blocked triangle.
    Vec2 position;
    double height = 0;  // ground height at `position`; NaN when `triangle` is none
    LocateCost cost;
};

class Locator {
  public:
    explicit Locator(const Terrain& terrain) : terrain_(terrain) {}
    virtual ~Locator() = default;
    Locator(const Locator&) = delete;
    Locator& operator=(const Locator&) = delete;

    // The name used on command lines and in benchmark output ("nas", "brute", ...).
    [[nodiscard]] virtual std::string_view name() const = 0;
    // Bytes of this locator's own structures beyond the mesh (and, for those that use it, the
    // shared grid index); see Terrain::BytesPerTriangle for the whole.
    [[nodiscard]] virtual size_t MemoryBytes() const = 0;

    // One query of an entity at world position p: finds the ground, applies the blocked rule
    // along the path from the session's last position, and updates the session (unchanged when
    // the answer is outside or invalid). Thread-safe for distinct sessions.
    // Mesh locators answer through Find; a locator of another layout answers here.
    [[nodiscard]] virtual LocateResult Follow(Session& session, Vec2 p) const;
    // A query with no history.
    [[nodiscard]] LocateResult Locate(Vec2 p) const {
        Session fresh;
        return Follow(fresh, p);
    }
    // Queries of many entities at once (one message of a simulation host): results[i] is
    // Follow(*sessions[i], points[i]), the same answers bit for bit. A locator may override it
    // to overlap the entities' memory accesses (nas and nas-grid do, on terrains larger than
    // the caches). The sessions must be distinct.
    virtual void FollowBatch(std::span<Session* const> sessions, std::span<const Vec2> points,
                             std::span<LocateResult> results) const;

    [[nodiscard]] const Terrain& terrain() const { return terrain_; }

    // What Find reports (public so that helpers of implementations can build it).
    struct Found {
        TriangleId triangle = kNoTriangle;  // containing the target, or none (outside)
        bool path_checked = false;          // the blocked rule was applied along the path
        bool blocked = false;               // path_checked and the path meets a blocked triangle
        TriangleId last_allowed = kNoTriangle;
        int exit_edge = -1;  // edge of last_allowed where the path meets the blocked triangle
    };

  protected:
    // Finds the triangle containing q (p snapped to the lattice), starting from the session.
    // Locators that walk the path may apply the blocked rule themselves (path_checked).
    [[nodiscard]] virtual Found Find(const Session& session, LatticePoint q,
                                     LocateCost& cost) const = 0;
    // Everything Follow does after Find: the blocked rule, the height, the session update.
    [[nodiscard]] LocateResult Complete(Session& session, Vec2 p, LatticePoint q, Found found,
                                        const LocateCost& cost) const;
    // Follow's checks before Find: sets result.status and returns false for an invalid or
    // out-of-bounds position, else snaps p into q.
    [[nodiscard]] bool Admit(Vec2 p, LatticePoint& q, LocateResult& result) const;
    // The answer for q on the session's own triangle, from its copy (what Complete gives in
    // that case), for locators that answer it before Find; the caller sets the cost.
    static void AnswerOnSessionTriangle(Session& session, Vec2 p, LatticePoint q,
                                        LocateResult& result) {
        result.status = LocateStatus::kOk;
        result.triangle = session.triangle;
        result.position = p;
        result.height = PlaneHeight(session.corner, session.z, q);
        session.lattice = q;
    }
    // Admit's rule for any layout: its bounds and its lattice. Inline: every query starts here.
    [[nodiscard]] static bool AdmitWithin(const Bounds& b, const LatticeFrame& frame, Vec2 p,
                                          LatticePoint& q, LocateResult& result) {
        result.position = p;
        result.height = NAN;
        if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
            result.status = LocateStatus::kInvalidPosition;
            return false;
        }
        // Beyond the vertices' bounds (with a lattice unit of slack for snapping): outside, and
        // never snapped, so any finite coordinate is safe.
        const double slack = frame.quantum;
        if (p.x < b.min_x - slack || p.x > b.max_x + slack || p.y < b.min_y - slack ||
            p.y > b.max_y + slack) {
            result.status = LocateStatus::kOutside;
            return false;
        }
        q = frame.Snap(p);
        return true;
    }

    const Terrain& terrain_;
};

// The locators of the core: "brute", "grid-index", "nas-zones", "nas" (CoreLocatorNames: the
// mesh locators) and "nas-grid" (a raster's grid layout, for terrains that carry one). Returns
// null for any other name (baselines with other dependencies live outside the core).
[[nodiscard]] std::unique_ptr<Locator> MakeCoreLocator(std::string_view name,
                                                       const Terrain& terrain);
[[nodiscard]] std::vector<std::string> CoreLocatorNames();
// The neighbouring area search for `terrain`'s layout: "nas-grid" on a terrain held as a grid
// alone, else "nas".
[[nodiscard]] std::string_view NasFor(const Terrain& terrain);

}  // namespace terrain
