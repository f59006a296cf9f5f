#include "test_meshes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "terrain/predicates.h"
#include "terrain/surface.h"
#include "terrain/tools/random_waypoint.h"
#include "terrain/tools/synthetic_terrain.h"

namespace terrain::testing {

MeshInput GridInput(int nx, int ny, double h, double x0, double y0,
                    const std::function<double(double, double)>& height, uint64_t seed) {
    return tools::GridMesh(static_cast<uint32_t>(nx), static_cast<uint32_t>(ny), h, {x0, y0},
                           height, seed);
}

MeshInput IrregularInput(int nx, int ny, double h, double x0, double y0, double jitter,
                         uint64_t seed) {
    return tools::JitteredGridMesh(static_cast<uint32_t>(nx), static_cast<uint32_t>(ny), h,
                                   {x0, y0}, jitter, Hills, seed);
}

double Hills(double x, double y) {
    return 300 + 40 * std::sin(x * 0.013) * std::cos(y * 0.011) + 0.05 * x - 0.03 * y;
}

void PunchHoles(MeshInput& input, double fraction, uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<std::array<uint32_t, 3>> kept;
    for (const auto& t : input.triangles)
        if (u(rng) >= fraction) kept.push_back(t);
    input.triangles = std::move(kept);
    input.attributes.clear();
}

void BlockSome(MeshInput& input, double fraction, uint64_t seed) {
    std::mt19937_64 rng(seed);
    input.attributes.assign(input.triangles.size(), {});
    const size_t target = static_cast<size_t>(fraction * double(input.triangles.size()));
    std::uniform_int_distribution<size_t> pick(0, input.triangles.size() - 1);
    size_t marked = 0;
    while (marked < target) {
        // A clump: a run of consecutive triangles (neighbours in a grid's row order).
        const size_t start = pick(rng);
        for (size_t i = start; i < std::min(start + 6, input.triangles.size()); ++i) {
            if (!input.attributes[i].blocked()) ++marked;
            input.attributes[i] = TriangleAttributes::Make(true, 3);
        }
    }
}

TriangleMesh MustBuild(const MeshInput& input) {
    BuildResult built = BuildMesh(input);
    // Thrown, so that the test stops here (GoogleTest reports it) instead of using no mesh.
    if (!built.ok()) throw std::runtime_error("the test mesh does not build: " + built.message);
    return std::move(built.mesh);
}

std::vector<MeshCase> OracleMeshCases() {
    auto holed = [](MeshInput in, double fraction, uint64_t seed) {
        PunchHoles(in, fraction, seed);
        return in;
    };
    auto blocked = [](MeshInput in, uint64_t seed) {
        BlockSome(in, 0.06, seed);
        return in;
    };
    return {
        {"grid", [] { return GridInput(40, 30, 10, 500000, 4e6, Hills); }},
        {"grid_random_diagonals", [] { return GridInput(35, 35, 7, 0, 0, Hills, 5); }},
        {"irregular", [] { return IrregularInput(40, 40, 10, 0, 0, 0.25, 11); }},
        {"irregular_far_east",
         [] { return IrregularInput(40, 30, 25, 21530214.0, 6782504.0, 0.25, 12); }},
        {"irregular_holes",
         [=] { return holed(IrregularInput(40, 40, 10, 0, 0, 0.25, 13), 0.08, 3); }},
        {"grid_holes", [=] { return holed(GridInput(40, 40, 10, 0, 0, Hills), 0.15, 4); }},
        {"grid_blocked", [=] { return blocked(GridInput(40, 40, 10, 0, 0, Hills), 21); }},
        {"irregular_blocked",
         [=] { return blocked(IrregularInput(40, 40, 10, 0, 0, 0.25, 14), 22); }},
    };
}

MeshCase OracleMeshCase(const std::string& name) {
    for (MeshCase& c : OracleMeshCases())
        if (c.name == name) return c;
    throw std::invalid_argument("no test mesh named " + name);
}

std::vector<Vec2> RandomWaypointWalk(const Bounds& box, double step, size_t count,
                                     std::mt19937_64& rng) {
    return tools::RandomWaypointWalk(box, step, count, rng());
}

std::vector<Vec2> SpecialPoints(const TriangleMesh& mesh, size_t count, std::mt19937_64& rng) {
    std::uniform_int_distribution<TriangleId> pick(0, mesh.triangle_count() - 1);
    std::vector<Vec2> points;
    const LatticeFrame& f = mesh.frame();
    while (points.size() < count) {
        const TriangleId t = pick(rng);
        const int k = static_cast<int>(rng() % 3);
        const LatticePoint a = mesh.corner(t, k), b = mesh.corner(t, (k + 1) % 3);
        switch (rng() % 4) {
            case 0:
                points.push_back(f.ToWorld(a.x, a.y));
                break;  // a vertex
            case 1: {   // on an edge, exactly
                const int64_t sx = int64_t{a.x} + b.x, sy = int64_t{a.y} + b.y;
                if (sx % 2 == 0 && sy % 2 == 0)
                    points.push_back(f.ToWorld(double(sx / 2), double(sy / 2)));
                break;
            }
            case 2: {  // on an edge, somewhere along it (snapped: on or beside it)
                const double s = std::uniform_real_distribution<double>(0, 1)(rng);
                points.push_back(f.ToWorld(a.x + s * (b.x - a.x), a.y + s * (b.y - a.y)));
                break;
            }
            default: {  // anywhere in the bounds, or a little beyond them
                const Bounds& bb = mesh.bounds();
                std::uniform_real_distribution<double> ux(bb.min_x - 0.05 * bb.width(),
                                                          bb.max_x + 0.05 * bb.width());
                std::uniform_real_distribution<double> uy(bb.min_y - 0.05 * bb.height(),
                                                          bb.max_y + 0.05 * bb.height());
                points.push_back({ux(rng), uy(rng)});
            }
        }
    }
    return points;
}

std::vector<TriangleId> AllContaining(const TriangleMesh& mesh, LatticePoint q) {
    std::vector<TriangleId> found;
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t)
        if (mesh.Contains(t, q)) found.push_back(t);
    return found;
}

PathContact BlockedContact(const TriangleMesh& mesh, LatticePoint s, LatticePoint p) {
    PathContact contact = PathContact::kNone;
    auto in_closed = [&](TriangleId t, LatticePoint x) {
        return Orient(mesh.corner(t, 0), mesh.corner(t, 1), x) >= 0 &&
               Orient(mesh.corner(t, 1), mesh.corner(t, 2), x) >= 0 &&
               Orient(mesh.corner(t, 2), mesh.corner(t, 0), x) >= 0;
    };
    auto in_open = [&](TriangleId t, LatticePoint x) {
        return Orient(mesh.corner(t, 0), mesh.corner(t, 1), x) > 0 &&
               Orient(mesh.corner(t, 1), mesh.corner(t, 2), x) > 0 &&
               Orient(mesh.corner(t, 2), mesh.corner(t, 0), x) > 0;
    };
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t) {
        if (!mesh.blocked(t)) continue;
        if (in_open(t, s) || in_open(t, p)) return PathContact::kCrosses;
        bool touches = in_closed(t, s) || in_closed(t, p);
        for (int k = 0; k < 3; ++k) {
            const LatticePoint a = mesh.corner(t, k), b = mesh.corner(t, (k + 1) % 3);
            const int o1 = Orient(s, p, a), o2 = Orient(s, p, b);
            const int o3 = Orient(a, b, s), o4 = Orient(a, b, p);
            if (o1 * o2 < 0 && o3 * o4 < 0) return PathContact::kCrosses;
            if (o1 * o2 <= 0 && o3 * o4 <= 0) touches = true;  // may meet at a point or along
        }
        if (touches) contact = PathContact::kTouches;
    }
    return contact;
}

int CompareWithOracle(const Locator& locator, const std::vector<Vec2>& walk,
                      const std::string& label) {
    const TriangleMesh& mesh = locator.terrain().mesh;
    const LatticeFrame& f = mesh.frame();
    Session session;
    int mismatches = 0;
    for (size_t i = 0; i < walk.size(); ++i) {
        const Vec2 p = walk[i];
        const Session before = session;
        const LocateResult r = locator.Follow(session, p);
        const Bounds& b = mesh.bounds();
        const bool in_range = p.x >= b.min_x - f.quantum && p.x <= b.max_x + f.quantum &&
                              p.y >= b.min_y - f.quantum && p.y <= b.max_y + f.quantum;
        const std::vector<TriangleId> truth =
            in_range ? AllContaining(mesh, f.Snap(p)) : std::vector<TriangleId>{};
        std::string fault;
        // A border vertex may lie in two triangles: blocked if any of them is.
        const bool target_blocked =
            std::any_of(truth.begin(), truth.end(), [&](TriangleId t) { return mesh.blocked(t); });
        PathContact contact = PathContact::kNone;
        if (mesh.has_blocked() && before.triangle != kNoTriangle && !truth.empty())
            contact = BlockedContact(mesh, before.lattice, f.Snap(p));
        switch (r.status) {
            case LocateStatus::kOk:
                if (truth.empty())
                    fault = "ok, but the oracle finds no triangle";
                else if (std::find(truth.begin(), truth.end(), r.triangle) == truth.end())
                    fault = "triangle " + std::to_string(r.triangle) + ", oracle " +
                            std::to_string(truth.front());
                else if (mesh.blocked(r.triangle))
                    fault = "ok on a blocked triangle";
                else if (contact == PathContact::kCrosses)
                    fault = "ok through a blocked triangle";
                else {
                    const double z = HeightAt(mesh, truth.front(), p);
                    if (std::abs(r.height - z) > 1e-9 * (1 + std::abs(z)))
                        fault =
                            "height " + std::to_string(r.height) + ", oracle " + std::to_string(z);
                }
                break;
            case LocateStatus::kOutside:
                if (!truth.empty())
                    fault = "outside, oracle finds " + std::to_string(truth.front());
                break;
            case LocateStatus::kBlocked:
                if (truth.empty())
                    fault = "blocked, but the oracle finds no triangle";
                else if (!target_blocked && contact == PathContact::kNone)
                    fault = "blocked, but nothing blocked is on the path";
                else if (r.triangle != kNoTriangle) {
                    const double z = HeightAt(mesh, r.triangle, r.position);
                    if (mesh.blocked(r.triangle))
                        fault = "last allowed triangle is blocked";
                    else if (std::abs(r.height - z) > 1e-9 * (1 + std::abs(z)))
                        fault = "blocked stop height is not the allowed triangle's";
                    else if (session.triangle != r.triangle)
                        fault = "the session does not hold the last allowed triangle";
                }
                break;
            case LocateStatus::kInvalidPosition:
                fault = "invalid position for a finite point";
                break;
        }
        if (fault.empty() && session.triangle != kNoTriangle) {
            // The session stands on its triangle (closed), so the next walk starts right.
            const LatticePoint at = session.lattice;
            bool on = true;
            for (int k = 0; k < 3; ++k)
                on = on && Orient(mesh.corner(session.triangle, k),
                                  mesh.corner(session.triangle, (k + 1) % 3), at) >= 0;
            if (!on) fault = "the session's position is not on its triangle";
        }
        if (!fault.empty()) {
            ++mismatches;
            if (mismatches <= 5) {
                ADD_FAILURE() << label << " [" << locator.name() << "] query " << i << " at ("
                              << p.x << ", " << p.y << "): " << fault << " (status "
                              << ToString(r.status) << ", from triangle " << before.triangle << ")";
            }
        }
    }
    return mismatches;
}

}  // namespace terrain::testing
