// What the live-edit tests share: a pack of the bundled raster, servers on it, edit requests.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>
#include <utility>

#include "catalogue.h"
#include "server.h"
#include "server_test_support.h"
#include "terrain/edit.h"
#include "terrain/pack.h"
#include "terrain/prepare.h"
#include "terrain_edits.h"

namespace terrain::server::testkit {

// The bundled raster as a pack (its mesh layout) in `dir`.
inline PreparedTerrain PackOfBundled(const std::string& dir) {
    PrepareOptions options;
    options.input = TERRAIN_DEFAULT_GRID;
    PreparedTerrain prepared = PrepareTerrain(options);
    (void)WritePack(dir, prepared.terrain, prepared.metadata);
    return prepared;
}

// A server of `pack` on a loopback port; its log in `edits_dir` ("": the pack's folder), its
// edits shared through `edit_feed` ("": none).
inline std::unique_ptr<RunningServer> Serve(const std::string& pack,
                                            const std::string& edits_dir = "",
                                            const std::string& edit_feed = "") {
    ServerConfig config;
    config.packs = {pack};
    config.listen_address = "127.0.0.1:0";
    config.edits_dir = edits_dir;
    config.edit_feed = edit_feed;
    return BuildServer(config, LoadCatalogue(config));
}

inline v1::EditTerrainRequest Raise(Vec2 centre, double radius, double amount,
                                    std::string id = "") {
    v1::EditTerrainRequest r;
    r.set_operation(v1::EditTerrainRequest::RAISE);
    r.mutable_centre()->set_x(centre.x);
    r.mutable_centre()->set_y(centre.y);
    r.set_radius(radius);
    r.set_falloff(radius);
    r.set_amount(amount);
    r.set_edit_id(std::move(id));
    return r;
}

inline grpc::Status Edit(int port, const v1::EditTerrainRequest& request,
                         v1::EditTerrainResponse& response) {
    auto admin = v1::TerrainAdmin::NewStub(ChannelTo(port));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    return admin->EditTerrain(&context, request, &response);
}

inline TerrainEdit CoreEdit(const v1::EditTerrainRequest& r) {
    TerrainEdit e;
    EXPECT_TRUE(ReadEdit(r, e).ok());
    return e;
}

}  // namespace terrain::server::testkit
