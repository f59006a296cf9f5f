// Bodies on the wire (EntityUpdate.footprint): each contact of a car answered as the core's Body
// answers it and as the brute-force oracle does, a disk's highest ground, blocked moves naming
// the contact, bodies mixed with points in one message, the memory a body is charged for, and
// the footprints and shapes that are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "follow_stream.h"
#include "server_test_support.h"
#include "terrain/body.h"
#include "terrain/core_locators.h"
#include "test_meshes.h"

namespace terrain::server {
namespace {

using testkit::Update;

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

std::shared_ptr<const ServedTerrain> Hills(double blocked_fraction) {
    MeshInput input = testing::GridInput(60, 60, 10.0, 1000.0, 2000.0, testing::Hills, 5);
    if (blocked_fraction > 0) testing::BlockSome(input, blocked_fraction, 7);
    return MakeServedTerrain(Terrain::Make(testing::MustBuild(input)), "nas");
}

Footprint Car() {
    Footprint f;
    f.contacts = {{12, 6}, {12, -6}, {-12, 6}, {-12, -6}};
    return f;
}

v1::Footprint ToProto(const Footprint& f) {
    v1::Footprint out;
    for (const Vec2 c : f.contacts) {
        v1::Point2& p = *out.add_contacts();
        p.set_x(c.x);
        p.set_y(c.y);
    }
    out.set_radius(f.radius);
    return out;
}

v1::EntityUpdate BodyUpdate(uint64_t id, Vec2 at, double heading, const Footprint* declare) {
    v1::EntityUpdate u = Update(id, 0, at.x, at.y);
    u.set_heading(heading);
    if (declare != nullptr) *u.mutable_footprint() = ToProto(*declare);
    return u;
}

class BodyServingTest : public ::testing::Test {
  protected:
    explicit BodyServingTest(double blocked = 0)
        : served_(Hills(blocked)),
          catalogue_(SingleDatasetCatalogue(served_)),
          accounts_(config_, metrics_, FollowStream::kSessionBytes) {}

    grpc::Status Send(FollowStream& stream, const v1::FollowRequest& request,
                      v1::FollowResponse& response, uint32_t now_s = 0) {
        MessageCounts counts;
        std::optional<Refusal> refusal;
        return stream.Process(request, response, now_s, counts, refusal);
    }
    v1::FollowResponse MustSend(FollowStream& stream, const v1::FollowRequest& request) {
        v1::FollowResponse response;
        const grpc::Status status = Send(stream, request, response);
        EXPECT_TRUE(status.ok()) << status.error_message();
        return response;
    }
    // The status a stream's first request gets.
    grpc::Status FirstStatus(const v1::FollowRequest& request) {
        FollowStream stream(catalogue_, config_, accounts_.Get("first"));
        v1::FollowResponse response;
        return Send(stream, request, response);
    }
    std::vector<Vec2> Walk(size_t steps, uint64_t seed, double margin) const {
        std::mt19937_64 rng(seed);
        const Bounds b = served_->terrain.bounds();
        return testing::RandomWaypointWalk(
            {b.min_x - margin, b.min_y - margin, b.max_x + margin, b.max_y + margin}, 3.0, steps,
            rng);
    }

    ServerConfig config_;
    Metrics metrics_;
    std::shared_ptr<const ServedTerrain> served_;
    LiveCatalogue catalogue_;
    ClientAccounts accounts_;
};

TEST_F(BodyServingTest, ACarsContactsAnswerAsTheCoreBodyAndTheOracleBesidePoints) {
    FollowStream stream(catalogue_, config_, accounts_.Get("car"));
    const Footprint car = Car();
    Body core(car);  // the same body followed in the core, on its own
    Session point;   // entity 2, a point in the same messages
    const auto brute = MakeCoreLocator("brute", served_->terrain);
    const std::vector<Vec2> walk = Walk(1500, 11, 30);
    double heading = 0.3;
    size_t poses = 0, outside = 0;
    for (size_t step = 0; step < walk.size(); ++step) {
        heading += 0.04;
        const Vec2 p = walk[step];
        const Vec2 q{p.y - 1000, p.x + 1000};  // the point's walk: the body's, mirrored
        v1::FollowRequest request;
        // The footprint is declared once; the point's update comes before the body's.
        *request.add_updates() = Update(2, step, q.x, q.y);
        *request.add_updates() = BodyUpdate(1, p, heading, step == 0 ? &car : nullptr);
        const v1::FollowResponse response = MustSend(stream, request);
        ASSERT_EQ(response.results_size(), 2);

        const v1::EntityResult& body = response.results(1);
        ASSERT_TRUE(body.has_body());
        const BodyAnswer want = core.Follow(*served_->locator, p, heading);
        const std::vector<Vec2> at = ContactPositions(car, p, heading);
        ASSERT_EQ(body.body().contacts_size(), 4);
        for (int i = 0; i < 4; ++i) {
            const v1::ContactGround& got = body.body().contacts(i);
            const LocateResult& core_contact = want.contacts[static_cast<size_t>(i)];
            Session fresh;
            const LocateResult truth = brute->Follow(fresh, at[static_cast<size_t>(i)]);
            ASSERT_EQ(got.status(), served_->StatusOf(truth)) << step << " contact " << i;
            ASSERT_EQ(got.tests(), core_contact.cost.triangle_tests);
            EXPECT_EQ(got.position().x(), at[static_cast<size_t>(i)].x);
            EXPECT_EQ(got.position().y(), at[static_cast<size_t>(i)].y);
            if (truth.status == LocateStatus::kOk) {
                ASSERT_TRUE(SameBits(got.height(), truth.height)) << step << " contact " << i;
                ASSERT_EQ(got.triangle().triangle(), truth.triangle);
            }
        }
        ASSERT_EQ(body.body().has_pose(), want.pose.has_value()) << step;
        uint32_t tests = 0;
        for (const LocateResult& c : want.contacts) tests += c.cost.triangle_tests;
        EXPECT_EQ(body.tests(), tests);
        EXPECT_EQ(body.position().x(), p.x);
        if (want.pose) {
            ++poses;
            ASSERT_EQ(body.status(), v1::LOCATE_STATUS_OK);
            EXPECT_TRUE(SameBits(body.height(), want.pose->height));
            EXPECT_TRUE(SameBits(body.body().pose().height(), want.pose->height));
            EXPECT_TRUE(SameBits(body.normal().z(), want.pose->normal.z));
            EXPECT_TRUE(SameBits(body.body().pose().pitch(), want.pose->pitch));
            EXPECT_GE(body.body().pose().clearance(), 0);
        } else {
            ++outside;
            EXPECT_NE(body.status(), v1::LOCATE_STATUS_OK);
            EXPECT_TRUE(std::isnan(body.height()));
        }
        // The point beside the body walks as a point alone does.
        const LocateResult alone = served_->locator->Follow(point, q);
        ASSERT_EQ(response.results(0).status(), served_->StatusOf(alone));
        ASSERT_EQ(response.results(0).tests(), alone.cost.triangle_tests);
        EXPECT_FALSE(response.results(0).has_body());
    }
    EXPECT_GT(poses, 1000U);
    EXPECT_GT(outside, 0U);  // the walk leaves the terrain: a contact off it means no pose
    EXPECT_EQ(stream.totals().body_updates, walk.size());
}

TEST_F(BodyServingTest, ADiskAnswersTheHighestGroundUnderIt) {
    FollowStream stream(catalogue_, config_, accounts_.Get("avatar"));
    Footprint disk;
    disk.radius = 14;
    const auto brute = MakeCoreLocator("brute", served_->terrain);
    const std::vector<Vec2> walk = Walk(300, 5, -20);
    for (size_t step = 0; step < walk.size(); ++step) {
        v1::FollowRequest request;
        *request.add_updates() = BodyUpdate(9, walk[step], 0, step == 0 ? &disk : nullptr);
        const v1::FollowResponse response = MustSend(stream, request);
        const v1::EntityResult& r = response.results(0);
        Session fresh;
        const LocateResult centre = brute->Follow(fresh, walk[step]);
        ASSERT_EQ(centre.status, LocateStatus::kOk);
        const DiskMaximum want =
            HighestUnderDisk(served_->terrain, centre.triangle, walk[step], disk.radius);
        ASSERT_EQ(r.status(), v1::LOCATE_STATUS_OK);
        ASSERT_TRUE(r.body().has_highest());
        EXPECT_TRUE(SameBits(r.height(), want.height));
        EXPECT_TRUE(SameBits(r.body().highest().height(), want.height));
        EXPECT_EQ(r.body().highest().triangle().triangle(), want.triangle);
        EXPECT_EQ(r.triangle().triangle(), want.triangle);
        EXPECT_EQ(r.body().highest().triangles(), want.triangles);
        EXPECT_LE(std::hypot(r.body().highest().position().x() - walk[step].x,
                             r.body().highest().position().y() - walk[step].y),
                  disk.radius * (1 + 1e-12));
        EXPECT_GE(r.height(), centre.height);  // the centre is under the disk too
    }
}

TEST_F(BodyServingTest, ABodyIsChargedForItsMemoryAndGivesItAllBack) {
    config_.idle_session_seconds = 10;
    const std::shared_ptr<ClientAccount> account = accounts_.Get("budget");
    {
        FollowStream stream(catalogue_, config_, account);
        const Footprint car = Car();
        v1::FollowRequest request;
        *request.add_updates() = BodyUpdate(1, {1300, 2300}, 0, &car);
        *request.add_updates() = Update(2, 0, 1300, 2300);
        v1::FollowResponse response = MustSend(stream, request);
        const uint32_t units = response.results(0).body().session_units();
        // A body holds its sessions, footprint and buffers: more than a point, less than its
        // four contacts as points would with their map entries (each contact a Session).
        EXPECT_GT(units, 1U);
        EXPECT_LE(units * FollowStream::kSessionBytes,
                  Body(car).memory_bytes() + 2 * FollowStream::kSessionBytes);
        EXPECT_EQ(account->sessions(), units + 1);
        // Re-declared as a disk: charged as a disk.
        Footprint disk;
        disk.radius = 5;
        request.Clear();
        *request.add_updates() = BodyUpdate(1, {1300, 2300}, 0, &disk);
        response = MustSend(stream, request);
        const uint32_t disk_units = response.results(0).body().session_units();
        EXPECT_LT(disk_units, units);
        EXPECT_EQ(account->sessions(), disk_units + 1);
        // Released: every unit back.
        request.Clear();
        request.add_released_entity_ids(1);
        MustSend(stream, request);
        EXPECT_EQ(account->sessions(), 1U);
        // Idle: expired with its units.
        request.Clear();
        *request.add_updates() = BodyUpdate(3, {1300, 2300}, 0, &car);
        response = MustSend(stream, request);
        EXPECT_EQ(account->sessions(), 1U + units);
        EXPECT_EQ(stream.ExpireIdle(100), 2U);
        EXPECT_EQ(account->sessions(), 0U);
        request.Clear();
        *request.add_updates() = BodyUpdate(4, {1300, 2300}, 0, &car);
        MustSend(stream, request);
        EXPECT_EQ(account->sessions(), units);
    }
    EXPECT_EQ(account->sessions(), 0U);  // the stream's end returns the rest
}

TEST_F(BodyServingTest, ABudgetThatHoldsPointsRefusesABodyTooLarge) {
    config_.limits.max_client_session_bytes = 3 * FollowStream::kSessionBytes;
    ClientAccounts accounts(config_, metrics_, FollowStream::kSessionBytes);
    FollowStream stream(catalogue_, config_, accounts.Get("small"));
    const Footprint car = Car();
    v1::FollowRequest request;
    *request.add_updates() = BodyUpdate(1, {1300, 2300}, 0, &car);
    v1::FollowResponse response;
    const grpc::Status status = Send(stream, request, response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << status.error_message();
    EXPECT_NE(status.error_message().find("session"), std::string::npos) << status.error_message();
}

TEST_F(BodyServingTest, FootprintsThatCannotBeFollowedEndTheStreamSayingWhy) {
    auto declare = [&](const v1::Footprint& footprint) {
        v1::FollowRequest request;
        *request.add_updates() = Update(1, 0, 1300, 2300);
        v1::EntityUpdate& u = *request.add_updates();
        u = Update(2, 0, 1300, 2300);
        *u.mutable_footprint() = footprint;
        return FirstStatus(request);
    };
    auto expect_refused = [&](const v1::Footprint& footprint, const std::string& why) {
        const grpc::Status status = declare(footprint);
        EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << why;
        EXPECT_NE(status.error_message().find("FollowRequest.updates[1].footprint"),
                  std::string::npos)
            << status.error_message();
        EXPECT_NE(status.error_message().find(why), std::string::npos) << status.error_message();
    };
    Footprint f;
    expect_refused(ToProto(f), "contact points, or a disk's radius");
    f.radius = 51;
    expect_refused(ToProto(f), "radius");
    f.radius = std::nan("");
    expect_refused(ToProto(f), "radius");
    f.radius = 0;
    f.contacts = {{1, 0}, {-1, 0}};
    expect_refused(ToProto(f), "two contacts");
    f.contacts = {{1, 1}, {2, 1}, {2, -1}};
    expect_refused(ToProto(f), "convex hull (it would tip)");
    f.contacts = {{60, 0}};
    expect_refused(ToProto(f), "farther than");
    f.contacts.assign(17, Vec2{1, 1});
    expect_refused(ToProto(f), "max_body_contacts = 16");
    f.contacts = {{1, 0}, {-1, 1}, {-1, -1}};
    f.radius = 2;
    expect_refused(ToProto(f), "not both");
    // A footprint within the server's own limit is followed.
    config_.max_body_extent = 80;
    f.radius = 0;
    f.contacts = {{60, 0}};
    EXPECT_TRUE(declare(ToProto(f)).ok());
}

TEST_F(BodyServingTest, BodiesUpdateInRowsOnly) {
    FollowStream stream(catalogue_, config_, accounts_.Get("shapes"));
    const Footprint car = Car();
    v1::FollowRequest rows;
    *rows.add_updates() = BodyUpdate(1, {1300, 2300}, 0, &car);
    MustSend(stream, rows);
    v1::FollowRequest columns;
    columns.mutable_columns()->add_entity_id(1);
    columns.mutable_columns()->add_x(1300);
    columns.mutable_columns()->add_y(2300);
    v1::FollowResponse response;
    const grpc::Status status = Send(stream, columns, response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(status.error_message().find("is a body"), std::string::npos)
        << status.error_message();
}

// The null service (the load tests' ceiling) answers bodies too, with its fixed ground: every
// contact OK at height 0, a level pose, a disk on its centre's.
TEST_F(BodyServingTest, TheNullServiceAnswersBodiesWithItsFixedGround) {
    MeshInput input = testing::GridInput(10, 10, 10.0, 0.0, 0.0, testing::Hills, 5);
    const LiveCatalogue null_catalogue(SingleDatasetCatalogue(
        MakeServedTerrain(Terrain::Make(testing::MustBuild(input)), kNullLocator)));
    FollowStream stream(null_catalogue, config_, accounts_.Get("null"));
    const Footprint car = Car();
    Footprint disk;
    disk.radius = 3;
    v1::FollowRequest request;
    *request.add_updates() = BodyUpdate(1, {50, 50}, 0.5, &car);
    *request.add_updates() = BodyUpdate(2, {50, 50}, 0, &disk);
    const v1::FollowResponse response = MustSend(stream, request);
    for (const v1::EntityResult& r : response.results()) {
        EXPECT_EQ(r.status(), v1::LOCATE_STATUS_OK) << r.entity_id();
        EXPECT_EQ(r.height(), 0) << r.entity_id();
        for (const v1::ContactGround& c : r.body().contacts()) EXPECT_EQ(c.height(), 0);
    }
    EXPECT_TRUE(response.results(0).body().has_pose());
    EXPECT_EQ(response.results(0).body().pose().pitch(), 0);
}

class BlockedBodyTest : public BodyServingTest {
  protected:
    BlockedBodyTest() : BodyServingTest(0.08) {}
};

TEST_F(BlockedBodyTest, ABlockedTriangleUnderAnyContactBlocksTheBodyNamingTheContact) {
    FollowStream stream(catalogue_, config_, accounts_.Get("blocked"));
    const Footprint car = Car();
    Body core(car);
    const std::vector<Vec2> walk = Walk(1500, 4, -15);
    size_t blocked = 0;
    for (size_t step = 0; step < walk.size(); ++step) {
        v1::FollowRequest request;
        *request.add_updates() = BodyUpdate(1, walk[step], 1.0, step == 0 ? &car : nullptr);
        const v1::FollowResponse response = MustSend(stream, request);
        const v1::EntityResult& r = response.results(0);
        const BodyAnswer want = core.Follow(*served_->locator, walk[step], 1.0);
        ASSERT_EQ(r.body().has_blocked_contact(), want.blocked_contact.has_value()) << step;
        if (!want.blocked_contact) continue;
        ++blocked;
        const uint32_t c = r.body().blocked_contact();
        EXPECT_EQ(c, *want.blocked_contact);
        EXPECT_EQ(r.status(), v1::LOCATE_STATUS_BLOCKED);
        EXPECT_EQ(r.body().contacts(static_cast<int>(c)).status(), v1::LOCATE_STATUS_BLOCKED);
        EXPECT_FALSE(r.body().has_pose());
        // Where that contact stopped: on its way from its last position, short of its target.
        const LocateResult& stop = want.contacts[c];
        EXPECT_EQ(r.body().contacts(static_cast<int>(c)).position().x(), stop.position.x);
        for (int i = 0; i < static_cast<int>(c); ++i) {
            EXPECT_NE(r.body().contacts(i).status(), v1::LOCATE_STATUS_BLOCKED);
        }
    }
    EXPECT_GT(blocked, 20U);
}

}  // namespace
}  // namespace terrain::server
