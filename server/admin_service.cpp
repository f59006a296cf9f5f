#include "admin_service.h"

#include <spdlog/spdlog.h>

namespace terrain::server {

bool IsLocalPeer(const std::string& peer) {
    return peer.starts_with("ipv4:127.") || peer.starts_with("ipv6:[::1]") ||
           peer.starts_with("ipv6:[::ffff:127.") || peer.starts_with("unix:");
}

grpc::ServerUnaryReactor* AdminServiceImpl::Reload(grpc::CallbackServerContext* context,
                                                   const v1::ReloadRequest* /*request*/,
                                                   v1::ReloadResponse* response) {
    grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
    Caller caller;
    grpc::Status status = authenticator_.Authenticate(*context, Scope::kAdmin, caller);
    if (status.ok() && !authenticator_.requires_tokens() && !IsLocalPeer(context->peer())) {
        status = {grpc::StatusCode::PERMISSION_DENIED,
                  "TerrainAdmin.Reload: a server without tokens (--tokens-file) takes it from "
                  "this machine only"};
    }
    if (!status.ok()) {
        reactor->Finish(status);
        return reactor;
    }
    spdlog::info("reload requested by {}", caller.identity);
    const bool started = reloader_.Start(
        [reactor, response](const grpc::Status& outcome, const v1::ReloadResponse& answer) {
            *response = answer;
            reactor->Finish(outcome);
        });
    if (!started) {
        reactor->Finish({grpc::StatusCode::ABORTED,
                         "TerrainAdmin.Reload: a reload is running; try again when it is done"});
    }
    return reactor;
}

}  // namespace terrain::server
