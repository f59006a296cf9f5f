// A raster served from a grid-layout pack (its samples alone, nas-grid) against the same raster
// from a mesh-layout pack (nas): over the wire, every status, height, normal and slope equal bit
// for bit, on a real SRTM tile with voids; hints resume on the grid's triangle ids; the pack
// holds about 2 bytes a triangle. Triangle ids differ between layouts by design.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>
#include <memory>
#include <random>
#include <string>

#include "catalogue.h"
#include "gdal_grid.h"
#include "served_terrain.h"
#include "server.h"
#include "server_test_support.h"
#include "terrain/grid_surface.h"
#include "terrain/pack.h"
#include "terrain/prepare.h"

namespace terrain::server {
namespace {

// Bit for bit, NaN equal to NaN (a void's height).
bool Same(double a, double b) { return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b); }

struct LayoutServer {
    std::shared_ptr<const ServedTerrain> served;
    std::unique_ptr<RunningServer> running;
    std::unique_ptr<v1::TerrainService::Stub> stub;
};

class GridLayoutServing : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        // N22W160 (Kauai, SRTM3): 4,279 void samples, so voids, NODATA and the cells beside them.
        const std::string input = testing::SharedTerrain("dem/N22W160.hgt");
        folder_ = new std::string(std::filesystem::temp_directory_path() /
                                  ("grid-serving-" + std::to_string(::getpid())));
        grid_ = new LayoutServer(Serve(input, PackLayout::kGrid, *folder_ + "/grid"));
        mesh_ = new LayoutServer(Serve(input, PackLayout::kMesh, *folder_ + "/mesh"));
    }
    static void TearDownTestSuite() {
        delete grid_;
        delete mesh_;
        std::filesystem::remove_all(*folder_);
        delete folder_;
    }

    static LayoutServer Serve(const std::string& input, PackLayout layout, const std::string& dir) {
        PrepareOptions options;
        options.input = input;
        options.layout = layout;
        PreparedTerrain prepared = PrepareTerrain(options);
        (void)WritePack(dir, prepared.terrain, prepared.metadata);
        LayoutServer s;
        s.served = LoadServedTerrain(DatasetSource{"default", dir, ""}, "nas");
        ServerConfig config;
        config.listen_address = "127.0.0.1:0";
        s.running = BuildServer(config, s.served);
        s.stub = testkit::StubFor(s.running->port);
        return s;
    }

    // Positions over the tile: mostly on it, some beyond, some in the voids' rows.
    static std::vector<Vec2> RandomPoints(size_t count, uint32_t seed) {
        const Bounds b = mesh_->served->terrain.bounds();
        std::mt19937_64 rng(seed);
        std::uniform_real_distribution<double> ux(b.min_x - 0.01, b.max_x + 0.01);
        std::uniform_real_distribution<double> uy(b.min_y - 0.01, b.max_y + 0.01);
        std::vector<Vec2> points(count);
        for (Vec2& p : points) p = {ux(rng), uy(rng)};
        return points;
    }

    template <typename Result>
    static void ExpectSameGround(const Result& grid, const Result& mesh, const std::string& where) {
        ASSERT_EQ(grid.status(), mesh.status()) << where;
        EXPECT_TRUE(Same(grid.height(), mesh.height()))
            << where << ": " << grid.height() << " against " << mesh.height();
        EXPECT_TRUE(Same(grid.slope_degrees(), mesh.slope_degrees())) << where;
        EXPECT_EQ(grid.has_triangle(), mesh.has_triangle()) << where;
        EXPECT_TRUE(Same(grid.normal().x(), mesh.normal().x()) &&
                    Same(grid.normal().y(), mesh.normal().y()) &&
                    Same(grid.normal().z(), mesh.normal().z()))
            << where;
    }

    static inline std::string* folder_ = nullptr;
    static inline LayoutServer* grid_ = nullptr;
    static inline LayoutServer* mesh_ = nullptr;
};

TEST_F(GridLayoutServing, PackHoldsTheSamplesAloneAndDescribesItself) {
    const Terrain& grid = grid_->served->terrain;
    ASSERT_TRUE(grid.grid_only());
    EXPECT_LT(grid.BytesPerTriangle(), 2.1);  // 4 bytes a sample, two triangles a cell
    EXPECT_GT(mesh_->served->terrain.BytesPerTriangle(), 25.0);
    grpc::ClientContext gc, mc;
    v1::GetTerrainInfoResponse g, m;
    ASSERT_TRUE(grid_->stub->GetTerrainInfo(&gc, {}, &g).ok());
    ASSERT_TRUE(mesh_->stub->GetTerrainInfo(&mc, {}, &m).ok());
    EXPECT_EQ(g.layout(), "grid");
    EXPECT_EQ(m.layout(), "mesh");
    EXPECT_EQ(g.locator(), "nas-grid");
    EXPECT_EQ(g.surface_triangle_count(), m.surface_triangle_count());
    // The mesh counts vertex slots (padding included), the grid the samples on a triangle: the
    // valid samples but the lone ones.
    const HeightGrid raster = testing::ReadWithGdal(testing::SharedTerrain("dem/N22W160.hgt"));
    const auto valid = static_cast<size_t>(std::count_if(
        raster.heights.begin(), raster.heights.end(), [](float h) { return !std::isnan(h); }));
    EXPECT_EQ(g.vertex_count(), valid - grid_->served->metadata.lone_samples.samples.size());
    EXPECT_LE(g.vertex_count(), m.vertex_count());
    EXPECT_EQ(g.min_x(), m.min_x());
    EXPECT_EQ(g.max_y(), m.max_y());
    EXPECT_NEAR(g.mean_edge_length(), m.mean_edge_length(), 1e-9 * m.mean_edge_length());
    EXPECT_EQ(g.pack_id(), grid_->served->pack_id);
    EXPECT_NE(g.pack_id(), m.pack_id());
}

TEST_F(GridLayoutServing, QueryHeightsAnswersAsTheMeshLayoutDoes) {
    v1::QueryHeightsRequest request;
    for (const Vec2 p : RandomPoints(5000, 1)) {
        v1::Point2& q = *request.add_points();
        q.set_x(p.x);
        q.set_y(p.y);
    }
    // Exactly on samples, where up to six triangles meet.
    const Bounds b = mesh_->served->terrain.bounds();
    for (int i = 0; i < 200; ++i) {
        v1::Point2& q = *request.add_points();
        q.set_x(b.min_x + (i % 37) * 3.0 / 3600);
        q.set_y(b.min_y + (i / 37) * 3.0 / 3600 * 50);
    }
    grpc::ClientContext gc, mc;
    v1::QueryHeightsResponse g, m;
    ASSERT_TRUE(grid_->stub->QueryHeights(&gc, request, &g).ok());
    ASSERT_TRUE(mesh_->stub->QueryHeights(&mc, request, &m).ok());
    ASSERT_EQ(g.results_size(), m.results_size());
    int nodata = 0, ok = 0;
    for (int i = 0; i < g.results_size(); ++i) {
        ExpectSameGround(g.results(i), m.results(i), "point " + std::to_string(i));
        nodata += m.results(i).status() == v1::LOCATE_STATUS_NODATA;
        ok += m.results(i).status() == v1::LOCATE_STATUS_OK;
    }
    EXPECT_GT(ok, 4500);
    EXPECT_GT(nodata, 0);  // points in the voids
}

TEST_F(GridLayoutServing, FollowWalksAnswerAsTheMeshLayoutDoes) {
    // 64 entities walking in steps of a tenth of a cell to ten cells, with some jumps.
    constexpr size_t kEntities = 64;
    constexpr uint64_t kSteps = 60;
    std::mt19937_64 rng(2);
    std::vector<Vec2> at = RandomPoints(kEntities, 3);
    const double cell = 3.0 / 3600;
    std::uniform_real_distribution<double> turn(0, 2 * M_PI);
    std::uniform_real_distribution<double> length(0.1 * cell, 10 * cell);
    grpc::ClientContext gc, mc;
    auto g = grid_->stub->Follow(&gc);
    auto m = mesh_->stub->Follow(&mc);
    int answered = 0;
    for (uint64_t step = 0; step < kSteps; ++step) {
        v1::FollowRequest request;
        for (size_t e = 0; e < kEntities; ++e) {
            const double a = turn(rng), r = step % 17 == 16 ? 300 * cell : length(rng);
            at[e] = {at[e].x + r * std::cos(a), at[e].y + r * std::sin(a)};
            *request.add_updates() = testkit::Update(e, step + 1, at[e].x, at[e].y);
        }
        v1::FollowResponse gr, mr;
        ASSERT_TRUE(g->Write(request) && m->Write(request));
        ASSERT_TRUE(g->Read(&gr) && m->Read(&mr));
        ASSERT_EQ(size_t(gr.results_size()), kEntities);
        ASSERT_EQ(size_t(mr.results_size()), kEntities);
        for (int e = 0; e < int(kEntities); ++e) {
            ExpectSameGround(gr.results(e), mr.results(e),
                             "entity " + std::to_string(e) + " step " + std::to_string(step));
            answered += gr.results(e).status() == v1::LOCATE_STATUS_OK;
        }
    }
    EXPECT_GT(size_t(answered), kEntities * kSteps / 4);
    g->WritesDone();
    m->WritesDone();
    EXPECT_TRUE(g->Finish().ok());
    EXPECT_TRUE(m->Finish().ok());
}

TEST_F(GridLayoutServing, AHintOnTheGridResumesAtOneTestAndIdsItDoesNotHaveAreIgnored) {
    const Bounds b = grid_->served->terrain.bounds();
    const double x = b.min_x + 0.3017, y = b.min_y + 0.4121;
    v1::TriangleRef hint;
    {
        grpc::ClientContext context;
        auto stream = grid_->stub->Follow(&context);
        v1::FollowRequest request;
        *request.add_updates() = testkit::Update(7, 1, x, y);
        v1::FollowResponse response;
        ASSERT_TRUE(stream->Write(request) && stream->Read(&response));
        ASSERT_EQ(response.results(0).status(), v1::LOCATE_STATUS_OK);
        hint = response.results(0).triangle();
        stream->WritesDone();
        ASSERT_TRUE(stream->Finish().ok());
    }
    grpc::ClientContext context;
    auto stream = grid_->stub->Follow(&context);
    v1::FollowRequest request;
    *request.add_updates() = testkit::Update(7, 2, x + 1e-6, y);
    *request.mutable_updates(0)->mutable_hint() = hint;
    // Ids the grid does not have: past its cells, and a cell's triangle that a void removed.
    const Terrain& terrain = grid_->served->terrain;
    TriangleId removed = 0;
    while (terrain.grid->Exists(removed)) ++removed;
    ASSERT_LT(removed, terrain.triangle_count());
    uint64_t entity = 8;
    for (const TriangleId missing : {terrain.triangle_count(), removed}) {
        *request.add_updates() = testkit::Update(entity++, 1, x, y);
        request.mutable_updates(request.updates_size() - 1)
            ->mutable_hint()
            ->set_pack_id(hint.pack_id());
        request.mutable_updates(request.updates_size() - 1)->mutable_hint()->set_triangle(missing);
    }
    v1::FollowResponse response;
    ASSERT_TRUE(stream->Write(request) && stream->Read(&response));
    EXPECT_EQ(response.results(0).tests(), 1u);
    EXPECT_EQ(response.results(0).triangle().triangle(), hint.triangle());
    for (int i = 1; i < 3; ++i) {  // located afresh: the right triangle, found from its cell
        EXPECT_EQ(response.results(i).status(), v1::LOCATE_STATUS_OK) << i;
        EXPECT_EQ(response.results(i).triangle().triangle(), hint.triangle()) << i;
    }
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());
}

TEST_F(GridLayoutServing, SamplePathAnswersAsTheMeshLayoutDoes) {
    const Bounds b = mesh_->served->terrain.bounds();
    v1::SamplePathRequest request;
    for (const auto& [fx, fy] : {std::pair{0.1, 0.1}, {0.9, 0.4}, {0.2, 0.95}}) {
        v1::Point2& p = *request.add_vertices();
        p.set_x(b.min_x + fx * (b.max_x - b.min_x));
        p.set_y(b.min_y + fy * (b.max_y - b.min_y));
    }
    request.set_spacing(100);  // metres on a geographic terrain
    grpc::ClientContext gc, mc;
    v1::SamplePathResponse g, m;
    ASSERT_TRUE(grid_->stub->SamplePath(&gc, request, &g).ok());
    ASSERT_TRUE(mesh_->stub->SamplePath(&mc, request, &m).ok());
    ASSERT_EQ(g.samples_size(), m.samples_size());
    ASSERT_GT(g.samples_size(), 500);
    for (int i = 0; i < g.samples_size(); ++i) {
        EXPECT_EQ(g.samples(i).status(), m.samples(i).status()) << i;
        EXPECT_TRUE(Same(g.samples(i).height(), m.samples(i).height())) << i;
    }
}

TEST(GridLayoutPack, MeshLocatorsAreRefusedWithTheWayOut) {
    const std::string dir =
        std::filesystem::temp_directory_path() / ("grid-refuses-" + std::to_string(::getpid()));
    PrepareOptions options;
    options.input = TERRAIN_DEFAULT_GRID;
    options.layout = std::nullopt;  // tf-pack's default: a raster kept whole is a grid
    PreparedTerrain prepared = PrepareTerrain(options);
    ASSERT_TRUE(prepared.terrain.grid_only());
    (void)WritePack(dir, prepared.terrain, prepared.metadata);
    try {
        (void)LoadServedTerrain(DatasetSource{"default", dir, ""}, "embree");
        ADD_FAILURE() << "embree on a grid-layout pack";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("tf-pack build --layout mesh"), std::string::npos)
            << e.what();
    }
    EXPECT_EQ(LoadServedTerrain(DatasetSource{"default", dir, ""}, "null")->locator->name(),
              "nas-grid");
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace terrain::server
