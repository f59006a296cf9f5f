#include "terrain/edit.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "terrain/grid_surface.h"

namespace terrain {
namespace {

// Even-odd rule: whether p is inside the closed polygon.
bool InPolygon(const std::vector<Vec2>& polygon, Vec2 p) {
    bool inside = false;
    for (size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
        const Vec2 a = polygon[i], b = polygon[j];
        if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) {
            inside = !inside;
        }
    }
    return inside;
}

bool Finite(Vec2 p) { return std::isfinite(p.x) && std::isfinite(p.y); }

bool Within(const Bounds& b, Vec2 p) {
    return p.x >= b.min_x && p.x <= b.max_x && p.y >= b.min_y && p.y <= b.max_y;
}

bool ChangesHeights(TerrainEdit::Operation op) {
    return op == TerrainEdit::Operation::kSet || op == TerrainEdit::Operation::kRaise ||
           op == TerrainEdit::Operation::kLower;
}

// The new height of ground at z where the edit weighs w (0 < w <= 1), as the float it is kept in.
float Edited(const TerrainEdit& edit, float z, double w) {
    switch (edit.operation) {
        case TerrainEdit::Operation::kSet:
            return static_cast<float>(z + w * (edit.amount - z));
        case TerrainEdit::Operation::kRaise:
            return static_cast<float>(z + w * edit.amount);
        case TerrainEdit::Operation::kLower:
            return static_cast<float>(z - w * edit.amount);
        default:
            return z;
    }
}

// The tables of a mesh whose vertices or attributes were replaced, kept alive with the base's.
struct EditedTables {
    std::shared_ptr<const void> base;
    std::vector<MeshVertex> vertices;
    std::vector<TriangleAttributes> attributes;
};

void EditMesh(const Terrain& base, const TerrainEdit& edit, EditedTerrain& out,
              std::vector<TriangleId>& touched) {
    const TriangleMesh& mesh = base.mesh;
    const MeshTables& old = mesh.tables();
    auto storage = std::make_shared<EditedTables>();
    storage->base = old.storage;
    MeshTables tables = old;
    const LatticeFrame& frame = mesh.frame();
    if (ChangesHeights(edit.operation)) {
        storage->vertices.assign(old.vertices, old.vertices + old.vertex_count);
        std::vector<bool> changed(old.vertex_count, false);
        const Bounds reach = edit.Reach();
        for (uint32_t v = 0; v < old.vertex_count; ++v) {
            MeshVertex& vertex = storage->vertices[v];
            const Vec2 p = frame.ToWorld(vertex.xy.x, vertex.xy.y);
            if (!Within(reach, p)) continue;  // a compare before the region's own test
            const double w = edit.Weight(p);
            if (!(w > 0)) continue;
            const float z = Edited(edit, vertex.z, w);
            if (z == vertex.z) continue;
            vertex.z = z;
            changed[v] = true;
            ++out.changed_heights;
        }
        for (TriangleId t = 0; t < old.triangle_count; ++t) {
            if (!base.IsTriangle(t)) continue;
            const auto& v = mesh.triangle(t);
            if (changed[v[0]] || changed[v[1]] || changed[v[2]]) touched.push_back(t);
        }
        tables.vertices = storage->vertices.data();
    } else {
        const bool block = edit.operation == TerrainEdit::Operation::kBlock;
        const Bounds reach = edit.Reach();
        storage->attributes.assign(old.attributes, old.attributes + old.triangle_count);
        bool any_blocked = false;
        for (TriangleId t = 0; t < old.triangle_count; ++t) {
            TriangleAttributes& a = storage->attributes[t];
            if (base.IsTriangle(t)) {
                LatticePoint c[3];
                for (int i = 0; i < 3; ++i) c[i] = mesh.corner(t, i);
                const Vec2 centroid = frame.ToWorld((double(c[0].x) + c[1].x + c[2].x) / 3,
                                                    (double(c[0].y) + c[1].y + c[2].y) / 3);
                if (a.blocked() != block && Within(reach, centroid) && edit.Weight(centroid) > 0) {
                    a = TriangleAttributes::Make(block, a.material());
                    touched.push_back(t);
                }
            }
            any_blocked = any_blocked || a.blocked();
        }
        tables.attributes = storage->attributes.data();
        tables.has_blocked = any_blocked;
    }
    tables.storage = storage;
    out.terrain.mesh = TriangleMesh::FromTables(std::move(tables));
    out.terrain.index = base.index;  // plan positions are unchanged
}

void EditGrid(const GridSurface& grid, const TerrainEdit& edit, EditedTerrain& out,
              std::vector<TriangleId>& touched) {
    GridSurface::Tables t = grid.tables();
    const uint32_t cells_per_row = t.columns - 1;
    std::vector<TriangleId> candidates;
    // The two triangles of cell (c, r), if the cell exists.
    auto touch_cell = [&](int64_t c, int64_t r) {
        if (c < 0 || r < 0 || c >= cells_per_row || r >= t.rows - 1) return;
        const auto id = static_cast<TriangleId>(2 * (uint64_t(r) * cells_per_row + uint64_t(c)));
        for (const TriangleId s : {id, id + 1}) {
            if (grid.Exists(s)) candidates.push_back(s);
        }
    };
    if (ChangesHeights(edit.operation)) {
        // Only the samples in the region's reach (a margin of a sample for rounding).
        const Bounds reach = edit.Reach();
        auto span = [](double lo, double hi, double origin, double first, double step,
                       uint32_t count) {
            double a = (lo - origin) / step - first, b = (hi - origin) / step - first;
            if (a > b) std::swap(a, b);
            const double last = double(count) - 1;
            return std::pair<uint32_t, uint32_t>(
                static_cast<uint32_t>(std::clamp(std::floor(a) - 1, 0.0, last)),
                static_cast<uint32_t>(std::clamp(std::ceil(b) + 1, 0.0, last)));
        };
        const auto [c0, c1] = span(reach.min_x, reach.max_x, t.x0, t.first_column, t.dx, t.columns);
        const auto [r0, r1] = span(reach.min_y, reach.max_y, t.y0, t.first_row, t.dy, t.rows);
        for (uint32_t r = r0; r <= r1; ++r) {
            const double y = t.y0 + double(t.first_row + r) * t.dy;
            for (uint32_t c = c0; c <= c1; ++c) {
                float& z = t.heights[size_t{r} * t.columns + c];
                if (std::isnan(z)) continue;  // a void stays a void
                const double w = edit.Weight({t.x0 + double(t.first_column + c) * t.dx, y});
                if (!(w > 0)) continue;
                const float edited = Edited(edit, z, w);
                if (edited == z) continue;
                z = edited;
                ++out.changed_heights;
                for (int64_t dr = -1; dr <= 0; ++dr) {
                    for (int64_t dc = -1; dc <= 0; ++dc)
                        touch_cell(int64_t{c} + dc, int64_t{r} + dr);
                }
            }
        }
    } else {
        const bool block = edit.operation == TerrainEdit::Operation::kBlock;
        const uint32_t count = grid.triangle_count();
        if (t.blocked.empty()) t.blocked.assign((size_t{count} + 63) / 64, 0);
        const LatticeFrame& frame = grid.frame();
        for (TriangleId id = 0; id < count; ++id) {
            if (!grid.Exists(id) || grid.blocked(id) == block) continue;
            const GridSurface::Triangle tri = grid.Get(id);
            const Vec2 centroid =
                frame.ToWorld((double(tri.corner[0].x) + tri.corner[1].x + tri.corner[2].x) / 3,
                              (double(tri.corner[0].y) + tri.corner[1].y + tri.corner[2].y) / 3);
            if (!(edit.Weight(centroid) > 0)) continue;
            const uint64_t bit = uint64_t{1} << (id % 64);
            t.blocked[id / 64] = block ? (t.blocked[id / 64] | bit) : (t.blocked[id / 64] & ~bit);
            touched.push_back(id);
        }
    }
    auto edited = std::make_shared<const GridSurface>(GridSurface::FromTables(std::move(t)));
    if (ChangesHeights(edit.operation)) {
        // A sample is a corner of some of the triangles of its four cells (as the cells are
        // split): keep those whose corners' heights changed.
        std::sort(candidates.begin(), candidates.end());
        candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
        for (const TriangleId id : candidates) {
            const GridSurface::Triangle before = grid.Get(id), after = edited->Get(id);
            if (before.z[0] != after.z[0] || before.z[1] != after.z[1] ||
                before.z[2] != after.z[2]) {
                touched.push_back(id);
            }
        }
    }
    out.terrain.grid = std::move(edited);
}

}  // namespace

std::string TerrainEdit::Problem() const {
    if (polygon.empty()) {
        if (!Finite(centre) || !(radius > 0) || !std::isfinite(radius)) {
            return "a region is a polygon of 3 or more vertices, or a disk of a finite radius > 0";
        }
        if (!(falloff >= 0) || !std::isfinite(falloff)) {
            return "a disk's falloff is finite and >= 0";
        }
    } else {
        if (polygon.size() < 3) return "a polygon has at least 3 vertices";
        if (!std::all_of(polygon.begin(), polygon.end(), Finite)) {
            return "a polygon's vertices are finite";
        }
        if (falloff != 0) return "a falloff is a disk's (a polygon's edge is sharp)";
    }
    if (!std::isfinite(amount) || std::abs(amount) > 1e7) {
        return "the amount is finite and at most 1e7 in size";
    }
    if ((operation == Operation::kRaise || operation == Operation::kLower) && amount < 0) {
        return "raise and lower take an amount >= 0";
    }
    return "";
}

Bounds TerrainEdit::Reach() const {
    if (polygon.empty()) {
        const double r = radius + falloff;
        return {centre.x - r, centre.y - r, centre.x + r, centre.y + r};
    }
    Bounds b{polygon[0].x, polygon[0].y, polygon[0].x, polygon[0].y};
    for (const Vec2 p : polygon) {
        b.min_x = std::min(b.min_x, p.x);
        b.min_y = std::min(b.min_y, p.y);
        b.max_x = std::max(b.max_x, p.x);
        b.max_y = std::max(b.max_y, p.y);
    }
    return b;
}

double TerrainEdit::Weight(Vec2 p) const {
    if (!polygon.empty()) return InPolygon(polygon, p) ? 1 : 0;
    const double d = std::hypot(p.x - centre.x, p.y - centre.y);
    if (d <= radius) return 1;
    if (falloff > 0 && d < radius + falloff) return 1 - (d - radius) / falloff;
    return 0;
}

EditedTerrain ApplyEdit(const Terrain& base, const TerrainEdit& edit) {
    if (const std::string problem = edit.Problem(); !problem.empty()) {
        throw std::invalid_argument(problem);
    }
    EditedTerrain out;
    std::vector<TriangleId> touched;
    if (base.mesh.triangle_count() > 0) EditMesh(base, edit, out, touched);
    if (base.grid) {
        // A terrain with both layouts: heights counted once; the touched ids of both (a
        // session may be on either's ids, whichever its locator answers from).
        const uint64_t mesh_heights = out.changed_heights;
        EditGrid(*base.grid, edit, out, touched);
        if (base.mesh.triangle_count() > 0) out.changed_heights = mesh_heights;
    }
    std::sort(touched.begin(), touched.end());
    touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
    out.touched = std::move(touched);
    return out;
}

}  // namespace terrain
