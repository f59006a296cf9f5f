#include "terrain/grid_index.h"

#include <algorithm>

#include "bucket_grid.h"
#include "terrain/walk.h"

namespace terrain {

LatticePoint GridIndex::CellCentre(uint32_t cx, uint32_t cy) const {
    return {static_cast<int32_t>(min_x_ + int64_t{cx} * cell_ + cell_ / 2),
            static_cast<int32_t>(min_y_ + int64_t{cy} * cell_ + cell_ / 2)};
}

GridIndex GridIndex::Build(const TriangleMesh& mesh, double triangles_per_cell) {
    const detail::BucketGrid buckets = detail::BucketGrid::Build(mesh, triangles_per_cell);
    GridIndex index;
    index.min_x_ = buckets.min_x;
    index.min_y_ = buckets.min_y;
    index.cell_ = buckets.cell;
    index.inverse_cell_ = 1.0 / double(buckets.cell);
    index.nx_ = buckets.nx;
    index.ny_ = buckets.ny;

    // Cells touched by the bounding box of a border edge (closed boxes: conservative).
    std::vector<uint8_t> touched(size_t{index.nx_} * index.ny_, 0);
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t) {
        for (int k = 0; k < 3; ++k) {
            if (mesh.neighbors(t)[static_cast<size_t>(k)] != kNoTriangle) continue;
            const LatticePoint a = mesh.corner(t, k), b = mesh.corner(t, (k + 1) % 3);
            for (uint32_t y = buckets.CellY(std::min(a.y, b.y));
                 y <= buckets.CellY(std::max(a.y, b.y)); ++y)
                for (uint32_t x = buckets.CellX(std::min(a.x, b.x));
                     x <= buckets.CellX(std::max(a.x, b.x)); ++x)
                    touched[size_t{y} * index.nx_ + x] = 1;
        }
    }
    index.cells_.assign(touched.size(), kEmpty);
    for (uint32_t cy = 0; cy < index.ny_; ++cy) {
        for (uint32_t cx = 0; cx < index.nx_; ++cx) {
            const uint32_t c = cy * index.nx_ + cx;
            const uint32_t begin = buckets.offsets[c], end = buckets.offsets[c + 1];
            if (touched[c]) {
                if (index.border_offsets_.empty()) index.border_offsets_.push_back(0);
                index.cells_[c] =
                    kBorderBit | static_cast<uint32_t>(index.border_offsets_.size() - 1);
                index.border_items_.insert(index.border_items_.end(), buckets.items.begin() + begin,
                                           buckets.items.begin() + end);
                index.border_offsets_.push_back(static_cast<uint32_t>(index.border_items_.size()));
                continue;
            }
            const LatticePoint centre = index.CellCentre(cx, cy);
            for (uint32_t i = begin; i < end; ++i) {
                if (mesh.Contains(buckets.items[i], centre)) {
                    index.cells_[c] = buckets.items[i];
                    break;
                }
            }
        }
    }
    return index;
}

size_t GridIndex::CellIndex(LatticePoint q) const {
    // A multiplication instead of two 64-bit divisions. Rounding can only move a point that lies
    // exactly on a cell boundary into the neighbouring cell, whose closed box holds it too, and
    // both cells list (or are wholly inside) every triangle that contains it.
    const auto cx = static_cast<uint32_t>(std::clamp<int64_t>(
        static_cast<int64_t>(double(q.x - min_x_) * inverse_cell_), 0, int64_t{nx_} - 1));
    const auto cy = static_cast<uint32_t>(std::clamp<int64_t>(
        static_cast<int64_t>(double(q.y - min_y_) * inverse_cell_), 0, int64_t{ny_} - 1));
    return size_t{cy} * nx_ + cx;
}

void GridIndex::Prefetch(LatticePoint q) const { __builtin_prefetch(&cells_[CellIndex(q)]); }

GridIndex::Start GridIndex::Begin(const TriangleMesh& mesh, LatticePoint q,
                                  LocateCost& cost) const {
    const size_t c = CellIndex(q);
    const uint32_t value = cells_[c];
    ++cost.node_tests;
    if (value == kEmpty) return {kNoTriangle, {}, false};
    if (value & kBorderBit) {
        const uint32_t list = value & ~kBorderBit;
        for (uint32_t i = border_offsets_[list]; i < border_offsets_[list + 1]; ++i) {
            ++cost.triangle_tests;
            if (mesh.Contains(border_items_[i], q)) return {border_items_[i], {}, false};
        }
        return {kNoTriangle, {}, false};
    }
    // The segment from the centre to q stays in the cell, which the border does not touch.
    return {value, CellCentre(static_cast<uint32_t>(c % nx_), static_cast<uint32_t>(c / nx_)),
            true};
}

TriangleId GridIndex::AfterWalk(const TriangleMesh& mesh, LatticePoint q, LocateCost& cost) {
    // Unreachable on a mesh that passed BuildMesh's checks; answer correctly all the same.
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t) {
        ++cost.triangle_tests;
        if (mesh.Contains(t, q)) return t;
    }
    return kNoTriangle;
}

TriangleId GridIndex::Find(const TriangleMesh& mesh, LatticePoint q, LocateCost& cost) const {
    const Start start = Begin(mesh, q, cost);
    if (!start.walk) return start.triangle;
    const WalkOutcome walk =
        WalkToward(mesh, start.triangle, start.from, q, false, mesh.triangle_count(), cost);
    if (walk.end == WalkEnd::kFound) return walk.triangle;
    return AfterWalk(mesh, q, cost);
}

GridIndexTables GridIndex::Tables() const {
    return {min_x_,
            min_y_,
            cell_,
            nx_,
            ny_,
            std::vector<uint32_t>(cells_.begin(), cells_.end()),
            border_offsets_,
            border_items_};
}

GridIndex GridIndex::FromTables(GridIndexTables t, uint32_t triangle_count, std::string& error) {
    GridIndex index;
    error.clear();
    const uint64_t cells = uint64_t{t.nx} * t.ny;
    if (t.cell < 1 || t.nx == 0 || t.ny == 0 || t.cells.size() != cells || cells > UINT32_MAX) {
        error = "grid of " + std::to_string(t.nx) + " x " + std::to_string(t.ny) + " cells with " +
                std::to_string(t.cells.size()) + " entries";
        return {};
    }
    // The grid must lie on the lattice: Find subtracts its origin from a lattice point in int64
    // and CellCentre returns an int32 lattice point. A built grid starts at the lowest vertex
    // (within +-2^29) and its cells' centres stay within +-2^30.
    constexpr int64_t kReach = int64_t{1} << 30;
    const auto centre_fits = [&](int64_t min, uint32_t n) {
        if (min < -kReach || min > kReach || t.cell > 2 * kReach) return false;
        if (int64_t{n} - 1 > 2 * kReach / t.cell) return false;  // (n - 1) * cell <= 2^31
        return min + (int64_t{n} - 1) * t.cell + t.cell / 2 <= int64_t{INT32_MAX};
    };
    if (!centre_fits(t.min_x, t.nx) || !centre_fits(t.min_y, t.ny)) {
        error = "grid from lattice (" + std::to_string(t.min_x) + ", " + std::to_string(t.min_y) +
                ") of " + std::to_string(t.nx) + " x " + std::to_string(t.ny) + " cells of side " +
                std::to_string(t.cell) + " does not lie on the lattice";
        return {};
    }
    const size_t lists = t.border_offsets.empty() ? 0 : t.border_offsets.size() - 1;
    for (size_t i = 0; i < lists; ++i) {
        if (t.border_offsets[i] > t.border_offsets[i + 1] ||
            t.border_offsets[i + 1] > t.border_items.size()) {
            error = "border list " + std::to_string(i) + " out of range";
            return {};
        }
    }
    for (uint32_t v : t.cells) {
        const bool ok =
            v == kEmpty || ((v & kBorderBit) ? (v & ~kBorderBit) < lists : v < triangle_count);
        if (!ok) {
            error = "a cell names " + std::to_string(v) + ", not a triangle or border list";
            return {};
        }
    }
    for (TriangleId item : t.border_items) {
        if (item >= triangle_count) {
            error = "a border list names triangle " + std::to_string(item) + " of " +
                    std::to_string(triangle_count);
            return {};
        }
    }
    index.min_x_ = t.min_x;
    index.min_y_ = t.min_y;
    index.cell_ = t.cell;
    index.inverse_cell_ = 1.0 / double(t.cell);
    index.nx_ = t.nx;
    index.ny_ = t.ny;
    index.cells_.assign(t.cells.begin(), t.cells.end());
    index.border_offsets_ = std::move(t.border_offsets);
    index.border_items_ = std::move(t.border_items);
    return index;
}

size_t GridIndex::MemoryBytes() const {
    return (cells_.size() + border_offsets_.size() + border_items_.size()) * sizeof(uint32_t);
}

}  // namespace terrain
