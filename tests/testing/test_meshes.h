// Meshes, walks and the brute-force oracle for the tests.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "terrain/locator.h"
#include "terrain/mesh_builder.h"

namespace terrain::testing {

// A regular nx x ny-cell grid with spacing h from (x0, y0), heights from `height(x, y)`, each
// cell split on one diagonal, or on a random one when `seed` is non-zero.
MeshInput GridInput(int nx, int ny, double h, double x0, double y0,
                    const std::function<double(double, double)>& height, uint64_t seed = 0);

// An irregular mesh: the grid's interior points jittered by up to `jitter` * h and every cell
// split on a random diagonal.
MeshInput IrregularInput(int nx, int ny, double h, double x0, double y0, double jitter,
                         uint64_t seed);

// A smooth, hilly height function (metres).
double Hills(double x, double y);

// Removes a random `fraction` of the triangles (holes, concave borders, pinched vertices).
void PunchHoles(MeshInput& input, double fraction, uint64_t seed);

// Marks a random `fraction` of the triangles blocked, in clumps around random seeds.
void BlockSome(MeshInput& input, double fraction, uint64_t seed);

TriangleMesh MustBuild(const MeshInput& input);

// A named mesh for parameterised tests.
struct MeshCase {
    std::string name;
    std::function<MeshInput()> make;
    friend void PrintTo(const MeshCase& c, std::ostream* os) { *os << c.name; }
};

// The meshes every exact locator is checked on against the oracle: regular grids (one and random
// diagonals), irregular meshes, eastings over 2.1e7 m (as in the Finnish LandXML TIN), holes and
// blocked areas.
std::vector<MeshCase> OracleMeshCases();
// The ones without blocked triangles or holes, by name: "grid", "irregular", "irregular_far_east",
// "grid_holes", ...
MeshCase OracleMeshCase(const std::string& name);

// tools::RandomWaypointWalk seeded from `rng`: `count` positions of one walker from a random
// start in `box`, each a step of `step` towards a random target, a new one on arrival.
std::vector<Vec2> RandomWaypointWalk(const Bounds& box, double step, size_t count,
                                     std::mt19937_64& rng);

// Positions that sit exactly on vertices and on edges of the mesh (and just outside it).
std::vector<Vec2> SpecialPoints(const TriangleMesh& mesh, size_t count, std::mt19937_64& rng);

// Every triangle that contains lattice point q (the oracle's answer set).
std::vector<TriangleId> AllContaining(const TriangleMesh& mesh, LatticePoint q);

enum class PathContact { kNone, kTouches, kCrosses };
// How the segment from -> to meets the blocked triangles: kCrosses when it surely passes
// through the inside of one, kTouches when it only may (it meets one's boundary), else kNone.
PathContact BlockedContact(const TriangleMesh& mesh, LatticePoint from, LatticePoint to);

// Runs `locator` along `walk` with one session and checks every answer against the oracle.
// Returns the number of mismatches (each is also reported as a test failure with its details).
int CompareWithOracle(const Locator& locator, const std::vector<Vec2>& walk,
                      const std::string& label);

}  // namespace terrain::testing
