// terrain.v1.TerrainAdmin: Reload, behind the admin scope (or, without tokens, a local peer).
#pragma once

#include <grpcpp/grpcpp.h>

#include "auth.h"
#include "reloader.h"
#include "terrain/v1/terrain.grpc.pb.h"

namespace terrain::server {

class AdminServiceImpl final : public v1::TerrainAdmin::CallbackService {
  public:
    // Both outlive the service.
    AdminServiceImpl(const Authenticator& authenticator, Reloader& reloader)
        : authenticator_(authenticator), reloader_(reloader) {}

    grpc::ServerUnaryReactor* Reload(grpc::CallbackServerContext* context,
                                     const v1::ReloadRequest* request,
                                     v1::ReloadResponse* response) override;

  private:
    const Authenticator& authenticator_;
    Reloader& reloader_;
};

// Whether a gRPC peer ("ipv4:127.0.0.1:5678", "ipv6:[::1]:5678", "unix:...") is this machine.
[[nodiscard]] bool IsLocalPeer(const std::string& peer);

}  // namespace terrain::server
