#include "terrain/core_locators.h"

#include <algorithm>

#include "terrain/grid_locator.h"
#include "terrain/surface.h"
#include "terrain/topology.h"
#include "terrain/walk.h"

namespace terrain {
namespace {

// The index's answer as a Found (the path is left to Locator::Follow's check).
Locator::Found FromIndex(const Terrain& terrain, LatticePoint q, LocateCost& cost) {
    cost.zone = Zone::kIndex;
    return {terrain.index.Find(terrain.mesh, q, cost)};
}

}  // namespace

Locator::Found BruteForceLocator::Find(const Session&, LatticePoint q, LocateCost& cost) const {
    cost.zone = Zone::kScan;
    const TriangleMesh& mesh = terrain_.mesh;
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t) {
        ++cost.triangle_tests;
        if (mesh.Contains(t, q)) return {t};
    }
    return {};
}

Locator::Found GridIndexLocator::Find(const Session&, LatticePoint q, LocateCost& cost) const {
    return FromIndex(terrain_, q, cost);
}

Locator::Found NasZonesLocator::Find(const Session& session, LatticePoint q,
                                     LocateCost& cost) const {
    const TriangleMesh& mesh = terrain_.mesh;
    const TriangleId last = session.triangle;
    if (last == kNoTriangle) return FromIndex(terrain_, q, cost);

    cost.zone = Zone::kLastTriangle;
    ++cost.triangle_tests;
    if (session.TriangleContains(q)) return {last, true};

    cost.zone = Zone::kEdgeNeighbor;
    const auto& edge_neighbors = mesh.neighbors(last);
    for (TriangleId n : edge_neighbors) {
        if (n == kNoTriangle) continue;
        ++cost.triangle_tests;
        if (mesh.Contains(n, q)) return {n};
    }

    cost.zone = Zone::kVertexNeighbor;
    TriangleId hit = kNoTriangle;
    for (int k = 0; k < 3 && hit == kNoTriangle; ++k) {
        ForEachAroundVertex(mesh, last, k, [&](TriangleId u, int) {
            if (hit != kNoTriangle || u == last ||
                std::find(edge_neighbors.begin(), edge_neighbors.end(), u) != edge_neighbors.end())
                return;
            ++cost.triangle_tests;
            if (mesh.Contains(u, q)) hit = u;
        });
    }
    if (hit != kNoTriangle) return {hit};

    cost.zone = Zone::kPath;
    const WalkOutcome walk =
        WalkToward(mesh, last, session.lattice, q, mesh.has_blocked(), mesh.triangle_count(), cost);
    switch (walk.end) {
        case WalkEnd::kFound:
            return {walk.triangle, true};
        case WalkEnd::kBlocked:
            return {walk.blocked_triangle, true, true, walk.triangle, walk.exit_edge};
        case WalkEnd::kLeftMesh:
        case WalkEnd::kStepLimit:
            break;
    }
    return FromIndex(terrain_, q, cost);
}

NasLocator::NasLocator(const Terrain& terrain, NasOptions options)
    : Locator(terrain),
      batch_prefetch_(options.batch_prefetch_above_bytes >= 0 &&
                      double(terrain.mesh.MemoryBytes()) > options.batch_prefetch_above_bytes) {
    const double edges =
        options.index_jump_edges / terrain.mesh.frame().quantum * terrain.mesh.mean_edge_length();
    jump_lattice2_ = edges * edges;
}

bool NasLocator::LongJump(LatticePoint from, LatticePoint q) const {
    if (jump_lattice2_ <= 0 || terrain_.mesh.has_blocked()) return false;
    const double dx = double(q.x) - from.x, dy = double(q.y) - from.y;
    return dx * dx + dy * dy > jump_lattice2_;
}

Locator::Found NasLocator::Find(const Session& session, LatticePoint q, LocateCost& cost) const {
    if (session.triangle == kNoTriangle) return FromIndex(terrain_, q, cost);
    // A long move goes straight to the index: testing the last triangle first would only add a
    // test (and a mispredicted branch) to what the index does anyway.
    if (LongJump(session.lattice, q)) return FromIndex(terrain_, q, cost);
    // Zone 1, on the session's copy of its triangle: most queries end here without reading the
    // mesh.
    ++cost.triangle_tests;
    if (session.TriangleContains(q)) {
        cost.zone = Zone::kLastTriangle;
        return {session.triangle, true};
    }
    return StepOff(session, q, ExitFromSession(session, q, cost), cost);
}

int NasLocator::ExitFromSession(const Session& session, LatticePoint q, LocateCost& cost) const {
    // The walk's first step, on the session's copy (the test just made counts as its test).
    return ExitEdge(session.corner, session.neighbor, -1, session.lattice, q, cost);
}

Locator::Found NasLocator::StepOff(const Session& session, LatticePoint q, int exit,
                                   LocateCost& cost) const {
    const TriangleMesh& mesh = terrain_.mesh;
    if (exit < 0) {  // the copy's edges are the mesh's: TriangleContains said no
        cost.zone = Zone::kLastTriangle;
        return {session.triangle, true};
    }
    const TriangleId next = session.neighbor[exit];
    if (next == kNoTriangle) return FromIndex(terrain_, q, cost);  // the path leaves the mesh
    cost.zone = Zone::kPath;
    if (mesh.has_blocked() && mesh.blocked(next)) {
        return {next, true, true, session.triangle, exit};
    }
    ++cost.walk_triangles;
    return Walk(session, q, next, mesh.EdgeTowards(next, session.triangle), cost);
}

void NasLocator::FollowBatch(std::span<Session* const> sessions, std::span<const Vec2> points,
                             std::span<LocateResult> results) const {
    // The entities of each chunk are located side by side, one memory read each per round, so
    // that their cache misses overlap instead of following one another. First those still on
    // their triangle are answered (no mesh read) while what each other one needs next is
    // fetched: the triangle its walk steps into, or its cell of the grid index. Then, round
    // after round, every walker's triangle has its corners fetched, is tested, and the next one
    // is fetched. The walks are WalkToward's and the index's, step for step, costs included.
    if (!batch_prefetch_) {
        Locator::FollowBatch(sessions, points, results);
        return;
    }
    const TriangleMesh& mesh = terrain_.mesh;
    const GridIndex& index = terrain_.index;
    const bool blocked_rule = mesh.has_blocked();
    constexpr size_t kChunk = 64;
    enum class State : uint8_t {
        kIndex,      // waiting for its index cell (fetched)
        kWalking,    // `triangle` (fetched) is the next to test
        kFound,      // `triangle` is the answer (kNoTriangle: outside)
        kBlocked,    // the path meets blocked triangle `from` across edge `exit` of `triangle`
        kAfterWalk,  // an index walk that did not end: GridIndex::AfterWalk
    };
    struct Walker {
        uint32_t entity;
        State state;
        bool from_index;  // the answer comes from the index (its path not yet checked)
        LatticePoint q;
        LatticePoint origin;  // where the walk's path starts
        LocateCost cost;
        TriangleId triangle;
        TriangleId from;  // kWalking: the triangle it came from (none: entry -1)
        int exit;
        uint32_t steps;
    };
    Walker walkers[kChunk];
    for (size_t begin = 0; begin < points.size(); begin += kChunk) {
        const size_t end = std::min(points.size(), begin + kChunk);
        size_t count = 0;
        for (size_t i = begin; i < end; ++i) {
            Session& session = *sessions[i];
            results[i] = {};  // the caller may reuse its results: Follow starts from none
            LatticePoint q;
            if (!Admit(points[i], q, results[i])) continue;
            Walker& w = walkers[count];
            w = {static_cast<uint32_t>(i),
                 State::kIndex,
                 true,
                 q,
                 session.lattice,
                 {},
                 kNoTriangle,
                 kNoTriangle,
                 -1,
                 0};
            if (session.triangle == kNoTriangle || LongJump(session.lattice, q)) {
                index.Prefetch(q);
                ++count;
                continue;
            }
            ++w.cost.triangle_tests;
            if (session.TriangleContains(q)) {
                w.cost.zone = Zone::kLastTriangle;
                results[i].cost = w.cost;
                AnswerOnSessionTriangle(session, points[i], q, results[i]);
                continue;
            }
            ++count;
            // StepOff, with the next triangle fetched instead of entered.
            w.from_index = false;
            const int exit = ExitFromSession(session, q, w.cost);
            if (exit < 0) {
                w.cost.zone = Zone::kLastTriangle;
                w.state = State::kFound;
                w.triangle = session.triangle;
                continue;
            }
            const TriangleId next = session.neighbor[exit];
            if (next == kNoTriangle) {  // the path leaves the mesh: the index
                w.from_index = true;
                index.Prefetch(q);
                continue;
            }
            w.cost.zone = Zone::kPath;
            if (blocked_rule && mesh.blocked(next)) {
                w.state = State::kBlocked;
                w.triangle = session.triangle;
                w.from = next;
                w.exit = exit;
                continue;
            }
            ++w.cost.walk_triangles;
            w.state = State::kWalking;
            w.triangle = next;
            w.from = session.triangle;
            __builtin_prefetch(&mesh.record(next));
        }
        for (bool busy = true; busy;) {
            busy = false;
            for (size_t k = 0; k < count; ++k) {
                Walker& w = walkers[k];
                if (w.state != State::kIndex) continue;
                // FromIndex, its cell read.
                w.cost.zone = Zone::kIndex;
                w.from_index = true;
                const GridIndex::Start start = index.Begin(mesh, w.q, w.cost);
                w.triangle = start.triangle;
                if (!start.walk) {
                    w.state = State::kFound;
                    continue;
                }
                w = {w.entity, State::kWalking, true,        w.q, start.from,
                     w.cost,   start.triangle,  kNoTriangle, -1,  0};
                __builtin_prefetch(&mesh.record(start.triangle));
            }
            for (size_t k = 0; k < count; ++k) {
                if (walkers[k].state != State::kWalking) continue;
                for (const uint32_t v : mesh.triangle(walkers[k].triangle)) {
                    __builtin_prefetch(&mesh.vertex(v));
                }
            }
            for (size_t k = 0; k < count; ++k) {
                Walker& w = walkers[k];
                if (w.state != State::kWalking) continue;
                // One iteration of WalkToward's loop (an index walk ignores blocked triangles).
                const TriangleId t = w.triangle;
                ++w.cost.triangle_tests;
                const auto& tri = mesh.triangle(t);
                const auto& nb = mesh.neighbors(t);
                const LatticePoint v[3] = {mesh.vertex(tri[0]).xy, mesh.vertex(tri[1]).xy,
                                           mesh.vertex(tri[2]).xy};
                const int entry = w.from == kNoTriangle ? -1 : mesh.EdgeTowards(t, w.from);
                const int exit = ExitEdge(v, nb.data(), entry, w.origin, w.q, w.cost);
                if (exit < 0) {
                    w.state = State::kFound;
                    continue;
                }
                const TriangleId next = nb[static_cast<size_t>(exit)];
                const bool stop = next == kNoTriangle || w.steps >= mesh.triangle_count();
                if (next != kNoTriangle && !w.from_index && blocked_rule && mesh.blocked(next)) {
                    w.state = State::kBlocked;
                    w.from = next;
                    w.exit = exit;
                    continue;
                }
                if (stop) {  // left the mesh, or the step limit
                    if (w.from_index) {
                        w.state = State::kAfterWalk;
                    } else {
                        w.state = State::kIndex;
                        index.Prefetch(w.q);
                        busy = true;
                    }
                    continue;
                }
                ++w.steps;
                ++w.cost.walk_triangles;
                w.from = t;
                w.triangle = next;
                __builtin_prefetch(&mesh.record(next));
                busy = true;
            }
        }
        for (size_t k = 0; k < count; ++k) {
            Walker& w = walkers[k];
            Session& session = *sessions[w.entity];
            Found found;
            switch (w.state) {
                case State::kFound:
                    found = w.from_index ? Found{w.triangle} : Found{w.triangle, true};
                    break;
                case State::kBlocked:
                    found = {w.from, true, true, w.triangle, w.exit};
                    break;
                case State::kAfterWalk:
                    found = {GridIndex::AfterWalk(mesh, w.q, w.cost)};
                    break;
                case State::kIndex:
                case State::kWalking:  // not left by the rounds
                    found = FromIndex(terrain_, w.q, w.cost);
                    break;
            }
            results[w.entity] = Complete(session, points[w.entity], w.q, found, w.cost);
        }
    }
}

Locator::Found NasLocator::Walk(const Session& session, LatticePoint q, TriangleId start, int entry,
                                LocateCost& cost) const {
    const TriangleMesh& mesh = terrain_.mesh;
    const WalkOutcome walk = WalkToward(mesh, start, session.lattice, q, mesh.has_blocked(),
                                        mesh.triangle_count(), cost, entry);
    switch (walk.end) {
        case WalkEnd::kFound:
            cost.zone = walk.triangle == session.triangle ? Zone::kLastTriangle : Zone::kPath;
            return {walk.triangle, true};
        case WalkEnd::kBlocked:
            cost.zone = Zone::kPath;
            return {walk.blocked_triangle, true, true, walk.triangle, walk.exit_edge};
        case WalkEnd::kLeftMesh:
        case WalkEnd::kStepLimit:
            break;
    }
    return FromIndex(terrain_, q, cost);
}

std::string_view NasFor(const Terrain& terrain) { return terrain.grid_only() ? "nas-grid" : "nas"; }

std::unique_ptr<Locator> MakeCoreLocator(std::string_view name, const Terrain& terrain) {
    if (name == "brute") return std::make_unique<BruteForceLocator>(terrain);
    if (name == "grid-index") return std::make_unique<GridIndexLocator>(terrain);
    if (name == "nas-zones") return std::make_unique<NasZonesLocator>(terrain);
    if (name == "nas") return std::make_unique<NasLocator>(terrain);
    if (name == "nas-grid") return std::make_unique<NasGridLocator>(terrain);
    return nullptr;
}

std::vector<std::string> CoreLocatorNames() { return {"nas", "nas-zones", "grid-index", "brute"}; }

}  // namespace terrain
