// terrain.v1.TerrainAdmin: Reload, behind the admin scope (or, without tokens, a local peer).
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>

#include "auth.h"
#include "metrics.h"
#include "reloader.h"
#include "terrain/v1/terrain.grpc.pb.h"

namespace terrain::server {

class AdminServiceImpl final : public v1::TerrainAdmin::CallbackService {
  public:
    // Both outlive the service. Reload calls are counted in `metrics` (a reload's answer may
    // come after the service is gone, from the reloader's thread, hence shared).
    AdminServiceImpl(const Authenticator& authenticator, Reloader& reloader,
                     std::shared_ptr<Metrics> metrics)
        : authenticator_(authenticator), reloader_(reloader), metrics_(std::move(metrics)) {}

    grpc::ServerUnaryReactor* Reload(grpc::CallbackServerContext* context,
                                     const v1::ReloadRequest* request,
                                     v1::ReloadResponse* response) override;

  private:
    const Authenticator& authenticator_;
    Reloader& reloader_;
    const std::shared_ptr<Metrics> metrics_;
};

// Whether a gRPC peer ("ipv4:127.0.0.1:5678", "ipv6:[::1]:5678", "unix:...") is this machine.
[[nodiscard]] bool IsLocalPeer(const std::string& peer);

}  // namespace terrain::server
