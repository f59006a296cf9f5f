// libFuzzer target: the bytes of request messages through parsing and the service's handlers,
// Follow sequences included, on the bundled real DEM. The first byte picks the RPC; for Follow
// the rest is a sequence of messages, each after a 2-byte little-endian length.
//
// Invariants checked beside the sanitizers: every answer is one result (or one row of columns)
// per point or update;
// every OK height is finite; every status leaves the stream's session count within its limits.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <optional>

#include "client_accounts.h"
#include "follow_stream.h"
#include "handlers.h"
#include "metrics.h"
#include "served_terrain.h"
#include "terrain/height_grid.h"
#include "terrain/mesh_builder.h"

namespace {

using namespace terrain;
using namespace terrain::server;

struct Fixture {
    std::shared_ptr<const ServedTerrain> served;
    std::unique_ptr<LiveCatalogue> catalogue;  // "default" and "second", the same terrain
    ServerConfig config;
    Metrics metrics;
    std::unique_ptr<ClientAccounts> accounts;

    Fixture() {
        GridReadResult grid = ReadAsciiGrid(TERRAIN_DEFAULT_GRID);
        if (!grid.ok()) std::abort();
        BuildResult built = BuildMesh(TriangulateGrid(grid.grid));
        if (!built.ok()) std::abort();
        served = MakeServedTerrain(Terrain::Make(std::move(built.mesh)), "nas");
        auto two = std::make_shared<Catalogue>(*SingleDatasetCatalogue(served));
        two->datasets["second"] = served;
        catalogue = std::make_unique<LiveCatalogue>(std::move(two));
        // Small enough that one input stays fast, large enough to reach every limit.
        config.max_batch_updates = 256;
        config.max_entities_per_stream = 512;
        config.max_path_samples = 4096;
        config.limits.max_client_session_bytes = 300 * FollowStream::kSessionBytes;
        config.limits.max_client_updates_per_second = 0;
        accounts = std::make_unique<ClientAccounts>(config, metrics, FollowStream::kSessionBytes);
    }
};

void Check(bool condition) {
    if (!condition) std::abort();
}

template <typename Result>
void CheckGround(const Result& r) {
    if (r.status() == v1::LOCATE_STATUS_OK) Check(std::isfinite(r.height()));
}

// A columnar answer: one row per point or update in every column, OK heights finite.
void CheckColumns(const v1::GroundColumns& g, int rows) {
    Check(g.status_size() == rows && g.height_size() == rows && g.triangle_size() == rows &&
          g.tests_size() == rows);
    Check(g.normal_z_size() == 0 || g.normal_z_size() == rows);
    for (int i = 0; i < rows; ++i) {
        if (g.status(i) == v1::LOCATE_STATUS_OK) Check(std::isfinite(g.height(i)));
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static Fixture* const fixture = new Fixture;  // never freed: one per process
    const Fixture& f = *fixture;
    if (size < 1) return 0;
    const uint8_t rpc = data[0] % 4;
    ++data;
    --size;
    switch (rpc) {
        case 0: {
            v1::GetTerrainInfoRequest request;
            if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
            v1::GetTerrainInfoResponse response;
            if (AnswerGetTerrainInfo(*f.catalogue->Get(), f.config, request, response).ok()) {
                Check(response.triangle_count() > 0);
                Check(response.datasets_size() == 2);
            }
            break;
        }
        case 1: {
            v1::QueryHeightsRequest request;
            if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
            v1::QueryHeightsResponse response;
            if (AnswerQueryHeights(*f.catalogue->Get(), f.config, request, response).ok()) {
                Check(response.results_size() == request.points_size());
                for (const auto& r : response.results()) CheckGround(r);
                CheckColumns(response.columns(),
                             request.has_columns() ? request.columns().x_size() : 0);
            }
            break;
        }
        case 2: {
            v1::SamplePathRequest request;
            if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
            v1::SamplePathResponse response;
            if (AnswerSamplePath(*f.catalogue->Get(), f.config, request, response).ok()) {
                Check(response.samples_size() >= 1);
                Check(static_cast<uint32_t>(response.samples_size()) <= f.config.max_path_samples);
                for (const auto& s : response.samples()) CheckGround(s);
            }
            break;
        }
        default: {
            FollowStream stream(*f.catalogue, f.config, f.accounts->Get("fuzz"));
            uint32_t now_s = 0;
            while (size >= 2) {
                const size_t length =
                    std::min<size_t>(size_t{data[0]} | (size_t{data[1]} << 8u), size - 2);
                v1::FollowRequest request;
                const bool parsed = request.ParseFromArray(data + 2, static_cast<int>(length));
                data += 2 + length;
                size -= 2 + length;
                if (!parsed) break;  // the reactor ends the stream with INVALID_ARGUMENT
                v1::FollowResponse response;
                MessageCounts counts;
                std::optional<Refusal> refusal;
                const grpc::Status status =
                    stream.Process(request, response, now_s, counts, refusal);
                now_s += 7;  // streams age between messages: idle expiry runs too
                Check(stream.entity_count() <= f.config.max_entities_per_stream);
                if (!status.ok()) break;
                Check(response.results_size() == request.updates_size());
                for (const auto& r : response.results()) CheckGround(r);
                CheckColumns(response.columns().ground(),
                             request.has_columns() ? request.columns().entity_id_size() : 0);
            }
            break;
        }
    }
    return 0;
}
