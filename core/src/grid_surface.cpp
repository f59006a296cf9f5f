#include "terrain/grid_surface.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <stdexcept>
#include <string>

#include "terrain/mesh_builder.h"
#include "terrain/predicates.h"

namespace terrain {

namespace {

// The cell of a sorted line table that holds key, as [k, k + 1]; false beyond the table.
[[gnu::always_inline]] inline bool CellOf(const std::vector<int32_t>& keys, double per_unit,
                                          int64_t key, uint32_t& cell) {
    const auto cells = static_cast<int64_t>(keys.size()) - 1;
    if (key < keys.front() || key > keys.back()) return false;
    int64_t k = std::clamp<int64_t>(static_cast<int64_t>(double(key - keys.front()) * per_unit), 0,
                                    cells - 1);
    while (k > 0 && key < keys[size_t(k)]) --k;
    while (k + 1 < cells && key > keys[size_t(k + 1)]) ++k;
    cell = static_cast<uint32_t>(k);
    return true;
}

}  // namespace

GridSurface GridSurface::Build(const HeightGrid& grid) { return Build(grid, {}); }

GridSurface GridSurface::Build(const HeightGrid& grid,
                               std::span<const TriangleAttributes> attributes) {
    if (grid.columns < 2 || grid.rows < 2 ||
        grid.heights.size() != size_t{grid.columns} * grid.rows) {
        throw std::invalid_argument("a grid layout needs at least 2 x 2 samples");
    }
    if (2.0 * (grid.columns - 1) * (grid.rows - 1) >= 2147483648.0) {
        throw std::invalid_argument("a grid layout holds at most 2^31 triangles");
    }
    // First the whole grid, to find the columns and rows that carry triangles.
    GridSurface whole;
    whole.columns_ = grid.columns;
    whole.rows_ = grid.rows;
    whole.cells_x_ = grid.columns - 1;
    whole.heights_.assign(grid.heights.begin(), grid.heights.end());
    whole.complete_ = std::none_of(grid.heights.begin(), grid.heights.end(),
                                   [](float h) { return std::isnan(h); });
    // TriangulateGrid's order: cell by cell, row-major, slot 0 before slot 1; the blocked
    // ones are kept by (cell, slot) until the cut is known.
    struct CellSlot {
        uint32_t c, r, slot;
    };
    std::vector<CellSlot> blocked;
    uint32_t c_min = UINT32_MAX, c_max = 0, r_min = UINT32_MAX, r_max = 0;
    size_t triangles = 0;
    for (uint32_t r = 0; r + 1 < grid.rows; ++r) {
        for (uint32_t c = 0; c + 1 < grid.columns; ++c) {
            for (uint32_t slot = 0; slot < 2; ++slot) {
                Offset corner[3];
                if (!whole.Corners(c, r, slot, corner)) continue;
                if (triangles < attributes.size() && attributes[triangles].blocked())
                    blocked.push_back({c, r, slot});
                ++triangles;
                for (const Offset o : corner) {
                    c_min = std::min(c_min, c + o.dc);
                    c_max = std::max(c_max, c + o.dc);
                    r_min = std::min(r_min, r + o.dr);
                    r_max = std::max(r_max, r + o.dr);
                }
            }
        }
    }
    if (c_min == UINT32_MAX) {
        throw std::invalid_argument("the grid makes no triangle (too much nodata)");
    }
    if (!attributes.empty() && attributes.size() != triangles) {
        throw std::invalid_argument("attributes for " + std::to_string(attributes.size()) +
                                    " triangles, the grid makes " + std::to_string(triangles));
    }

    // Then the rectangle of those, so that every lattice line is within the lattice's range.
    Tables t;
    t.columns = c_max - c_min + 1;
    t.rows = r_max - r_min + 1;
    t.first_column = c_min;
    t.first_row = r_min;
    t.x0 = grid.x0, t.y0 = grid.y0, t.dx = grid.dx, t.dy = grid.dy;
    t.heights.resize(size_t{t.columns} * t.rows);
    for (uint32_t r = 0; r < t.rows; ++r)
        for (uint32_t c = 0; c < t.columns; ++c)
            t.heights[size_t{r} * t.columns + c] = grid.at(c_min + c, r_min + r);
    if (!blocked.empty()) {
        const size_t ids = 2 * size_t{t.columns - 1} * (t.rows - 1);
        t.blocked.assign((ids + 63) / 64, 0);
        for (const CellSlot b : blocked) {
            const size_t id = 2 * ((b.r - r_min) * size_t{t.columns - 1} + b.c - c_min) + b.slot;
            t.blocked[id / 64] |= uint64_t{1} << (id % 64);
        }
    }
    return FromTables(std::move(t));
}

GridSurface GridSurface::FromTables(Tables t) {
    if (t.columns < 2 || t.rows < 2 || t.heights.size() != size_t{t.columns} * t.rows) {
        throw std::invalid_argument("a grid layout needs at least 2 x 2 samples");
    }
    if (2.0 * (t.columns - 1) * (t.rows - 1) >= 2147483648.0 ||
        uint64_t{t.first_column} + t.columns > UINT32_MAX ||
        uint64_t{t.first_row} + t.rows > UINT32_MAX) {
        throw std::invalid_argument("a grid layout holds at most 2^31 triangles");
    }
    if (!std::isfinite(t.x0) || !std::isfinite(t.y0) || !std::isfinite(t.dx) ||
        !std::isfinite(t.dy) || t.dx == 0 || t.dy == 0) {
        throw std::invalid_argument("a grid layout's placement must be finite, its steps not 0");
    }
    if (std::any_of(t.heights.begin(), t.heights.end(), [](float h) { return std::isinf(h); })) {
        throw std::invalid_argument("a grid layout's heights are finite or NaN (nodata)");
    }
    GridSurface s;
    s.columns_ = t.columns;
    s.rows_ = t.rows;
    s.cells_x_ = s.columns_ - 1;
    s.first_column_ = t.first_column;
    s.first_row_ = t.first_row;
    s.x0_ = t.x0, s.y0_ = t.y0, s.dx_ = t.dx, s.dy_ = t.dy;
    s.ccw_ = t.dx * t.dy > 0;
    s.summary_.triangle_count = 2 * s.cells_x_ * (s.rows_ - 1);
    s.summary_.mean_edge_length = (std::abs(t.dx) + std::abs(t.dy) + std::hypot(t.dx, t.dy)) / 3;
    s.heights_.assign(t.heights.begin(), t.heights.end());
    s.complete_ =
        std::none_of(s.heights_.begin(), s.heights_.end(), [](float h) { return std::isnan(h); });
    // The triangles and the samples they use (the mesh layout's vertices).
    std::vector<bool> used(s.heights_.size());
    for (uint32_t r = 0; r + 1 < s.rows_; ++r) {
        for (uint32_t c = 0; c < s.cells_x_; ++c) {
            for (uint32_t slot = 0; slot < 2; ++slot) {
                Offset corner[3];
                if (!s.Corners(c, r, slot, corner)) continue;
                ++s.summary_.surface_triangle_count;
                for (const Offset o : corner) used[size_t{r + o.dr} * s.columns_ + c + o.dc] = true;
            }
        }
    }
    if (s.summary_.surface_triangle_count == 0) {
        throw std::invalid_argument("the grid makes no triangle (too much nodata)");
    }
    s.summary_.vertex_count = static_cast<uint32_t>(std::count(used.begin(), used.end(), true));
    if (!t.blocked.empty()) {
        const uint32_t ids = s.triangle_count();
        if (t.blocked.size() != (size_t{ids} + 63) / 64) {
            throw std::invalid_argument("a grid layout's blocked bits are one per triangle id");
        }
        for (size_t word = 0; word < t.blocked.size(); ++word) {
            for (uint64_t bits = t.blocked[word]; bits != 0; bits &= bits - 1) {
                const auto id = static_cast<uint32_t>(word * 64 + size_t(std::countr_zero(bits)));
                if (id < ids && s.Exists(id)) continue;
                throw std::invalid_argument("a grid layout's blocked bit " + std::to_string(id) +
                                            " names no triangle");
            }
        }
        // All zero is none: has_blocked() means some triangle is.
        if (std::any_of(t.blocked.begin(), t.blocked.end(), [](uint64_t w) { return w != 0; }))
            s.blocked_ = std::move(t.blocked);
    }
    s.summary_.has_blocked = !s.blocked_.empty();
    // Positions as TriangulateGrid computes them, so that they snap to the same lattice points.
    auto x_of = [&](uint32_t c) { return t.x0 + (t.first_column + c) * t.dx; };
    auto y_of = [&](uint32_t r) { return t.y0 + (t.first_row + r) * t.dy; };
    const double x0 = x_of(0), x1 = x_of(s.columns_ - 1), y0 = y_of(0), y1 = y_of(s.rows_ - 1);
    // The mesh builder's limit, so that the lattice frame and every snap are exact.
    for (const double v : {x0, x1, y0, y1}) {
        if (!(std::fabs(v) <= kMaxPlanCoordinate)) {
            throw std::invalid_argument(
                "a grid layout's samples lie beyond the 1e15 units a terrain's coordinates may "
                "reach");
        }
    }
    s.summary_.bounds = {std::min(x0, x1), std::min(y0, y1), std::max(x0, x1), std::max(y0, y1)};
    s.summary_.frame = LatticeFrameFor(s.summary_.bounds);
    s.column_sign_ = t.dx > 0 ? 1 : -1;
    s.row_sign_ = t.dy > 0 ? 1 : -1;
    for (uint32_t c = 0; c < s.columns_; ++c) {
        s.column_x_.push_back(s.summary_.frame.Snap({x_of(c), s.summary_.frame.origin_y}).x);
        s.column_key_.push_back(s.column_sign_ * s.column_x_.back());
    }
    for (uint32_t r = 0; r < s.rows_; ++r) {
        s.row_y_.push_back(s.summary_.frame.Snap({s.summary_.frame.origin_x, y_of(r)}).y);
        s.row_key_.push_back(s.row_sign_ * s.row_y_.back());
    }
    auto increasing = [](const std::vector<int32_t>& keys) {
        return std::adjacent_find(keys.begin(), keys.end(), std::greater_equal<>()) == keys.end();
    };
    if (!increasing(s.column_key_) || !increasing(s.row_key_)) {
        throw std::invalid_argument(
            "the grid is too fine for the lattice: two of its lines snap to one");
    }
    s.columns_per_unit_ = double(s.cells_x_) / double(s.column_key_.back() - s.column_key_.front());
    s.rows_per_unit_ = double(s.rows_ - 1) / double(s.row_key_.back() - s.row_key_.front());
    return s;
}

GridSurface::Tables GridSurface::tables() const {
    Tables t;
    t.columns = columns_;
    t.rows = rows_;
    t.first_column = first_column_;
    t.first_row = first_row_;
    t.x0 = x0_, t.y0 = y0_, t.dx = dx_, t.dy = dy_;
    t.heights.assign(heights_.begin(), heights_.end());
    t.blocked = blocked_;
    return t;
}

inline bool GridSurface::CellUnder(LatticePoint q, int64_t& key_x, int64_t& key_y, uint32_t& kc,
                                   uint32_t& kr) const {
    key_x = int64_t{column_sign_} * q.x;
    key_y = int64_t{row_sign_} * q.y;
    return CellOf(column_key_, columns_per_unit_, key_x, kc) &&
           CellOf(row_key_, rows_per_unit_, key_y, kr);
}

bool GridSurface::Valid(uint32_t c, uint32_t r) const {
    return !std::isnan(heights_[size_t{r} * columns_ + c]);
}

bool GridSurface::SplitAE(uint32_t c, uint32_t r) const {
    return complete_ || (Valid(c, r) && Valid(c + 1, r + 1));
}

bool GridSurface::Corners(uint32_t c, uint32_t r, uint32_t slot, Offset out[3]) const {
    constexpr Offset a{0, 0}, b{1, 0}, d{0, 1}, e{1, 1};
    Offset p, q, s;
    if (SplitAE(c, r)) {
        if (slot == 0) {
            if (!complete_ && !Valid(c + 1, r)) return false;
            p = a, q = b, s = e;
        } else {
            if (!complete_ && !Valid(c, r + 1)) return false;
            p = a, q = e, s = d;
        }
    } else {
        // a or e is void: the b-d diagonal, when both its ends are valid.
        if (!Valid(c + 1, r) || !Valid(c, r + 1)) return false;
        if (slot == 0) {
            if (!Valid(c, r)) return false;
            p = a, q = b, s = d;
        } else {
            if (!Valid(c + 1, r + 1)) return false;
            p = b, q = e, s = d;
        }
    }
    out[0] = p;
    out[1] = ccw_ ? q : s;
    out[2] = ccw_ ? s : q;
    return true;
}

TriangleId GridSurface::IfExists(int64_t c, int64_t r, uint32_t slot) const {
    if (c < 0 || r < 0 || c >= cells_x_ || r + 1 >= rows_) return kNoTriangle;
    const auto cu = static_cast<uint32_t>(c), ru = static_cast<uint32_t>(r);
    Offset corner[3];
    return Corners(cu, ru, slot, corner) ? Id(cu, ru, slot) : kNoTriangle;
}

TriangleId GridSurface::Across(uint32_t c, uint32_t r, uint32_t slot, Offset u, Offset v) const {
    const int64_t ci = c, ri = r;
    if (u.dc != v.dc && u.dr != v.dr) return IfExists(ci, ri, 1 - slot);  // the diagonal
    // A side of the cell: the neighbouring cell's triangle on that side. Its slot 1 holds its
    // d-e side and slot 0 its a-b side whatever its split; its left side a-d is slot 1 when it
    // is split on a-e, its right side b-e slot 0.
    if (u.dr == v.dr) return u.dr == 0 ? IfExists(ci, ri - 1, 1) : IfExists(ci, ri + 1, 0);
    if (u.dc == 0) {
        if (c == 0) return kNoTriangle;
        return IfExists(ci - 1, ri, SplitAE(c - 1, r) ? 0 : 1);
    }
    if (c + 1 >= cells_x_) return kNoTriangle;
    return IfExists(ci + 1, ri, SplitAE(c + 1, r) ? 1 : 0);
}

bool GridSurface::Contains(uint32_t c, uint32_t r, uint32_t slot, const Offset corner[3],
                           LatticePoint q) const {
    for (int i = 0; i < 3; ++i) {
        const Offset u = corner[i], v = corner[(i + 1) % 3];
        const LatticePoint pu = At(c + u.dc, r + u.dr), pv = At(c + v.dc, r + v.dr);
        const int o = Orient(pu, pv, q);
        if (o < 0) return false;
        // On the edge: EdgeAdmits' tie-break, with the border found only when needed.
        if (o == 0 && !OwnsEdge(pu, pv) && Across(c, r, slot, u, v) != kNoTriangle) return false;
    }
    return true;
}

TriangleId GridSurface::Find(LatticePoint q, uint32_t& tests, Triangle& out) const {
    uint32_t kc = 0, kr = 0;
    int64_t key_x = 0, key_y = 0;
    if (!CellUnder(q, key_x, key_y, kc, kr)) return kNoTriangle;
    const bool west = key_x == column_key_[kc], east = key_x == column_key_[kc + 1];
    const bool south = key_y == row_key_[kr], north = key_y == row_key_[kr + 1];
    if (complete_ && !west && !east && !south && !north) {
        // Inside a cell of a complete grid: the side of the a-e diagonal (never a border here)
        // decides, one orientation test. Slot 0 is (a, b, e), whose edge e-a it is, or (a, e, b).
        ++tests;
        const LatticePoint a = At(kc, kr), e = At(kc + 1, kr + 1);
        const uint32_t slot = EdgeAdmits(ccw_ ? e : a, ccw_ ? a : e, q, false) ? 0 : 1;
        Fill(kc, kr, slot, out);
        return Id(kc, kr, slot);
    }
    // On a lattice line, the triangle may be in the cell on its other side.
    uint32_t columns[2] = {kc, kc}, rows[2] = {kr, kr};
    int column_count = 1, row_count = 1;
    if (west && kc > 0) columns[column_count++] = kc - 1;
    if (east && kc + 1 < cells_x_) columns[column_count++] = kc + 1;
    if (south && kr > 0) rows[row_count++] = kr - 1;
    if (north && kr + 2 < rows_) rows[row_count++] = kr + 1;
    for (int i = 0; i < row_count; ++i) {
        for (int j = 0; j < column_count; ++j) {
            for (uint32_t slot = 0; slot < 2; ++slot) {
                Offset corner[3];
                if (!Corners(columns[j], rows[i], slot, corner)) continue;
                ++tests;
                if (Contains(columns[j], rows[i], slot, corner, q)) {
                    Fill(columns[j], rows[i], slot, out);
                    return Id(columns[j], rows[i], slot);
                }
            }
        }
    }
    return kNoTriangle;
}

std::optional<double> GridSurface::Bilinear(LatticePoint q) const {
    uint32_t kc = 0, kr = 0;
    int64_t key_x = 0, key_y = 0;
    if (!CellUnder(q, key_x, key_y, kc, kr)) return std::nullopt;
    const float* h = heights_.data() + size_t{kr} * columns_ + kc;
    const double h00 = h[0], h10 = h[1], h01 = h[columns_], h11 = h[columns_ + 1];
    if (std::isnan(h00) || std::isnan(h10) || std::isnan(h01) || std::isnan(h11)) {
        return std::nullopt;
    }
    const double u =
        double(key_x - column_key_[kc]) / double(column_key_[kc + 1] - column_key_[kc]);
    const double v = double(key_y - row_key_[kr]) / double(row_key_[kr + 1] - row_key_[kr]);
    return (1 - v) * ((1 - u) * h00 + u * h10) + v * ((1 - u) * h01 + u * h11);
}

void GridSurface::Prefetch(LatticePoint q) const {
    uint32_t kc = 0, kr = 0;
    int64_t key_x = 0, key_y = 0;
    if (!CellUnder(q, key_x, key_y, kc, kr)) return;
    const float* row = heights_.data() + size_t{kr} * columns_ + kc;
    __builtin_prefetch(row);
    __builtin_prefetch(row + columns_);
}

bool GridSurface::Exists(TriangleId t) const {
    if (t >= triangle_count()) return false;
    const uint32_t cell = t / 2;
    Offset corner[3];
    return Corners(cell % cells_x_, cell / cells_x_, t & 1, corner);
}

void GridSurface::Fill(uint32_t c, uint32_t r, uint32_t slot, Triangle& out) const {
    if (complete_) {
        FillComplete(c, r, slot, out);
        return;
    }
    Offset corner[3];
    (void)Corners(c, r, slot, corner);
    for (int i = 0; i < 3; ++i) {
        const Offset u = corner[i];
        out.corner[i] = At(c + u.dc, r + u.dr);
        out.z[i] = heights_[size_t{r + u.dr} * columns_ + c + u.dc];
        out.neighbor[i] = Across(c, r, slot, u, corner[(i + 1) % 3]);
    }
}

void GridSurface::FillComplete(uint32_t c, uint32_t r, uint32_t slot, Triangle& out) const {
    // Every cell split on a-e with both triangles: what Corners and Across give, written out.
    const int32_t x0 = column_x_[c], x1 = column_x_[c + 1], y0 = row_y_[r], y1 = row_y_[r + 1];
    const float* h = heights_.data() + size_t{r} * columns_ + c;
    const LatticePoint a{x0, y0}, b{x1, y0}, d{x0, y1}, e{x1, y1};
    const TriangleId diagonal = Id(c, r, 1 - slot);
    auto set = [&out](LatticePoint p, float zp, TriangleId np, LatticePoint q, float zq,
                      TriangleId nq, LatticePoint s, float zs, TriangleId ns) {
        out.corner[0] = p, out.corner[1] = q, out.corner[2] = s;
        out.z[0] = zp, out.z[1] = zq, out.z[2] = zs;
        out.neighbor[0] = np, out.neighbor[1] = nq, out.neighbor[2] = ns;
    };
    if (slot == 0) {  // a-b (the row above's slot 1), b-e (the next cell's slot 1), e-a
        const TriangleId ab = r > 0 ? Id(c, r - 1, 1) : kNoTriangle;
        const TriangleId be = c + 1 < cells_x_ ? Id(c + 1, r, 1) : kNoTriangle;
        if (ccw_) {
            set(a, h[0], ab, b, h[1], be, e, h[columns_ + 1], diagonal);
        } else {
            set(a, h[0], diagonal, e, h[columns_ + 1], be, b, h[1], ab);
        }
    } else {  // a-e, e-d (the row below's slot 0), d-a (the previous cell's slot 0)
        const TriangleId ed = r + 2 < rows_ ? Id(c, r + 1, 0) : kNoTriangle;
        const TriangleId da = c > 0 ? Id(c - 1, r, 0) : kNoTriangle;
        if (ccw_) {
            set(a, h[0], diagonal, e, h[columns_ + 1], ed, d, h[columns_], da);
        } else {
            set(a, h[0], da, d, h[columns_], ed, e, h[columns_ + 1], diagonal);
        }
    }
}

GridSurface::Triangle GridSurface::Get(TriangleId t) const {
    const uint32_t cell = t / 2;
    Triangle out;
    Fill(cell % cells_x_, cell / cells_x_, t & 1, out);
    return out;
}

size_t GridSurface::MemoryBytes() const {
    return heights_.capacity() * sizeof(float) + blocked_.capacity() * sizeof(uint64_t) +
           (column_x_.capacity() + row_y_.capacity() + column_key_.capacity() +
            row_key_.capacity()) *
               sizeof(int32_t);
}

}  // namespace terrain
