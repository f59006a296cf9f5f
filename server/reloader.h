// Reloading the catalogue while the server runs: on its own thread (loading packs or preparing a
// terrain may take seconds, and neither gRPC's callback threads nor the signal thread may block
// that long), one reload at a time. SIGHUP and TerrainAdmin.Reload both come here.
#pragma once

#include <grpcpp/support/status.h>

#include <functional>
#include <mutex>
#include <thread>

#include "catalogue.h"
#include "server_config.h"
#include "terrain/v1/terrain.pb.h"

namespace terrain::server {

class Reloader {
  public:
    using Done = std::function<void(const grpc::Status&, const v1::ReloadResponse&)>;

    // `config` names the datasets (as at start); `live` outlives the reloader.
    Reloader(ServerConfig config, LiveCatalogue& live);
    ~Reloader();  // waits for a running reload
    Reloader(const Reloader&) = delete;
    Reloader& operator=(const Reloader&) = delete;

    // Starts a reload; `done` gets its outcome on the reloader's thread: OK and what changed, or
    // FAILED_PRECONDITION naming the dataset that did not load (then nothing changed). Returns
    // false, without calling `done`, when a reload is already running.
    bool Start(Done done);

  private:
    // The reload itself: its outcome, and what changed in `response`.
    [[nodiscard]] grpc::Status Run(v1::ReloadResponse& response);

    const ServerConfig config_;
    LiveCatalogue& live_;
    std::mutex mutex_;
    bool running_ = false;
    std::thread thread_;
};

}  // namespace terrain::server
