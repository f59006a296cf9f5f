// TerrainClient: the unary calls of terrain.v1.TerrainService (and grpc.health.v1 Check) on one
// channel, each returning the proto response or throwing ClientError.
#pragma once

#include <grpcpp/channel.h>

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "terrain/client/client_error.h"
#include "terrain/v1/terrain.grpc.pb.h"

namespace terrain::client {

// A plan position in the call's frame (CallOptions::frame; by default the served terrain's
// source CRS). [(x, y)]
struct Point {
    double x = 0;
    double y = 0;
};

struct CallOptions {
    // The call's deadline, from when it starts. [Limit: > 0]
    std::chrono::milliseconds timeout{10'000};
    // Wait (up to the deadline) for the channel to connect instead of failing at once with
    // UNAVAILABLE when the server cannot be reached.
    bool wait_for_ready = false;
    // The frame of the call's points and of its answers' positions (QueryHeights, SamplePath);
    // unset: the source CRS. [Limit: a frame the server cannot serve is INVALID_ARGUMENT]
    v1::Frame frame{};
    // The datasets to ask: QueryHeights takes each point from the first with ground there; Info
    // and SamplePath ask the first. Empty: the server's default. [Limit: an unknown name is
    // NOT_FOUND; at most 16 for QueryHeights]
    std::vector<std::string> datasets{};
    // The lowest terrain version the answer may come from (QueryHeights, SamplePath), besides
    // the highest this client was answered from for the call's first dataset (the client keeps
    // it). A replica behind it answers UNAVAILABLE: retry, and another replica (or this one,
    // caught up with the edit feed) answers from ground at least as new.
    uint64_t min_terrain_version = 0;
};

// The value of GroundColumns.triangle (and EntityColumns.hint_triangle) for "no triangle".
inline constexpr uint32_t kNoTriangleColumn = UINT32_MAX;

// grpc.health.v1.HealthCheckResponse.ServingStatus.
enum class HealthStatus { kUnknown = 0, kServing = 1, kNotServing = 2, kServiceUnknown = 3 };

[[nodiscard]] const char* ToString(HealthStatus status);

// The service name tf-server reports health for (besides "", the whole server).
inline constexpr const char* kServiceName = "terrain.v1.TerrainService";

class TerrainClient {
  public:
    // A channel of MakeChannel(target); target is "host:port".
    explicit TerrainClient(const std::string& target);
    explicit TerrainClient(std::shared_ptr<grpc::Channel> channel);

    // GetTerrainInfo: bounds, CRS, counts, the pack id and the server's limits.
    [[nodiscard]] v1::GetTerrainInfoResponse Info(const CallOptions& options = {}) const;
    // QueryHeights: results[i] answers points[i]; per-point problems are statuses in the
    // results. [Limit: points.size() <= GetTerrainInfoResponse.max_batch_updates, else
    // INVALID_ARGUMENT]
    [[nodiscard]] v1::QueryHeightsResponse QueryHeights(std::span<const Point> points,
                                                        const CallOptions& options = {}) const;
    // QueryHeights with the points as columns: point i is (x[i], y[i]); row i of the answer's
    // columns answers it (about 4x less to encode and parse than Point rows; see
    // docs/wire-formats.md). `with_normals` adds the normal columns.
    // [Limit: x.size() == y.size() <= GetTerrainInfoResponse.max_batch_updates, else
    // INVALID_ARGUMENT]
    [[nodiscard]] v1::GroundColumns QueryHeightColumns(std::span<const double> x,
                                                       std::span<const double> y,
                                                       const CallOptions& options = {},
                                                       bool with_normals = false) const;
    // SamplePath: heights along `polyline` (at least one vertex) every `spacing` plan units
    // (> 0). [Limit: GetTerrainInfoResponse.max_path_samples samples, else INVALID_ARGUMENT]
    [[nodiscard]] v1::SamplePathResponse SamplePath(std::span<const Point> polyline, double spacing,
                                                    const CallOptions& options = {}) const;
    // TerrainAdmin.Reload: the server rereads its datasets. [Limit: an admin token, or a
    // server without tokens on this machine, else PERMISSION_DENIED]
    [[nodiscard]] v1::ReloadResponse Reload(const CallOptions& options = {}) const;
    // TerrainAdmin.EditTerrain: changes a dataset's ground; answered once the edit is on disk
    // and served. Not retried here: give the request an edit_id and send it again after a
    // failure (an edit id applied before is answered with its version, not applied twice).
    // [Limit: as Reload; a dataset with an edit log, else FAILED_PRECONDITION]
    [[nodiscard]] v1::EditTerrainResponse EditTerrain(const v1::EditTerrainRequest& request,
                                                      const CallOptions& options = {}) const;
    // grpc.health.v1.Health/Check for `service` ("" is the whole server). A service the
    // server does not know throws ClientError NOT_FOUND.
    [[nodiscard]] HealthStatus Health(const std::string& service = "",
                                      const CallOptions& options = {}) const;

    [[nodiscard]] const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }

  private:
    // `request` with the options' frame and datasets, sent; throws ClientError.
    [[nodiscard]] v1::QueryHeightsResponse Query(v1::QueryHeightsRequest& request,
                                                 const CallOptions& options) const;
    // The version floor of a call with `options`; and a version it was answered from.
    [[nodiscard]] uint64_t VersionFloor(const CallOptions& options) const;
    void Answered(const CallOptions& options, uint64_t version) const;

    std::shared_ptr<grpc::Channel> channel_;
    std::unique_ptr<v1::TerrainService::Stub> stub_;
    std::unique_ptr<v1::TerrainAdmin::Stub> admin_;
    mutable std::mutex versions_mutex_;
    mutable std::map<std::string, uint64_t> versions_;  // by the call's first dataset name
};

}  // namespace terrain::client
