// Bodies: contacts placed by heading, the resting pose on them, each contact against the
// brute-force oracle, and a disk's highest ground against a dense sampling of the disk.
#include "terrain/body.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <random>

#include "terrain/core_locators.h"
#include "terrain/grid_locator.h"
#include "terrain/grid_surface.h"
#include "terrain/height_grid.h"
#include "terrain/mesh_builder.h"
#include "test_meshes.h"

namespace terrain {
namespace {

constexpr double kPi = std::numbers::pi;

Footprint Contacts(std::vector<Vec2> contacts) {
    Footprint f;
    f.contacts = std::move(contacts);
    return f;
}
Footprint Disk(double radius) {
    Footprint f;
    f.radius = radius;
    return f;
}
Footprint Car() { return Contacts({{1.5, 0.8}, {1.5, -0.8}, {-1.5, 0.8}, {-1.5, -0.8}}); }

TEST(BodyTest, ContactsTurnWithTheHeading) {
    const std::vector<Vec2> east = ContactPositions(Car(), {100, 200}, 0);
    EXPECT_DOUBLE_EQ(east[0].x, 101.5);  // front left
    EXPECT_DOUBLE_EQ(east[0].y, 200.8);
    const std::vector<Vec2> north = ContactPositions(Car(), {100, 200}, kPi / 2);
    EXPECT_NEAR(north[0].x, 99.2, 1e-12);  // forward is +y, left is -x
    EXPECT_NEAR(north[0].y, 201.5, 1e-12);
}

TEST(BodyTest, AFootprintIsContactsOrADisk) {
    EXPECT_EQ(Car().Problem(10), "");
    EXPECT_EQ(Disk(0.4).Problem(10), "");
    EXPECT_NE(Footprint{}.Problem(10), "");
    EXPECT_NE(Disk(11).Problem(10), "");
    Footprint both = Contacts({{1, 0}});
    both.radius = 1;
    EXPECT_NE(both.Problem(10), "");
    EXPECT_NE(Contacts({{std::nan(""), 0}}).Problem(10), "");
    EXPECT_NE(Contacts({{20, 0}}).Problem(10), "");
    EXPECT_NE(Contacts(std::vector<Vec2>(17, Vec2{1, 1})).Problem(10), "");
    // One contact is a point offset from the origin; two cannot hold a body up; three or more
    // must surround the origin, or the body would tip whatever the ground.
    EXPECT_EQ(Contacts({{1, 0}}).Problem(10), "");
    EXPECT_NE(Contacts({{1, 0}, {-1, 0}}).Problem(10), "");
    EXPECT_EQ(Contacts({{1, 0}, {-1, 1}, {-1, -1}}).Problem(10), "");
    EXPECT_NE(Contacts({{1, 0}, {2, 1}, {2, -1}}).Problem(10), "");
    EXPECT_NE(Contacts({{1, 0}, {0, 0}, {-1, 0}}).Problem(10), "");  // collinear
    EXPECT_NE(Contacts({{1, 1}, {1, -1}, {0, 0}}).Problem(10), "");  // the origin on a contact
}

TEST(BodyTest, OnAPlaneTheBodyLiesOnThePlane) {
    auto plane = [](double x, double y) { return 5 + 0.1 * (x - 1000) + 0.2 * (y - 2000); };
    const double heading = 0.3;
    const Vec2 origin{1000, 2000};
    std::vector<Vec3> grounds;
    for (const Vec2 p : ContactPositions(Car(), origin, heading)) {
        grounds.push_back({p.x, p.y, plane(p.x, p.y)});
    }
    const std::optional<RestingPose> pose = RestOn(grounds, origin, heading);
    ASSERT_TRUE(pose);
    EXPECT_NEAR(pose->height, 5, 1e-12);
    EXPECT_NEAR(pose->clearance, 0, 1e-12);
    const double n = std::sqrt(0.01 + 0.04 + 1);
    EXPECT_NEAR(pose->normal.x, -0.1 / n, 1e-12);
    EXPECT_NEAR(pose->normal.y, -0.2 / n, 1e-12);
    EXPECT_NEAR(pose->normal.z, 1 / n, 1e-12);
    // Rising along (cos, sin)(heading): nose up; the left side (-sin, cos) is higher too.
    EXPECT_NEAR(pose->pitch, std::atan(0.1 * std::cos(heading) + 0.2 * std::sin(heading)), 1e-12);
    EXPECT_NEAR(pose->roll, std::atan(-0.1 * std::sin(heading) + 0.2 * std::cos(heading)), 1e-12);
}

TEST(BodyTest, OnABumpARigidBodyRestsOnThreeWheelsAndOneHangs) {
    // Wheels at (+-1, +-1), flat ground but 0.5 m under the front left one: the body rocks onto
    // the diagonal through that wheel and the rear right one, its origin 0.25 m up.
    const std::vector<Vec3> grounds = {{1, 1, 0.5}, {1, -1, 0}, {-1, 1, 0}, {-1, -1, 0}};
    const std::optional<RestingPose> pose = RestOn(grounds, {0, 0}, 0);
    ASSERT_TRUE(pose);
    EXPECT_NEAR(pose->height, 0.25, 1e-12);
    EXPECT_NEAR(pose->clearance, 0.5, 1e-12);
    EXPECT_EQ(pose->supports[0], 0U);  // the front left wheel carries it
    EXPECT_TRUE(pose->supports[1] == 3 || pose->supports[2] == 3);
    // Whatever the triple, no wheel's ground is above the body's plane.
    for (const Vec3& g : grounds) {
        const double plane =
            pose->height - (pose->normal.x * g.x + pose->normal.y * g.y) / pose->normal.z;
        EXPECT_GE(plane, g.z - 1e-12);
    }
}

TEST(BodyTest, WithoutThreeGroundsAroundItsOriginTheBodyHasNoPose) {
    const double nan = std::nan("");
    EXPECT_FALSE(RestOn(std::vector<Vec3>{{1, 1, 0}, {1, -1, 0}}, {0, 0}, 0));
    EXPECT_FALSE(RestOn(std::vector<Vec3>{{1, 1, 0}, {1, -1, nan}, {-1, 1, 0}}, {0, 0}, 0));
    // The origin outside the wheels' polygon: it would tip.
    EXPECT_FALSE(RestOn(std::vector<Vec3>{{1, 1, 0}, {1, -1, 0}, {3, 0, 0}}, {0, 0}, 0));
}

// A body's pose from its precomputed supports (or RestOn's search, for many contacts) is the
// plane RestOn finds in the world, on random grounds: rings of 3 to 16 contacts, some without
// ground, at random headings.
TEST(BodyTest, APosesSupportsFindWhatRestOnFindsForEveryShape) {
    std::mt19937_64 rng(21);
    std::uniform_real_distribution<double> height(-2, 2), unit(0, 1);
    const MeshInput input = testing::GridInput(4, 4, 10.0, 0.0, 0.0, testing::Hills, 1);
    const Terrain terrain = Terrain::Make(testing::MustBuild(input));  // for disks only: unused
    size_t poses = 0;
    for (const size_t n : {3UL, 4UL, 5UL, 8UL, 12UL, 16UL}) {
        Footprint ring;
        for (size_t i = 0; i < n; ++i) {
            const double angle = 2 * std::numbers::pi * (static_cast<double>(i) + 0.3 * unit(rng)) /
                                 static_cast<double>(n);
            const double radius = 1 + unit(rng);
            ring.contacts.push_back({radius * std::cos(angle), radius * std::sin(angle)});
        }
        ASSERT_EQ(ring.Problem(10), "") << n;
        Body body(ring);
        for (int trial = 0; trial < 300; ++trial) {
            const Vec2 origin{100 * unit(rng), 100 * unit(rng)};
            const double heading = 6 * unit(rng);
            const std::vector<Vec2> at = ContactPositions(ring, origin, heading);
            std::vector<Vec3> grounds;
            for (const Vec2 p : at) {
                grounds.push_back({p.x, p.y, unit(rng) < 0.1 ? std::nan("") : height(rng)});
            }
            size_t next = 0;
            BodyAnswer answer;
            body.FollowWith(
                [&](Session&, Vec2 p) {
                    const double z = grounds[next++].z;
                    LocateResult r;
                    r.status = std::isfinite(z) ? LocateStatus::kOk : LocateStatus::kOutside;
                    r.height = z;
                    r.position = p;
                    return r;
                },
                terrain, at, heading, answer);
            const std::optional<RestingPose> want = RestOn(grounds, origin, heading);
            ASSERT_EQ(answer.pose.has_value(), want.has_value()) << n << " " << trial;
            if (!want) continue;
            ++poses;
            EXPECT_EQ(answer.pose->supports, want->supports) << n << " " << trial;
            EXPECT_NEAR(answer.pose->height, want->height, 1e-9);
            EXPECT_NEAR(answer.pose->pitch, want->pitch, 1e-9);
            EXPECT_NEAR(answer.pose->roll, want->roll, 1e-9);
            EXPECT_NEAR(answer.pose->clearance, want->clearance, 1e-9);
        }
    }
    EXPECT_GT(poses, 1000U);
}

struct Layouts {
    std::unique_ptr<Terrain> mesh, grid;
};

Layouts BundledTerrain() {
    GridReadResult read = ReadAsciiGrid(TERRAIN_DEFAULT_GRID);
    EXPECT_TRUE(read.ok()) << read.error;
    BuildResult built = BuildMesh(TriangulateGrid(read.grid));
    EXPECT_TRUE(built.ok()) << built.message;
    Layouts l;
    l.mesh = std::make_unique<Terrain>(Terrain::Make(std::move(built.mesh)));
    l.grid = std::make_unique<Terrain>(
        Terrain::FromGrid(std::make_shared<const GridSurface>(GridSurface::Build(read.grid))));
    return l;
}

TEST(BodyTest, EveryContactAnswersAsTheOracleDoesOnItsOwnWalk) {
    const Layouts l = BundledTerrain();
    const auto nas = MakeCoreLocator("nas", *l.mesh);
    const auto brute = MakeCoreLocator("brute", *l.mesh);
    const Bounds b = l.mesh->bounds();
    const double edge = l.mesh->mean_edge_length();
    Body car(
        Contacts({{2 * edge, edge}, {2 * edge, -edge}, {-2 * edge, edge}, {-2 * edge, -edge}}));
    // Four points, each walking one contact's path alone: what the body costs at most.
    std::vector<Session> alone(4);
    std::mt19937_64 rng(3);
    const std::vector<Vec2> walk = testing::RandomWaypointWalk(
        {b.min_x - 3 * edge, b.min_y - 3 * edge, b.max_x + 3 * edge, b.max_y + 3 * edge},
        0.3 * edge, 3000, rng);
    double heading = 0;
    uint64_t body_tests = 0, point_tests = 0, poses = 0;
    for (const Vec2 p : walk) {
        heading += 0.05;
        const BodyAnswer answer = car.Follow(*nas, p, heading);
        ASSERT_EQ(answer.contacts.size(), 4U);
        const std::vector<Vec2> at = ContactPositions(car.footprint(), p, heading);
        std::vector<Vec3> grounds;
        for (size_t i = 0; i < 4; ++i) {
            Session fresh;
            const LocateResult truth = brute->Follow(fresh, at[i]);
            const LocateResult& got = answer.contacts[i];
            ASSERT_EQ(got.status, truth.status) << "contact " << i;
            if (truth.status == LocateStatus::kOk) {
                ASSERT_EQ(got.height, truth.height) << "contact " << i;
            }
            grounds.push_back({at[i].x, at[i].y,
                               truth.status == LocateStatus::kOk ? truth.height : std::nan("")});
        }
        const std::optional<RestingPose> want = RestOn(grounds, p, heading);
        ASSERT_EQ(answer.pose.has_value(), want.has_value());
        if (want) {
            // The body computes its pose in its own frame: the same plane, to rounding.
            EXPECT_NEAR(answer.pose->height, want->height, 1e-9 * (1 + std::abs(want->height)));
            EXPECT_EQ(answer.pose->supports, want->supports);
            EXPECT_NEAR(answer.pose->pitch, want->pitch, 1e-9);
            EXPECT_NEAR(answer.pose->roll, want->roll, 1e-9);
            EXPECT_NEAR(answer.pose->normal.x, want->normal.x, 1e-9);
            EXPECT_NEAR(answer.pose->normal.y, want->normal.y, 1e-9);
            EXPECT_NEAR(answer.pose->normal.z, want->normal.z, 1e-9);
            ++poses;
        }
        body_tests += answer.tests;
        for (size_t i = 0; i < 4; ++i)
            point_tests += nas->Follow(alone[i], at[i]).cost.triangle_tests;
    }
    EXPECT_GT(poses, 2000U);
    // A body costs its contacts' walks and nothing more: each walks from its own last triangle.
    EXPECT_EQ(body_tests, point_tests);
}

// The ground under a disk by a dense polar sampling (`located` by a locator the oracle tests
// check).
double SampledMaximum(const Locator& located, Vec2 centre, double radius) {
    double best = -INFINITY;
    for (int ring = 0; ring <= 40; ++ring) {
        const double r = radius * ring / 40;
        for (int k = 0; k < (ring == 0 ? 1 : 96); ++k) {
            const double a = 2 * kPi * k / 96;
            Session s;
            const LocateResult got =
                located.Follow(s, {centre.x + r * std::cos(a), centre.y + r * std::sin(a)});
            if (got.status == LocateStatus::kOk) best = std::max(best, got.height);
        }
    }
    return best;
}

// The triangles of `mesh` a disk overlaps, by testing every one.
uint32_t CoveredTriangles(const TriangleMesh& mesh, Vec2 centre, double radius) {
    uint32_t covered = 0;
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t) {
        Vec2 c[3];
        for (int i = 0; i < 3; ++i) {
            const LatticePoint q = mesh.corner(t, i);
            c[i] = mesh.frame().ToWorld(q.x, q.y);
        }
        auto side = [&](int i) {
            const Vec2 a = c[i], b = c[(i + 1) % 3];
            return (b.x - a.x) * (centre.y - a.y) - (b.y - a.y) * (centre.x - a.x);
        };
        bool overlaps = side(0) >= 0 && side(1) >= 0 && side(2) >= 0;  // counter-clockwise
        for (int i = 0; i < 3 && !overlaps; ++i) {
            const Vec2 a = c[i], b = c[(i + 1) % 3];
            const double dx = b.x - a.x, dy = b.y - a.y;
            const double t_on = std::clamp(
                ((centre.x - a.x) * dx + (centre.y - a.y) * dy) / (dx * dx + dy * dy), 0.0, 1.0);
            overlaps = std::hypot(a.x + t_on * dx - centre.x, a.y + t_on * dy - centre.y) <= radius;
        }
        covered += overlaps;
    }
    return covered;
}

TEST(BodyTest, ADisksHighestGroundIsAtLeastEverySampleAndIsGroundInTheDisk) {
    const Layouts l = BundledTerrain();
    const double edge = l.mesh->mean_edge_length();
    const Bounds b = l.mesh->bounds();
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> ux(b.min_x + 4 * edge, b.max_x - 4 * edge),
        uy(b.min_y + 4 * edge, b.max_y - 4 * edge), ur(0.05 * edge, 3 * edge);
    for (const Terrain* terrain : {l.mesh.get(), l.grid.get()}) {
        const auto locator = MakeCoreLocator(terrain->grid_only() ? "nas-grid" : "nas", *terrain);
        const auto sampler = MakeCoreLocator("nas", *l.mesh);
        const auto brute = MakeCoreLocator("brute", *l.mesh);
        for (int i = 0; i < 25; ++i) {
            const Vec2 centre{ux(rng), uy(rng)};
            const double radius = ur(rng);
            Body avatar(Disk(radius));
            const BodyAnswer answer = avatar.Follow(*locator, centre, 0);
            ASSERT_TRUE(answer.disk) << i;
            const DiskMaximum& disk = *answer.disk;
            EXPECT_GE(disk.height, SampledMaximum(*sampler, centre, radius) - 1e-9) << i;
            EXPECT_LE(std::hypot(disk.at.x - centre.x, disk.at.y - centre.y), radius * (1 + 1e-9));
            Session s;
            const LocateResult there = brute->Follow(s, disk.at);
            ASSERT_EQ(there.status, LocateStatus::kOk);
            // The same ground, up to the oracle's snap of `at` to the lattice (a fraction of a
            // millimetre here).
            EXPECT_NEAR(disk.height, there.height, 1e-4) << i;
            // It visits each triangle the disk covers once, and no other.
            EXPECT_EQ(disk.triangles, CoveredTriangles(l.mesh->mesh, centre, radius)) << i;
        }
    }
}

}  // namespace
}  // namespace terrain
