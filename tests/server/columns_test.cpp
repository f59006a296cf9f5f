// Columnar messages (PointColumns, EntityColumns): the same answers as rows, bit for bit, and
// both equal to per-update Follow in order (entities repeated within a message, blocked stops,
// holes, NaN and outside positions, hints, normals, datasets), and their shape errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <vector>

#include "follow_stream.h"
#include "ground_columns.h"
#include "handlers.h"
#include "server_test_support.h"
#include "terrain/core_locators.h"
#include "test_meshes.h"

namespace terrain::server {
namespace {

// A 40 x 40-cell grid with holes and blocked clumps, served by nas with its batches always
// interleaved (as on a terrain larger than the caches), so that a message's entities are
// located side by side.
std::shared_ptr<const ServedTerrain> RoughTerrain(double x0 = 0) {
    MeshInput input = testing::GridInput(40, 40, 10.0, x0, 0.0, testing::Hills, 5);
    testing::PunchHoles(input, 0.05, 6);
    testing::BlockSome(input, 0.08, 7);
    std::unique_ptr<ServedTerrain> served =
        MakeServedTerrain(Terrain::Make(testing::MustBuild(input)), "nas");
    served->locator =
        std::make_unique<NasLocator>(served->terrain, NasOptions{.batch_prefetch_above_bytes = 0});
    return served;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Every update of `messages`: entity ids and positions, some entities twice in one message,
// some positions outside or NaN.
struct Message {
    std::vector<uint64_t> ids;
    std::vector<Vec2> at;
};
std::vector<Message> RandomMessages(const Bounds& box, size_t count, uint64_t seed) {
    std::mt19937_64 rng(seed);
    constexpr size_t kEntities = 120;
    std::vector<std::vector<Vec2>> walks;
    for (size_t e = 0; e < kEntities; ++e) {
        walks.push_back(testing::RandomWaypointWalk(box, 4.0, 400, rng));
    }
    std::vector<size_t> next(kEntities, 0);
    std::uniform_int_distribution<size_t> pick(0, kEntities - 1);
    std::uniform_int_distribution<int> odd(0, 99);
    std::vector<Message> messages(count);
    for (Message& m : messages) {
        for (int i = 0; i < 90; ++i) {
            const size_t e = pick(rng);
            Vec2 p = walks[e][next[e]++ % walks[e].size()];
            if (odd(rng) == 0) p = {box.max_x + 50, p.y};
            if (odd(rng) == 1) p.x = std::nan("");
            m.ids.push_back(e + 1);
            m.at.push_back(p);
        }
    }
    return messages;
}

class ColumnsTest : public ::testing::Test {
  protected:
    ColumnsTest()
        : served_(RoughTerrain()),
          catalogue_(SingleDatasetCatalogue(served_)),
          accounts_(config_, metrics_, FollowStream::kSessionBytes) {}

    v1::FollowResponse Process(FollowStream& stream, const v1::FollowRequest& request) {
        v1::FollowResponse response;
        MessageCounts counts;
        std::optional<server::Refusal> refusal;
        const grpc::Status status = stream.Process(request, response, 0, counts, refusal);
        EXPECT_TRUE(status.ok()) << status.error_message();
        return response;
    }
    grpc::Status Refused(const v1::FollowRequest& request) {
        FollowStream stream(catalogue_, config_, accounts_.Get("test"));
        v1::FollowResponse response;
        MessageCounts counts;
        std::optional<server::Refusal> refusal;
        return stream.Process(request, response, 0, counts, refusal);
    }

    ServerConfig config_;
    Metrics metrics_;
    std::shared_ptr<const ServedTerrain> served_;
    LiveCatalogue catalogue_;
    ClientAccounts accounts_;
};

TEST_F(ColumnsTest, FollowColumnsAnswerAsRowsAndAsFollowInOrder) {
    FollowStream rows(catalogue_, config_, accounts_.Get("rows"));
    FollowStream columns(catalogue_, config_, accounts_.Get("columns"));
    std::map<uint64_t, Session> reference;  // per-update Follow, in order
    size_t blocked = 0, repeated = 0, outside = 0, compared = 0;
    for (const Message& m : RandomMessages(served_->terrain.mesh.bounds(), 60, 8)) {
        v1::FollowRequest row_request, column_request;
        v1::EntityColumns& c = *column_request.mutable_columns();
        c.set_with_normals(compared % 2 == 0);
        std::map<uint64_t, int> seen;
        for (size_t i = 0; i < m.ids.size(); ++i) {
            *row_request.add_updates() = testkit::Update(m.ids[i], i, m.at[i].x, m.at[i].y);
            c.add_entity_id(m.ids[i]);
            c.add_x(m.at[i].x);
            c.add_y(m.at[i].y);
            repeated += seen[m.ids[i]]++ > 0;
        }
        const v1::FollowResponse by_rows = Process(rows, row_request);
        const v1::FollowResponse by_columns = Process(columns, column_request);
        ASSERT_EQ(by_rows.results_size(), static_cast<int>(m.ids.size()));
        ASSERT_EQ(by_columns.results_size(), 0);
        const v1::EntityResultColumns& out = by_columns.columns();
        const v1::GroundColumns& g = out.ground();
        ASSERT_EQ(g.status_size(), static_cast<int>(m.ids.size()));
        EXPECT_EQ(g.pack_id(), served_->pack_id);
        EXPECT_EQ(g.normal_z_size(), c.with_normals() ? g.status_size() : 0);
        int stop = 0;
        for (size_t i = 0; i < m.ids.size(); ++i) {
            const auto k = static_cast<int>(i);
            const LocateResult expected = served_->Follow(reference[m.ids[i]], m.at[i]);
            const v1::EntityResult& r = by_rows.results(k);
            ASSERT_EQ(r.status(), served_->StatusOf(expected)) << i;
            ASSERT_TRUE(SameBits(r.height(), HasGround(expected) ? expected.height : std::nan("")))
                << i;
            ASSERT_EQ(r.tests(), expected.cost.triangle_tests)
                << i << " status " << r.status() << " at " << m.at[i].x << "," << m.at[i].y
                << " entity " << m.ids[i] << " triangle " << expected.triangle;
            ASSERT_EQ(r.has_triangle(), expected.triangle != kNoTriangle) << i;
            if (r.has_triangle()) {
                ASSERT_EQ(r.triangle().triangle(), expected.triangle) << i;
            }
            // The columns say the same.
            ASSERT_EQ(g.status(k), r.status()) << i;
            ASSERT_TRUE(SameBits(g.height(k), r.height())) << i;
            ASSERT_EQ(g.tests(k), r.tests()) << i;
            ASSERT_EQ(g.triangle(k), r.has_triangle() ? r.triangle().triangle() : kNoTriangle);
            if (c.with_normals()) {
                ASSERT_TRUE(SameBits(g.normal_x(k), r.has_triangle() ? r.normal().x() : 0.0));
                ASSERT_TRUE(SameBits(g.normal_y(k), r.has_triangle() ? r.normal().y() : 0.0));
                ASSERT_TRUE(SameBits(g.normal_z(k), r.has_triangle() ? r.normal().z() : 0.0));
            }
            if (r.status() == v1::LOCATE_STATUS_BLOCKED) {
                ++blocked;
                ASSERT_LT(stop, out.stopped_row_size());
                EXPECT_EQ(out.stopped_row(stop), i);
                EXPECT_TRUE(SameBits(out.stopped_x(stop), r.position().x()));
                EXPECT_TRUE(SameBits(out.stopped_y(stop), r.position().y()));
                ++stop;
            }
            outside += r.status() == v1::LOCATE_STATUS_OUTSIDE;
            ++compared;
        }
        EXPECT_EQ(stop, out.stopped_row_size());
    }
    // The walks met every case.
    EXPECT_GT(blocked, 20u);
    EXPECT_GT(repeated, 500u);
    EXPECT_GT(outside, 20u);
    EXPECT_EQ(compared, 60u * 90u);
}

TEST_F(ColumnsTest, ColumnHintsSeedNewSessionsAsRowHintsDo) {
    FollowStream first(catalogue_, config_, accounts_.Get("first"));
    v1::FollowRequest request;
    std::mt19937_64 rng(9);
    const Bounds box = served_->terrain.mesh.bounds();
    std::uniform_real_distribution<double> ux(box.min_x, box.max_x), uy(box.min_y, box.max_y);
    for (uint64_t e = 1; e <= 200; ++e)
        *request.add_updates() = testkit::Update(e, 1, ux(rng), uy(rng));
    const v1::FollowResponse answered = Process(first, request);

    // A new stream, each entity a hair further, hinted with its last triangle.
    FollowStream rows(catalogue_, config_, accounts_.Get("rows"));
    FollowStream columns(catalogue_, config_, accounts_.Get("columns"));
    v1::FollowRequest row_request, column_request;
    v1::EntityColumns& c = *column_request.mutable_columns();
    c.set_hint_pack_id(served_->pack_id);
    for (int i = 0; i < request.updates_size(); ++i) {
        const v1::EntityUpdate& u = request.updates(i);
        v1::EntityUpdate& next = *row_request.add_updates();
        next = testkit::Update(u.entity_id(), 2, u.x() + 1e-3, u.y() + 1e-3);
        c.add_entity_id(u.entity_id());
        c.add_x(next.x());
        c.add_y(next.y());
        const v1::EntityResult& before = answered.results(i);
        if (before.has_triangle()) {
            *next.mutable_hint() = before.triangle();
            c.add_hint_triangle(before.triangle().triangle());
        } else {
            c.add_hint_triangle(kNoTriangleColumn);
        }
    }
    const v1::FollowResponse by_rows = Process(rows, row_request);
    const v1::FollowResponse by_columns = Process(columns, column_request);
    int seeded = 0;
    for (int i = 0; i < by_rows.results_size(); ++i) {
        EXPECT_EQ(by_columns.columns().ground().tests(i), by_rows.results(i).tests()) << i;
        EXPECT_EQ(by_columns.columns().ground().triangle(i),
                  by_rows.results(i).has_triangle() ? by_rows.results(i).triangle().triangle()
                                                    : kNoTriangle);
        seeded +=
            by_rows.results(i).status() == v1::LOCATE_STATUS_OK && by_rows.results(i).tests() == 1;
    }
    EXPECT_GT(seeded, 100);  // most are still on their hinted triangle: one test

    // A hint of another terrain is ignored: located afresh.
    c.set_hint_pack_id(served_->pack_id + 1);
    FollowStream other(catalogue_, config_, accounts_.Get("other"));
    const v1::FollowResponse unhinted = Process(other, column_request);
    uint64_t tests = 0;
    for (const uint32_t t : unhinted.columns().ground().tests()) tests += t;
    EXPECT_GT(tests, 2u * 200u);
}

TEST_F(ColumnsTest, ColumnsOfTheWrongShapeAreInvalidArgumentNamingTheField) {
    v1::FollowRequest both;
    *both.add_updates() = testkit::Update(1, 1, 5, 5);
    both.mutable_columns()->add_entity_id(2);
    both.mutable_columns()->add_x(5);
    both.mutable_columns()->add_y(5);
    grpc::Status status = Refused(both);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(status.error_message().find("both updates and columns"), std::string::npos);

    v1::FollowRequest short_y;
    short_y.mutable_columns()->add_entity_id(1);
    short_y.mutable_columns()->add_entity_id(2);
    short_y.mutable_columns()->add_x(5);
    short_y.mutable_columns()->add_x(6);
    short_y.mutable_columns()->add_y(5);
    status = Refused(short_y);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(status.error_message().find("FollowRequest.columns.y: 1 values for 2 entity ids"),
              std::string::npos)
        << status.error_message();

    v1::FollowRequest hints = short_y;
    hints.mutable_columns()->add_y(6);
    hints.mutable_columns()->add_hint_triangle(0);
    status = Refused(hints);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(status.error_message().find("hint_triangle"), std::string::npos);

    v1::FollowRequest large;
    for (uint32_t i = 0; i <= config_.max_batch_updates; ++i) {
        large.mutable_columns()->add_entity_id(i);
        large.mutable_columns()->add_x(5);
        large.mutable_columns()->add_y(5);
    }
    status = Refused(large);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(status.error_message().find("FollowRequest.columns"), std::string::npos);

    v1::QueryHeightsRequest query;
    query.add_points()->set_x(1);
    query.mutable_columns()->add_x(1);
    query.mutable_columns()->add_y(1);
    v1::QueryHeightsResponse answer;
    status = AnswerQueryHeights(*served_, config_, query, answer);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(status.error_message().find("both points and columns"), std::string::npos);
    query.clear_points();
    query.mutable_columns()->add_x(2);
    status = AnswerQueryHeights(*served_, config_, query, answer);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(status.error_message().find("2 x values and 1 y values"), std::string::npos);
}

// QueryHeights by columns and by rows over two overlapping datasets (each point from the first
// with ground): the same answers, each row naming its dataset.
TEST_F(ColumnsTest, QueryColumnsAnswerAsRowsAcrossDatasets) {
    auto catalogue = std::make_shared<Catalogue>();
    catalogue->datasets["west"] = served_;
    const std::shared_ptr<const ServedTerrain> east = RoughTerrain(200);
    catalogue->datasets["east"] = east;
    catalogue->default_name = "west";
    std::mt19937_64 rng(10);
    std::uniform_real_distribution<double> ux(-20, 620), uy(-20, 420);
    for (const std::vector<std::string>& names :
         {std::vector<std::string>{}, {"west", "east"}, {"east", "west"}}) {
        v1::QueryHeightsRequest rows, columns;
        for (const std::string& name : names) {
            rows.add_datasets(name);
            columns.add_datasets(name);
        }
        columns.set_with_normals(true);
        for (int i = 0; i < 1000; ++i) {
            const double x = i % 97 == 0 ? std::nan("") : ux(rng), y = uy(rng);
            v1::Point2& p = *rows.add_points();
            p.set_x(x);
            p.set_y(y);
            columns.mutable_columns()->add_x(x);
            columns.mutable_columns()->add_y(y);
        }
        v1::QueryHeightsResponse by_rows, by_columns;
        ASSERT_TRUE(AnswerQueryHeights(*catalogue, config_, rows, by_rows).ok());
        ASSERT_TRUE(AnswerQueryHeights(*catalogue, config_, columns, by_columns).ok());
        const v1::GroundColumns& g = by_columns.columns();
        ASSERT_EQ(g.status_size(), 1000);
        EXPECT_EQ(g.dataset_index_size(), names.size() > 1 ? 1000 : 0);
        EXPECT_EQ(g.dataset_pack_id_size(), names.size() > 1 ? 2 : 0);
        std::map<int, int> statuses;
        for (int i = 0; i < 1000; ++i) {
            const v1::HeightResult& r = by_rows.results(i);
            ++statuses[r.status()];
            ASSERT_EQ(g.status(i), r.status()) << i;
            ASSERT_TRUE(SameBits(g.height(i), r.height())) << i;
            ASSERT_EQ(g.tests(i), r.tests()) << i;
            ASSERT_EQ(g.triangle(i), r.has_triangle() ? r.triangle().triangle() : kNoTriangle);
            ASSERT_TRUE(SameBits(g.normal_z(i), r.has_triangle() ? r.normal().z() : 0.0)) << i;
            if (names.size() > 1) {
                const uint32_t d = g.dataset_index(i);
                ASSERT_EQ(names[d], r.dataset()) << i;
                if (r.has_triangle()) {
                    EXPECT_EQ(g.dataset_pack_id(static_cast<int>(d)), r.triangle().pack_id());
                }
            } else {
                EXPECT_EQ(g.pack_id(), served_->pack_id);
            }
        }
        EXPECT_GT(statuses[v1::LOCATE_STATUS_OK], 300);
        EXPECT_GT(statuses[v1::LOCATE_STATUS_OUTSIDE], 50);
        EXPECT_GT(statuses[v1::LOCATE_STATUS_INVALID_POSITION], 5);
    }
}

}  // namespace
}  // namespace terrain::server
