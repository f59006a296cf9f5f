#include "admin_service.h"

#include <spdlog/spdlog.h>

#include <chrono>

namespace terrain::server {

bool IsLocalPeer(const std::string& peer) {
    return peer.starts_with("ipv4:127.") || peer.starts_with("ipv6:[::1]") ||
           peer.starts_with("ipv6:[::ffff:127.") || peer.starts_with("unix:");
}

grpc::ServerUnaryReactor* AdminServiceImpl::Reload(grpc::CallbackServerContext* context,
                                                   const v1::ReloadRequest* /*request*/,
                                                   v1::ReloadResponse* response) {
    grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
    metrics_->Started(Rpc::kReload);
    // Every answer goes through here, counted with its code and latency.
    auto finish = [reactor, metrics = metrics_,
                   started = std::chrono::steady_clock::now()](const grpc::Status& status) {
        metrics->Handled(Rpc::kReload, status.error_code());
        metrics->ObserveHandling(Rpc::kReload, std::chrono::steady_clock::now() - started);
        reactor->Finish(status);
    };
    Caller caller;
    grpc::Status status = authenticator_.Authenticate(*context, Scope::kAdmin, caller);
    if (status.ok() && !authenticator_.requires_tokens() && !IsLocalPeer(context->peer())) {
        status = {grpc::StatusCode::PERMISSION_DENIED,
                  "TerrainAdmin.Reload: a server without tokens (--tokens-file) takes it from "
                  "this machine only"};
    }
    if (!status.ok()) {
        finish(status);
        return reactor;
    }
    spdlog::info("reload requested by {}", caller.identity);
    const bool started = reloader_.Start(
        [finish, response](const grpc::Status& outcome, const v1::ReloadResponse& answer) {
            *response = answer;
            finish(outcome);
        });
    if (!started) {
        finish({grpc::StatusCode::ABORTED,
                "TerrainAdmin.Reload: a reload is running; try again when it is done"});
    }
    return reactor;
}

}  // namespace terrain::server
