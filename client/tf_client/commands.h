// tf-client's subcommands. Each prints its results to stdout and returns the exit code; server and
// network failures are thrown as terrain::client::ClientError, bad input as InputError.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "terrain/client/channel.h"
#include "terrain/client/terrain_client.h"

namespace tf_client {

inline constexpr int kOk = 0;
inline constexpr int kFailed = 1;      // the server or the network failed, or health is not SERVING
inline constexpr int kUsageError = 2;  // bad arguments or input

struct Global {
    std::string server = "127.0.0.1:50051";
    bool json = false;
    double timeout_seconds = 10;
    terrain::client::ChannelSecurity security;  // TLS and token, from the Connection options
    terrain::v1::Frame frame;                   // --frame or --local; unset: the source CRS
    std::vector<std::string> datasets;          // --dataset, in order; empty: the default

    [[nodiscard]] std::shared_ptr<grpc::Channel> Channel() const {
        terrain::client::ChannelOptions options;
        options.security = security;
        return terrain::client::MakeChannel(server, options);
    }

    [[nodiscard]] terrain::client::CallOptions Call() const {
        const double ms = std::min(timeout_seconds, 1e7) * 1000;  // a day is plenty
        return {std::chrono::milliseconds(static_cast<int64_t>(ms)), false, frame, datasets};
    }
};

int Info(const Global& global);
// TerrainAdmin.Reload: prints what changed.
int Reload(const Global& global);

// TerrainAdmin.EditTerrain: one edit of the dataset (--dataset, else the default).
struct EditArgs {
    double raise = 0, lower = 0, set = 0;  // which one: the option given
    bool raise_given = false, lower_given = false, set_given = false;
    bool block = false, unblock = false;
    std::vector<std::string> disk;     // X Y RADIUS
    std::vector<std::string> polygon;  // X Y X Y ...
    double falloff = 0;
    std::string id;
};
int Edit(const Global& global, const EditArgs& args);
// Exit 0 only when `service` ("" for the whole server) is SERVING.
int Health(const Global& global, const std::string& service);
// Points from `coordinates` (X Y pairs) or else `csv` (a file, "-" for stdin).
int Query(const Global& global, const std::vector<std::string>& coordinates,
          const std::string& csv);
int Sample(const Global& global, const std::vector<std::string>& coordinates, double spacing);

struct FollowArgs {
    int entities = 10;
    int steps = 100;
    double step_length = 0;  // 0: the terrain's mean edge length
    double rate_hz = 0;      // steps per second; 0: as fast as the server answers
    std::string path;        // one entity along this file's points instead of random walks
    bool summary = false;
    uint64_t seed = 1;
    // Bodies instead of points: contact points "X Y X Y ..." (metres, x forward, y left), or a
    // disk's radius. The heading is the direction of travel.
    std::vector<std::string> contacts;
    double radius = 0;
};
int Follow(const Global& global, const FollowArgs& args);

}  // namespace tf_client
