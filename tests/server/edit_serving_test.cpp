// Live edits through a real server: EditTerrain on a pack of the bundled raster, answered by a
// stream as the oracle answers on the locally edited terrain, from the first response after the
// edit's answer, naming its version; only the sessions on changed triangles located afresh;
// salted hints refused after an edit of their triangle; the edit log replayed by a new server,
// its torn tail cut off and its damage refused; retries by edit id applied once; the errors.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "catalogue.h"
#include "client_accounts.h"
#include "edit_log.h"
#include "edit_test_support.h"
#include "follow_stream.h"
#include "server.h"
#include "server_test_support.h"
#include "terrain/core_locators.h"
#include "terrain/edit.h"
#include "terrain/pack.h"
#include "terrain/prepare.h"
#include "terrain_edits.h"

namespace terrain::server {
namespace {

namespace fs = std::filesystem;
using testkit::CoreEdit;
using testkit::Edit;
using testkit::PackOfBundled;
using testkit::Raise;
using testkit::Serve;

// A pack of the bundled raster in a folder of the test's own, and where its middle is.
class EditServingTest : public ::testing::Test {
  protected:
    EditServingTest()
        : folder_("edits"),
          pack(folder_.path + "/bundled"),
          base(PackOfBundled(pack)),
          b(base.terrain.bounds()),
          edge(base.terrain.mean_edge_length()),
          centre{(b.min_x + b.max_x) / 2, (b.min_y + b.max_y) / 2} {}

    testkit::TempFolder folder_;
    const std::string pack;
    const PreparedTerrain base;
    const Bounds b;
    const double edge;
    const Vec2 centre;
};

TEST_F(EditServingTest, AStreamSeesAnEditFromItsNextAnswerAndANewServerReplaysIt) {
    const v1::EditTerrainRequest raise = Raise(centre, 5 * edge, 30, "crater-1");
    const EditedTerrain want = ApplyEdit(base.terrain, CoreEdit(raise));
    const auto oracle = MakeCoreLocator("brute", want.terrain);

    auto running = Serve(pack);
    auto stub = testkit::StubFor(running->port);
    grpc::ClientContext context;
    auto stream = stub->Follow(&context);
    // 40 entities: half near the edit, half far from it, each standing still.
    std::vector<Vec2> at;
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> near(-6 * edge, 6 * edge);
    for (int e = 0; e < 20; ++e) at.push_back({centre.x + near(rng), centre.y + near(rng)});
    for (int e = 0; e < 20; ++e) at.push_back({b.min_x + (e + 1) * 2 * edge, b.min_y + 4 * edge});
    auto send = [&](uint64_t sequence) {
        v1::FollowRequest request;
        for (size_t e = 0; e < at.size(); ++e) {
            *request.add_updates() = testkit::Update(e, sequence, at[e].x, at[e].y);
        }
        EXPECT_TRUE(stream->Write(request));
        v1::FollowResponse response;
        EXPECT_TRUE(stream->Read(&response));
        return response;
    };
    const v1::FollowResponse before = send(1);
    EXPECT_EQ(before.terrain_version(), 0U);
    (void)send(2);  // every entity has a session on its triangle

    v1::EditTerrainResponse edited;
    const grpc::Status status = Edit(running->port, raise, edited);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(edited.terrain_version(), 1U);
    EXPECT_EQ(edited.triangles(), want.touched.size());
    EXPECT_FALSE(edited.repeated_edit());

    const v1::FollowResponse after = send(3);
    EXPECT_EQ(after.terrain_version(), 1U);
    size_t raised = 0;
    for (size_t e = 0; e < at.size(); ++e) {
        const v1::EntityResult& r = after.results(static_cast<int>(e));
        const LocateResult truth = oracle->Locate(at[e]);
        ASSERT_EQ(r.status(), v1::LOCATE_STATUS_OK);
        ASSERT_EQ(r.height(), truth.height) << "entity " << e;
        EXPECT_EQ(r.triangle().terrain_version(), 1U);
        const bool changed =
            std::binary_search(want.touched.begin(), want.touched.end(), truth.triangle);
        // Sessions on changed triangles are located afresh; the others answer from their own.
        if (!changed) {
            EXPECT_EQ(r.tests(), 1U) << "entity " << e << " lost its session";
        }
        if (r.height() > before.results(static_cast<int>(e)).height() + 1) ++raised;
    }
    EXPECT_GE(raised, 10U);
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());

    // The same edit again (a retry after a lost answer): applied once.
    v1::EditTerrainResponse again;
    ASSERT_TRUE(Edit(running->port, raise, again).ok());
    EXPECT_TRUE(again.repeated_edit());
    EXPECT_EQ(again.terrain_version(), 1U);

    // A new server on the same pack replays the log: version 1, the same ground.
    running->server->Shutdown();
    running.reset();
    auto restarted = Serve(pack);
    v1::QueryHeightsRequest query;
    for (const Vec2 p : at) {
        v1::Point2& q = *query.add_points();
        q.set_x(p.x);
        q.set_y(p.y);
    }
    v1::QueryHeightsResponse heights;
    grpc::ClientContext query_context;
    ASSERT_TRUE(
        testkit::StubFor(restarted->port)->QueryHeights(&query_context, query, &heights).ok());
    EXPECT_EQ(heights.terrain_version(), 1U);
    for (size_t e = 0; e < at.size(); ++e) {
        EXPECT_EQ(heights.results(static_cast<int>(e)).height(), oracle->Locate(at[e]).height);
    }
    ASSERT_TRUE(Edit(restarted->port, raise, again).ok());
    EXPECT_TRUE(again.repeated_edit()) << "the replayed log keeps the edit ids";
}

TEST_F(EditServingTest, AHintFromBeforeAnEditOfItsTriangleIsRefusedAndOthersAreKept) {
    const Vec2 far{b.min_x + 5 * edge, b.min_y + 5 * edge};
    auto running = Serve(pack);
    auto stub = testkit::StubFor(running->port);
    // Hints of version 0, from a first stream.
    std::vector<v1::TriangleRef> hints;
    {
        grpc::ClientContext context;
        auto stream = stub->Follow(&context);
        v1::FollowRequest request;
        *request.add_updates() = testkit::Update(1, 1, centre.x, centre.y);
        *request.add_updates() = testkit::Update(2, 1, far.x, far.y);
        ASSERT_TRUE(stream->Write(request));
        v1::FollowResponse response;
        ASSERT_TRUE(stream->Read(&response));
        for (const v1::EntityResult& r : response.results()) hints.push_back(r.triangle());
        stream->WritesDone();
        ASSERT_TRUE(stream->Finish().ok());
    }
    v1::EditTerrainResponse edited;
    ASSERT_TRUE(Edit(running->port, Raise(centre, 3 * edge, 10), edited).ok());
    // A new stream resumes with the hints: the edited one is refused (located afresh), the
    // other is used (one test).
    ServerConfig config;
    Metrics metrics;
    ClientAccounts accounts(config, metrics, FollowStream::kSessionBytes);
    FollowStream stream(running->service->catalogue(), config, accounts.Get("resumed"));
    v1::FollowRequest request;
    *request.add_updates() = testkit::Update(1, 2, centre.x, centre.y);
    *request.mutable_updates(0)->mutable_hint() = hints[0];
    *request.add_updates() = testkit::Update(2, 2, far.x, far.y);
    *request.mutable_updates(1)->mutable_hint() = hints[1];
    v1::FollowResponse response;
    MessageCounts counts;
    std::optional<Refusal> refusal;
    ASSERT_TRUE(stream.Process(request, response, 0, counts, refusal).ok());
    EXPECT_EQ(stream.totals().stale_hints, 1U);
    const EditedTerrain want = ApplyEdit(base.terrain, CoreEdit(Raise(centre, 3 * edge, 10)));
    EXPECT_EQ(response.results(0).height(),
              MakeCoreLocator("brute", want.terrain)->Locate(centre).height);
    EXPECT_EQ(response.results(1).tests(), 1U) << "a good hint was refused";
    // A hint naming a version this server has not reached (another replica's) is refused too.
    FollowStream ahead(running->service->catalogue(), config, accounts.Get("ahead"));
    request.mutable_updates(1)->mutable_hint()->set_terrain_version(7);
    ASSERT_TRUE(ahead.Process(request, response, 0, counts, refusal).ok());
    EXPECT_EQ(ahead.totals().stale_hints, 2U);
}

TEST_F(EditServingTest, AnEditRelocatesOnlyTheBodyContactsOnTrianglesItChanged) {
    auto running = Serve(pack);
    auto stub = testkit::StubFor(running->port);
    grpc::ClientContext context;
    auto stream = stub->Follow(&context);
    // Two cars on four wheels standing still: one over the edit, one far from it.
    v1::Footprint car;
    for (const auto& [x, y] : {std::pair{2.0, 1.0}, {-2.0, 1.0}, {-2.0, -1.0}, {2.0, -1.0}}) {
        v1::Point2& wheel = *car.add_contacts();
        wheel.set_x(x);
        wheel.set_y(y);
    }
    const Vec2 far{b.min_x + 12 * edge, b.min_y + 12 * edge};
    auto send = [&](uint64_t sequence) {
        v1::FollowRequest request;
        *request.add_updates() = testkit::Update(1, sequence, centre.x, centre.y);
        *request.add_updates() = testkit::Update(2, sequence, far.x, far.y);
        if (sequence == 1) {
            for (v1::EntityUpdate& u : *request.mutable_updates()) *u.mutable_footprint() = car;
        }
        EXPECT_TRUE(stream->Write(request));
        v1::FollowResponse response;
        EXPECT_TRUE(stream->Read(&response));
        return response;
    };
    (void)send(1);
    (void)send(2);  // every wheel on its triangle
    const v1::EditTerrainRequest raise = Raise(centre, 5 * edge, 30);
    v1::EditTerrainResponse edited;
    ASSERT_TRUE(Edit(running->port, raise, edited).ok());
    const EditedTerrain want = ApplyEdit(base.terrain, CoreEdit(raise));
    const auto oracle = MakeCoreLocator("brute", want.terrain);
    const v1::FollowResponse after = send(3);
    EXPECT_EQ(after.terrain_version(), 1U);
    ASSERT_EQ(after.results_size(), 2);
    for (int e = 0; e < 2; ++e) {
        const v1::BodyResult& body = after.results(e).body();
        ASSERT_EQ(body.contacts_size(), 4);
        const Vec2 origin = e == 0 ? centre : far;
        for (int c = 0; c < 4; ++c) {
            const v1::ContactGround& wheel = body.contacts(c);
            // Heading 0: the body's x is the terrain's.
            const Vec2 at{origin.x + car.contacts(c).x(), origin.y + car.contacts(c).y()};
            EXPECT_EQ(wheel.height(), oracle->Locate(at).height) << "car " << e << " wheel " << c;
            // The far car's wheels keep their sessions: one test each, as before the edit.
            if (e == 1) {
                EXPECT_EQ(wheel.tests(), 1U);
            }
        }
    }
    EXPECT_GT(after.results(0).body().pose().height(), 0);
}

TEST_F(EditServingTest, ALogsTornTailIsCutOffAndDamageBeforeItIsRefused) {
    {
        auto running = Serve(pack);
        v1::EditTerrainResponse r;
        ASSERT_TRUE(Edit(running->port, Raise(centre, 100, 5), r).ok());
        ASSERT_TRUE(Edit(running->port, Raise(centre, 100, 5), r).ok());
        EXPECT_EQ(r.terrain_version(), 2U);
    }
    const std::string log = pack + "/edits.log";
    const auto whole = fs::file_size(log);
    {
        std::ofstream out(log, std::ios::binary | std::ios::app);
        out << std::string("\x30\x00\x00\x00\x01\x02", 6);  // a record cut short by a crash
    }
    {
        auto running = Serve(pack);
        v1::GetTerrainInfoResponse info;
        grpc::ClientContext context;
        ASSERT_TRUE(testkit::StubFor(running->port)->GetTerrainInfo(&context, {}, &info).ok());
        EXPECT_EQ(info.terrain_version(), 2U);
        EXPECT_EQ(fs::file_size(log), whole) << "the torn record is cut off";
        v1::EditTerrainResponse r;
        ASSERT_TRUE(Edit(running->port, Raise(centre, 100, 5), r).ok());
        EXPECT_EQ(r.terrain_version(), 3U);
    }
    // A byte of the first record flipped: the records after it cannot be trusted either.
    {
        std::fstream io(log, std::ios::binary | std::ios::in | std::ios::out);
        io.seekp(30);
        io.put('\x7f');
    }
    ServerConfig config;
    config.packs = {pack};
    try {
        (void)LoadCatalogue(config);
        ADD_FAILURE() << "a damaged log was replayed";
    } catch (const std::exception& error) {
        EXPECT_NE(std::string(error.what()).find("damaged at byte 16"), std::string::npos)
            << error.what();
    }
}

TEST(EditRefusalTest, EditsThatCannotBeMadeAreRefusedSayingWhy) {
    // The bundled default terrain prepared at start: no pack, so no log.
    ServerConfig config;
    config.listen_address = "127.0.0.1:0";
    auto running = BuildServer(config, LoadCatalogue(config));
    v1::EditTerrainResponse r;
    grpc::Status status = Edit(running->port, Raise({0, 0}, 10, 1), r);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
    EXPECT_NE(status.error_message().find("--edits-dir"), std::string::npos);
    v1::EditTerrainRequest bad = Raise({0, 0}, 10, -1);
    status = Edit(running->port, bad, r);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(status.error_message().find(">= 0"), std::string::npos) << status.error_message();
    bad = Raise({0, 0}, 10, 1);
    bad.set_operation(v1::EditTerrainRequest::OPERATION_UNSPECIFIED);
    EXPECT_EQ(Edit(running->port, bad, r).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    bad = Raise({0, 0}, 10, 1);
    bad.set_dataset("mars");
    EXPECT_EQ(Edit(running->port, bad, r).error_code(), grpc::StatusCode::NOT_FOUND);
    // With --edits-dir the same terrain takes edits, logged there.
    const testkit::TempFolder folder("edits");
    config.edits_dir = folder.path;
    auto with_log = BuildServer(config, LoadCatalogue(config));
    const Bounds b = with_log->service->catalogue().Get()->Find("")->terrain.bounds();
    status =
        Edit(with_log->port, Raise({(b.min_x + b.max_x) / 2, (b.min_y + b.max_y) / 2}, 100, 1), r);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_TRUE(fs::exists(folder.path + "/default.edits"));
}

}  // namespace
}  // namespace terrain::server
