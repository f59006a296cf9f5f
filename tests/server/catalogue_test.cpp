// Many datasets in one server and live reloads: names and the default, GetTerrainInfo's list,
// OpenTopoData-style fallback across datasets (each point by the first with ground), a Follow
// stream's dataset, hints of another dataset refused, and a reload under load (every answer
// checked against the pack it names, none lost), SIGHUP and TerrainAdmin.Reload alike.
#include "catalogue.h"

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "follow_stream.h"
#include "gdal_grid.h"
#include "handlers.h"
#include "server.h"
#include "server_test_support.h"
#include "terrain/height_grid.h"
#include "terrain/locators.h"
#include "terrain/mesh_builder.h"
#include "terrain/pack.h"
#include "terrain/prepare.h"
#include "terrain/v1/terrain.grpc.pb.h"

namespace terrain::server {
namespace {

namespace fs = std::filesystem;

// A folder of the test's own.
struct TempFolder : testkit::TempFolder {
    explicit TempFolder(const std::string& name = "") : testkit::TempFolder("catalogue", name) {}
};

// A pack of a real DEM, its heights raised by `raise` metres (so that two builds differ).
PackInfo BuildPack(const std::string& dem, const std::string& dir, float raise = 0) {
    PrepareOptions options;
    options.input = testing::SharedTerrain(dem);
    PreparedTerrain prepared = PrepareTerrain(options);
    if (raise == 0) return WritePack(dir, prepared.terrain, prepared.metadata);
    HeightGrid grid = testing::ReadWithGdal(options.input);
    for (float& h : grid.heights) h += raise;
    BuildResult built = BuildMesh(TriangulateGrid(grid), {.reorder = true, .shard_size = 1e9});
    EXPECT_TRUE(built.ok()) << built.message;
    return WritePack(dir, Terrain::Make(std::move(built.mesh)), prepared.metadata);
}

v1::Point2 Point(double x, double y) {
    v1::Point2 p;
    p.set_x(x);
    p.set_y(y);
    return p;
}

TEST(CatalogueTest, DatasetsAreNamedByTheirFlagOrFolder) {
    TempFolder temp;
    fs::create_directories(temp.path + "/cat/srtm");
    fs::create_directories(temp.path + "/cat/not-a-pack");  // no manifest: skipped
    std::ofstream(temp.path + "/cat/srtm/" + kPackManifestFile) << "x";
    ServerConfig config;
    config.packs = {"vermont=" + temp.path + "/a", temp.path + "/texas/"};
    config.catalogue_dir = temp.path + "/cat";
    const std::vector<DatasetSource> sources = DatasetSources(config);
    ASSERT_EQ(sources.size(), 3u);
    EXPECT_EQ(sources[0].name, "vermont");
    EXPECT_EQ(sources[1].name, "texas");
    EXPECT_EQ(sources[2].name, "srtm");
    EXPECT_EQ(sources[2].pack_path, temp.path + "/cat/srtm");

    config.packs = {"a=" + temp.path + "/x", "a=" + temp.path + "/y"};
    config.catalogue_dir.clear();
    EXPECT_THROW((void)DatasetSources(config), std::runtime_error);
    config.packs = {temp.path + "/bad name"};
    EXPECT_THROW((void)DatasetSources(config), std::runtime_error);
    EXPECT_TRUE(IsValidDatasetName("srtm90m.v4-1_x"));
    EXPECT_FALSE(IsValidDatasetName(".hidden"));
    EXPECT_FALSE(IsValidDatasetName(std::string(65, 'a')));
    EXPECT_FALSE(IsValidDatasetName("a/b"));

    config.packs.clear();
    const std::vector<DatasetSource> bundled = DatasetSources(config);
    ASSERT_EQ(bundled.size(), 1u);
    EXPECT_EQ(bundled[0].name, "default");
}

class TwoDatasets : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        folder_ = new TempFolder("two_datasets");
        BuildPack("dem/whiteboxR_DEM.tif", folder_->path + "/vermont");  // EPSG:26918
        BuildPack("dem/pysheds_dem.tif", folder_->path + "/texas");      // EPSG:4326
        config_.packs = {folder_->path + "/vermont", folder_->path + "/texas"};
        catalogue_ = LoadCatalogue(config_);
    }
    static void TearDownTestSuite() {
        catalogue_.reset();
        delete folder_;
    }
    static TempFolder* folder_;
    static ServerConfig config_;
    static std::shared_ptr<const Catalogue> catalogue_;
};
TempFolder* TwoDatasets::folder_ = nullptr;
ServerConfig TwoDatasets::config_;
std::shared_ptr<const Catalogue> TwoDatasets::catalogue_;

TEST_F(TwoDatasets, GetTerrainInfoListsThemAndDescribesTheOneAsked) {
    v1::GetTerrainInfoRequest request;
    v1::GetTerrainInfoResponse info;
    ASSERT_TRUE(AnswerGetTerrainInfo(*catalogue_, config_, request, info).ok());
    EXPECT_EQ(info.dataset(), "vermont");  // the first --pack is the default
    EXPECT_EQ(info.epsg(), 26918);
    ASSERT_EQ(info.datasets_size(), 2);
    EXPECT_EQ(info.datasets(0).name(), "texas");
    EXPECT_FALSE(info.datasets(0).is_default());
    EXPECT_TRUE(info.datasets(0).geographic());
    EXPECT_TRUE(info.datasets(1).is_default());
    EXPECT_EQ(info.catalogue_generation(), 1u);

    request.set_dataset("texas");
    ASSERT_TRUE(AnswerGetTerrainInfo(*catalogue_, config_, request, info).ok());
    EXPECT_EQ(info.epsg(), 4326);
    request.set_dataset("mars");
    const grpc::Status missing = AnswerGetTerrainInfo(*catalogue_, config_, request, info);
    EXPECT_EQ(missing.error_code(), grpc::StatusCode::NOT_FOUND);
    EXPECT_NE(missing.error_message().find("no dataset 'mars' (datasets: texas, vermont "
                                           "(default))"),
              std::string::npos)
        << missing.error_message();
}

TEST_F(TwoDatasets, AQueryFallsBackToTheFirstDatasetWithGroundAtEachPoint) {
    const HeightGrid vermont =
        testing::ReadWithGdal(testing::SharedTerrain("dem/whiteboxR_DEM.tif"));
    const HeightGrid texas = testing::ReadWithGdal(testing::SharedTerrain("dem/pysheds_dem.tif"));
    // Vermont's sample (10, 20), Texas's sample (30, 40), and the Atlantic.
    const Vec2 v = testing::GdalTransform(
        "EPSG:26918", "EPSG:4326")({vermont.x0 + 10 * vermont.dx, vermont.y0 + 20 * vermont.dy});
    const double vx = v.x, vy = v.y;
    v1::QueryHeightsRequest request;
    request.mutable_frame()->set_crs("EPSG:4326");
    *request.add_points() = Point(vx, vy);
    *request.add_points() = Point(texas.x0 + 30 * texas.dx, texas.y0 + 40 * texas.dy);
    *request.add_points() = Point(-40, 30);
    request.add_datasets("texas");
    request.add_datasets("vermont");
    v1::QueryHeightsResponse response;
    const grpc::Status status = AnswerQueryHeights(*catalogue_, config_, request, response);
    ASSERT_TRUE(status.ok()) << status.error_message();
    ASSERT_EQ(response.results_size(), 3);
    EXPECT_EQ(response.results(0).status(), v1::LOCATE_STATUS_OK);
    EXPECT_EQ(response.results(0).dataset(), "vermont");
    EXPECT_NEAR(response.results(0).height(), vermont.at(10, 20), 1e-4);
    EXPECT_EQ(response.results(1).dataset(), "texas");
    EXPECT_NEAR(response.results(1).height(), texas.at(30, 40), 1e-4);
    // Neither has ground there: the first dataset's answer.
    EXPECT_EQ(response.results(2).status(), v1::LOCATE_STATUS_OUTSIDE);
    EXPECT_EQ(response.results(2).dataset(), "texas");

    request.add_datasets("mars");
    EXPECT_EQ(AnswerQueryHeights(*catalogue_, config_, request, response).error_code(),
              grpc::StatusCode::NOT_FOUND);
    request.clear_datasets();
    for (int i = 0; i <= kMaxQueryDatasets; ++i) request.add_datasets("texas");
    EXPECT_EQ(AnswerQueryHeights(*catalogue_, config_, request, response).error_code(),
              grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(TwoDatasets, AStreamKeepsItsDatasetAndRefusesHintsOfAnother) {
    const LiveCatalogue live(catalogue_);
    Metrics metrics;
    ClientAccounts accounts(config_, metrics, FollowStream::kSessionBytes);
    FollowStream stream(live, config_, accounts.Get("test"));
    const std::shared_ptr<const ServedTerrain> texas = catalogue_->Find("texas");
    const Bounds box = texas->terrain.mesh.bounds();
    const double x = (box.min_x + box.max_x) / 2, y = (box.min_y + box.max_y) / 2;
    MessageCounts counts;
    std::optional<Refusal> refusal;
    v1::FollowRequest first;
    first.set_dataset("texas");
    *first.add_updates() = testkit::Update(1, 1, x, y);
    v1::FollowResponse response;
    ASSERT_TRUE(stream.Process(first, response, 0, counts, refusal).ok());
    ASSERT_EQ(response.results(0).status(), v1::LOCATE_STATUS_OK);
    EXPECT_EQ(response.results(0).triangle().pack_id(), texas->pack_id);

    // A hint naming Vermont's pack is not Texas's: located afresh, not seeded.
    const std::shared_ptr<const ServedTerrain> vermont = catalogue_->Find("vermont");
    v1::FollowRequest hinted;
    v1::EntityUpdate& u = *hinted.add_updates();
    u = testkit::Update(2, 1, x, y);
    u.mutable_hint()->set_pack_id(vermont->pack_id);
    u.mutable_hint()->set_triangle(response.results(0).triangle().triangle());
    ASSERT_TRUE(stream.Process(hinted, response, 0, counts, refusal).ok());
    EXPECT_EQ(response.results(0).triangle().pack_id(), texas->pack_id);

    v1::FollowRequest other;
    other.set_dataset("vermont");
    other.add_updates()->set_entity_id(3);
    const grpc::Status refused = stream.Process(other, response, 0, counts, refusal);
    EXPECT_EQ(refused.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(refused.error_message().find("this stream's dataset is 'texas'"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Reloads.

struct Oracles {
    std::map<uint64_t, std::shared_ptr<const ServedTerrain>> by_pack;
    std::map<uint64_t, std::unique_ptr<Locator>> brute;
    void Add(const std::shared_ptr<const ServedTerrain>& served) {
        by_pack[served->pack_id] = served;
        brute[served->pack_id] = MakeLocator("brute", served->terrain);
    }
};

v1::ReloadResponse Reload(int port, grpc::Status& status) {
    auto admin = v1::TerrainAdmin::NewStub(testkit::ChannelTo(port));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    v1::ReloadResponse response;
    status = admin->Reload(&context, {}, &response);
    return response;
}

TEST(ReloadTest, AReloadUnderLoadSwapsTheRebuiltPackAndLosesNoAnswer) {
    TempFolder temp;
    const std::string catalogue_dir = temp.path + "/packs";
    const PackInfo old_pack = BuildPack("dem/whiteboxR_DEM.tif", catalogue_dir + "/vermont");
    ServerConfig config;
    config.catalogue_dir = catalogue_dir;
    config.listen_address = "127.0.0.1:0";
    const std::shared_ptr<const Catalogue> start = LoadCatalogue(config);
    Oracles oracles;
    oracles.Add(start->Find("vermont"));
    std::unique_ptr<RunningServer> running = BuildServer(config, start);
    const int port = running->port;

    // One stream, 64 entities walking the terrain, until told to stop; every answer checked.
    const Bounds box = start->Find("vermont")->terrain.mesh.bounds();
    std::atomic<bool> stop{false};
    std::atomic<uint64_t> sent{0}, answered{0}, wrong{0};
    std::map<uint64_t, uint64_t> by_pack;
    grpc::Status stream_status;
    std::thread client([&] {
        auto stub = testkit::StubFor(port);
        grpc::ClientContext context;
        auto stream = stub->Follow(&context);
        uint64_t sequence = 0;
        std::mt19937 rng(7);
        std::uniform_real_distribution<double> fx(box.min_x, box.max_x), fy(box.min_y, box.max_y);
        while (!stop.load()) {
            v1::FollowRequest request;
            for (uint64_t e = 0; e < 64; ++e) {
                *request.add_updates() = testkit::Update(e, ++sequence, fx(rng), fy(rng));
            }
            if (!stream->Write(request)) break;
            sent += 64;
            v1::FollowResponse response;
            if (!stream->Read(&response)) break;
            for (int i = 0; i < response.results_size(); ++i) {
                const v1::EntityResult& r = response.results(i);
                ++answered;
                if (r.sequence() != request.updates(i).sequence()) ++wrong;
                if (r.status() != v1::LOCATE_STATUS_OK) continue;
                ++by_pack[r.triangle().pack_id()];
                const auto oracle = oracles.brute.find(r.triangle().pack_id());
                if (oracle == oracles.brute.end()) {
                    ++wrong;
                    continue;
                }
                Session fresh;
                const LocateResult expected =
                    oracle->second->Follow(fresh, {request.updates(i).x(), request.updates(i).y()});
                if (std::abs(expected.height - r.height()) > 1e-6) ++wrong;
            }
        }
        stream->WritesDone();
        stream_status = stream->Finish();
    });
    ASSERT_TRUE(
        testkit::Eventually([&] { return answered.load() > 2000; }, std::chrono::seconds(20)));

    // Rebuilt in place (each file renamed over the old one, the manifest last), 100 m higher.
    const PackInfo new_pack = BuildPack("dem/whiteboxR_DEM.tif", catalogue_dir + "/vermont", 100);
    ASSERT_NE(new_pack.pack_id, old_pack.pack_id);
    // A second dataset appears in the catalogue folder.
    BuildPack("dem/pysheds_dem.tif", catalogue_dir + "/texas");
    {
        // The oracle for the new pack before the swap, so no answer goes unchecked.
        OpenedPack opened = OpenPack(catalogue_dir + "/vermont");
        auto served = MakeServedTerrain(std::move(opened.terrain), "nas");
        served->pack_id = opened.info.pack_id;
        oracles.Add(std::move(served));
    }
    grpc::Status status;
    const v1::ReloadResponse reloaded = Reload(port, status);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(reloaded.generation(), 2u);
    ASSERT_EQ(reloaded.added_size(), 1);
    EXPECT_EQ(reloaded.added(0), "texas");
    ASSERT_EQ(reloaded.replaced_size(), 1);
    EXPECT_EQ(reloaded.replaced(0), "vermont");
    const uint64_t at_reload = answered.load();
    ASSERT_TRUE(testkit::Eventually([&] { return answered.load() > at_reload + 2000; },
                                    std::chrono::seconds(20)));

    // A reload that changes nothing keeps every pack and the generation.
    const v1::ReloadResponse again = Reload(port, status);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(again.generation(), 2u);
    EXPECT_EQ(again.unchanged_size(), 2);

    // A corrupt manifest fails the reload and changes nothing.
    std::ofstream(catalogue_dir + "/texas/" + kPackManifestFile, std::ios::trunc) << "garbage";
    (void)Reload(port, status);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
    EXPECT_NE(status.error_message().find("dataset texas"), std::string::npos)
        << status.error_message();
    {
        grpc::ClientContext context;
        v1::GetTerrainInfoRequest request;
        request.set_dataset("texas");  // still served from the pack loaded before
        v1::GetTerrainInfoResponse info;
        ASSERT_TRUE(testkit::StubFor(port)->GetTerrainInfo(&context, request, &info).ok());
        EXPECT_EQ(info.catalogue_generation(), 2u);
        EXPECT_EQ(info.datasets_size(), 2);
    }

    stop.store(true);
    client.join();
    EXPECT_TRUE(stream_status.ok()) << stream_status.error_message();
    EXPECT_EQ(sent.load(), answered.load());
    EXPECT_EQ(wrong.load(), 0u);
    EXPECT_GT(by_pack[old_pack.pack_id], 0u);
    EXPECT_GT(by_pack[new_pack.pack_id], 0u);
    std::printf(
        "reload under load: %llu sent, %llu answered, %llu wrong; %llu on the old pack, "
        "%llu on the new\n",
        static_cast<unsigned long long>(sent.load()),
        static_cast<unsigned long long>(answered.load()),
        static_cast<unsigned long long>(wrong.load()),
        static_cast<unsigned long long>(by_pack[old_pack.pack_id]),
        static_cast<unsigned long long>(by_pack[new_pack.pack_id]));
}

TEST(ReloadTest, AStreamOnARemovedDatasetEndsWithNotFound) {
    TempFolder temp;
    const std::string catalogue_dir = temp.path + "/packs";
    BuildPack("dem/pysheds_dem.tif", catalogue_dir + "/texas");
    BuildPack("dem/whiteboxR_DEM.tif", catalogue_dir + "/vermont");
    ServerConfig config;
    config.catalogue_dir = catalogue_dir;
    config.default_dataset = "vermont";
    config.listen_address = "127.0.0.1:0";
    std::unique_ptr<RunningServer> running = BuildServer(config, LoadCatalogue(config));
    auto stub = testkit::StubFor(running->port);
    grpc::ClientContext context;
    auto stream = stub->Follow(&context);
    const Bounds box = running->service->catalogue().Get()->Find("texas")->terrain.mesh.bounds();
    v1::FollowRequest request;
    request.set_dataset("texas");
    *request.add_updates() = testkit::Update(1, 1, box.min_x + 0.01, box.min_y + 0.01);
    v1::FollowResponse response;
    ASSERT_TRUE(stream->Write(request));
    ASSERT_TRUE(stream->Read(&response));
    EXPECT_EQ(response.results(0).status(), v1::LOCATE_STATUS_OK);

    fs::remove_all(catalogue_dir + "/texas");
    grpc::Status status;
    const v1::ReloadResponse reloaded = Reload(running->port, status);
    ASSERT_TRUE(status.ok()) << status.error_message();
    ASSERT_EQ(reloaded.removed_size(), 1);
    EXPECT_EQ(reloaded.removed(0), "texas");

    request.clear_dataset();
    EXPECT_TRUE(stream->Write(request));
    EXPECT_FALSE(stream->Read(&response));
    const grpc::Status ended = stream->Finish();
    EXPECT_EQ(ended.error_code(), grpc::StatusCode::NOT_FOUND);
    EXPECT_NE(ended.error_message().find("no dataset 'texas'"), std::string::npos)
        << ended.error_message();
}

TEST(ReloadTest, WithoutTokensOnlyThisMachineMayReload) {
    EXPECT_TRUE(IsLocalPeer("ipv4:127.0.0.1:5000"));
    EXPECT_TRUE(IsLocalPeer("ipv6:[::1]:5000"));
    EXPECT_TRUE(IsLocalPeer("unix:/run/tf.sock"));
    EXPECT_FALSE(IsLocalPeer("ipv4:10.0.0.2:5000"));
    EXPECT_FALSE(IsLocalPeer("ipv6:[2001:db8::1]:5000"));

    // With tokens: the admin scope is needed.
    const std::string tokens = testkit::TempFile(
        "tokens", "reader 0123456789abcdef0123 query,follow\nops fedcba9876543210fedc admin\n");
    ServerConfig config;
    config.tokens_file = tokens;
    std::unique_ptr<RunningServer> running = testkit::Start(config);
    auto call = [&](const std::string& token) {
        auto admin = v1::TerrainAdmin::NewStub(testkit::ChannelTo(running->port));
        grpc::ClientContext context;
        context.AddMetadata("authorization", "Bearer " + token);
        v1::ReloadResponse response;
        return admin->Reload(&context, {}, &response);
    };
    EXPECT_EQ(call("0123456789abcdef0123").error_code(), grpc::StatusCode::PERMISSION_DENIED);
    EXPECT_EQ(call("nonsense-token-000000").error_code(), grpc::StatusCode::UNAUTHENTICATED);
    // The admin token reloads (the bundled default terrain: this server's config names no pack).
    const grpc::Status ok = call("fedcba9876543210fedc");
    EXPECT_TRUE(ok.ok()) << ok.error_message();
}

}  // namespace
}  // namespace terrain::server
