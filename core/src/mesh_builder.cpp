#include "terrain/mesh_builder.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <utility>

#include "mesh_checks.h"
#include "terrain/predicates.h"

namespace terrain {

const char* ToString(BuildError error) {
    switch (error) {
        case BuildError::kNone:
            return "ok";
        case BuildError::kEmptyInput:
            return "empty input";
        case BuildError::kBadAttributes:
            return "bad attributes";
        case BuildError::kNonFinitePoint:
            return "non-finite point";
        case BuildError::kIndexOutOfRange:
            return "index out of range";
        case BuildError::kTooLarge:
            return "too large";
        case BuildError::kConflictingHeights:
            return "conflicting heights";
        case BuildError::kNonManifoldEdge:
            return "non-manifold edge";
        case BuildError::kOverlap:
            return "overlapping triangles";
    }
    return "unknown";
}

size_t TriangleMesh::MemoryBytes() const {
    return vertices_.size() * sizeof(MeshVertex) + triangles_.size() * sizeof(triangles_[0]) +
           attributes_.size() * sizeof(attributes_[0]);
}

namespace {

BuildResult Fail(BuildError error, std::string message) {
    BuildResult result;
    result.error = error;
    result.message = std::string(ToString(error)) + ": " + std::move(message);
    return result;
}

// A power of two such that the footprint, centred on the origin, spans at most
// +-(kLatticeLimit - 2) lattice units; the margin leaves room for queries snapped just outside.
double ChooseQuantum(const Bounds& b) {
    const double half = std::max({b.width(), b.height(), 1e-300}) / 2;
    const double limit = TriangleMesh::kLatticeLimit - 2;
    double q = std::exp2(std::ceil(std::log2(half / limit)));
    while (half / q > limit) q *= 2;
    return q;
}

uint64_t Spread(uint32_t v) {
    uint64_t x = v;
    x = (x | (x << 16)) & 0x0000FFFF0000FFFFull;
    x = (x | (x << 8)) & 0x00FF00FF00FF00FFull;
    x = (x | (x << 4)) & 0x0F0F0F0F0F0F0F0Full;
    x = (x | (x << 2)) & 0x3333333333333333ull;
    x = (x | (x << 1)) & 0x5555555555555555ull;
    return x;
}

uint64_t Morton(int64_t x, int64_t y) {
    // Lattice coordinates are in [-2^29, 2^29]: shift them to unsigned 30-bit values.
    const auto ux = static_cast<uint32_t>(x + TriangleMesh::kLatticeLimit);
    const auto uy = static_cast<uint32_t>(y + TriangleMesh::kLatticeLimit);
    return Spread(ux) | (Spread(uy) << 1);
}

std::string PointText(const Vec3& p) {
    return "(" + std::to_string(p.x) + ", " + std::to_string(p.y) + ")";
}

}  // namespace

// Fills a TriangleMesh's private tables; the only writer of TriangleMesh.
class MeshAssembler {
  public:
    static BuildResult Build(const MeshInput& input, const BuildOptions& options);
};

BuildResult MeshAssembler::Build(const MeshInput& input, const BuildOptions& options) {
    const auto& pts = input.points;
    const auto& tris = input.triangles;
    if (pts.empty() || tris.empty()) {
        return Fail(BuildError::kEmptyInput,
                    "the input has " + std::to_string(pts.size()) + " points and " +
                        std::to_string(tris.size()) +
                        " triangles; a terrain needs at least one of each");
    }
    if (!input.attributes.empty() && input.attributes.size() != tris.size()) {
        return Fail(BuildError::kBadAttributes, std::to_string(input.attributes.size()) +
                                                    " attributes for " +
                                                    std::to_string(tris.size()) + " triangles");
    }
    if (pts.size() >= (1u << 31) || tris.size() >= (1u << 31)) {
        return Fail(BuildError::kTooLarge, "at most 2^31 - 1 points and triangles");
    }

    // Referenced points: bounds, finiteness.
    std::vector<uint8_t> used(pts.size(), 0);
    for (size_t t = 0; t < tris.size(); ++t) {
        for (uint32_t v : tris[t]) {
            if (v >= pts.size()) {
                return Fail(BuildError::kIndexOutOfRange, "triangle " + std::to_string(t) +
                                                              " names point " + std::to_string(v) +
                                                              " of " + std::to_string(pts.size()));
            }
            used[v] = 1;
        }
    }
    BuildResult result;
    BuildReport& report = result.report;
    Bounds bounds{INFINITY, INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < pts.size(); ++i) {
        if (!used[i]) {
            ++report.unused_points;
            continue;
        }
        const Vec3& p = pts[i];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
            return Fail(BuildError::kNonFinitePoint,
                        "point " + std::to_string(i) + " has a NaN or infinite coordinate");
        }
        bounds.min_x = std::min(bounds.min_x, p.x);
        bounds.max_x = std::max(bounds.max_x, p.x);
        bounds.min_y = std::min(bounds.min_y, p.y);
        bounds.max_y = std::max(bounds.max_y, p.y);
    }

    TriangleMesh& mesh = result.mesh;
    mesh.bounds_ = bounds;
    mesh.frame_.origin_x = (bounds.min_x + bounds.max_x) / 2;
    mesh.frame_.origin_y = (bounds.min_y + bounds.max_y) / 2;
    mesh.frame_.quantum = ChooseQuantum(bounds);
    mesh.frame_.inverse_quantum = 1 / mesh.frame_.quantum;

    // Snap, then merge points that share a lattice position.
    std::vector<uint32_t> order;
    order.reserve(pts.size());
    std::vector<LatticePoint> snapped(pts.size());
    for (uint32_t i = 0; i < pts.size(); ++i) {
        if (!used[i]) continue;
        snapped[i] = mesh.frame_.Snap({pts[i].x, pts[i].y});
        order.push_back(i);
    }
    auto lattice_less = [&](uint32_t a, uint32_t b) {
        const LatticePoint pa = snapped[a], pb = snapped[b];
        if (options.reorder) {
            const uint64_t ma = Morton(pa.x, pa.y), mb = Morton(pb.x, pb.y);
            if (ma != mb) return ma < mb;
            return a < b;
        }
        return pa.y != pb.y ? pa.y < pb.y : pa.x != pb.x ? pa.x < pb.x : a < b;
    };
    std::sort(order.begin(), order.end(), lattice_less);
    std::vector<uint32_t> remap(pts.size(), 0);
    std::vector<std::pair<uint32_t, uint32_t>> first_of;  // (new vertex, first input point)
    for (size_t k = 0; k < order.size(); ++k) {
        const uint32_t i = order[k];
        if (k > 0 && snapped[order[k - 1]] == snapped[i]) {
            const uint32_t keep = first_of.back().second;
            if (static_cast<float>(pts[keep].z) != static_cast<float>(pts[i].z)) {
                return Fail(BuildError::kConflictingHeights,
                            "points " + std::to_string(keep) + " and " + std::to_string(i) +
                                " share the plan position " + PointText(pts[i]) +
                                " but have heights " + std::to_string(pts[keep].z) + " and " +
                                std::to_string(pts[i].z) +
                                "; a terrain has one height per position");
            }
            ++report.merged_duplicate_points;
            remap[i] = first_of.back().first;
            continue;
        }
        const auto v = static_cast<uint32_t>(mesh.vertices_.size());
        mesh.vertices_.push_back({snapped[i], static_cast<float>(pts[i].z)});
        first_of.emplace_back(v, i);
        remap[i] = v;
    }

    // Triangles: drop degenerate ones, turn clockwise ones.
    struct Candidate {
        std::array<uint32_t, 3> v;
        uint32_t input;
        uint64_t key;
    };
    std::vector<Candidate> kept;
    kept.reserve(tris.size());
    for (uint32_t t = 0; t < tris.size(); ++t) {
        std::array<uint32_t, 3> v{remap[tris[t][0]], remap[tris[t][1]], remap[tris[t][2]]};
        const LatticePoint a = mesh.vertices_[v[0]].xy, b = mesh.vertices_[v[1]].xy,
                           c = mesh.vertices_[v[2]].xy;
        const int64_t area2 = DoubleArea(a, b, c);
        if (area2 == 0) {
            ++report.removed_degenerate;
            continue;
        }
        if (area2 < 0) {
            std::swap(v[1], v[2]);
            ++report.flipped_orientation;
        }
        const int64_t cx = (int64_t{a.x} + b.x + c.x) / 3, cy = (int64_t{a.y} + b.y + c.y) / 3;
        kept.push_back({v, t, options.reorder ? Morton(cx, cy) : t});
    }
    if (kept.empty()) {
        return Fail(BuildError::kEmptyInput, "every triangle has zero area in plan view");
    }
    if (options.reorder) {
        std::sort(kept.begin(), kept.end(), [](const Candidate& a, const Candidate& b) {
            return a.key != b.key ? a.key < b.key : a.input < b.input;
        });
    }
    const auto n = static_cast<uint32_t>(kept.size());
    std::vector<std::array<uint32_t, 3>> corners(n);
    mesh.attributes_.resize(n);
    report.input_triangle.resize(n);
    for (uint32_t t = 0; t < n; ++t) {
        corners[t] = kept[t].v;
        report.input_triangle[t] = kept[t].input;
        if (!input.attributes.empty()) mesh.attributes_[t] = input.attributes[kept[t].input];
        mesh.has_blocked_ = mesh.has_blocked_ || mesh.attributes_[t].blocked();
    }
    kept = {};

    // Drop vertices that only degenerate triangles used, keeping the order.
    {
        std::vector<uint32_t> vmap(mesh.vertices_.size(), kNoTriangle);
        for (const auto& tri : corners)
            for (uint32_t v : tri) vmap[v] = 0;
        uint32_t next = 0;
        for (uint32_t v = 0; v < vmap.size(); ++v) {
            if (vmap[v] == kNoTriangle) {
                ++report.unused_points;
                continue;
            }
            mesh.vertices_[next] = mesh.vertices_[v];
            vmap[v] = next++;
        }
        mesh.vertices_.resize(next);
        for (auto& tri : corners)
            for (uint32_t& v : tri) v = vmap[v];
    }

    std::vector<std::array<TriangleId, 3>> neighbors;
    std::string fault = detail::BuildNeighbors(corners, neighbors);
    mesh.triangles_.resize(n);
    for (uint32_t t = 0; t < n; ++t) mesh.triangles_[t] = {corners[t], neighbors[t]};
    corners = {};
    neighbors = {};
    if (!fault.empty()) {
        const bool overlap = fault.rfind("overlap", 0) == 0;
        return Fail(overlap ? BuildError::kOverlap : BuildError::kNonManifoldEdge,
                    fault.substr(fault.find(':') + 2));
    }
    if (std::string overlap = detail::CheckNoOverlap(mesh, report.border_edges, report.components);
        !overlap.empty()) {
        return Fail(BuildError::kOverlap, std::move(overlap));
    }

    double length_sum = 0;
    for (TriangleId t = 0; t < n; ++t) {
        for (int i = 0; i < 3; ++i) {
            const LatticePoint a = mesh.corner(t, i), b = mesh.corner(t, (i + 1) % 3);
            length_sum += std::hypot(double(b.x) - a.x, double(b.y) - a.y);
        }
    }
    mesh.mean_edge_length_ = length_sum / (3.0 * n) * mesh.frame_.quantum;
    return result;
}

BuildResult BuildMesh(const MeshInput& input, const BuildOptions& options) {
    return MeshAssembler::Build(input, options);
}

}  // namespace terrain
