#include "admin_service.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "terrain_edits.h"

namespace terrain::server {

bool IsLocalPeer(const std::string& peer) {
    return peer.starts_with("ipv4:127.") || peer.starts_with("ipv6:[::1]") ||
           peer.starts_with("ipv6:[::ffff:127.") || peer.starts_with("unix:");
}

void AdminServiceImpl::ServeOnQueues() {
    // As TerrainServiceImpl::ServeOnQueues: no callback handler, so registered as async.
    for (const Rpc rpc : {Rpc::kReload, Rpc::kEditTerrain}) {
        MarkMethodCallback(MethodIndex(rpc), nullptr);
        MarkMethodAsync(MethodIndex(rpc));
    }
}

grpc::Status AdminServiceImpl::Authorize(grpc::ServerContextBase& context, const char* rpc,
                                         Caller& caller) const {
    grpc::Status status = authenticator_.Authenticate(context, Scope::kAdmin, caller);
    if (status.ok() && !authenticator_.requires_tokens() && !IsLocalPeer(context.peer())) {
        status = {grpc::StatusCode::PERMISSION_DENIED,
                  std::string("TerrainAdmin.") + rpc +
                      ": a server without tokens (--tokens-file) takes it from this machine only"};
    }
    return status;
}

void AdminServiceImpl::AnswerEdit(grpc::ServerContextBase& context,
                                  const v1::EditTerrainRequest& request,
                                  v1::EditTerrainResponse* response, Answer respond) {
    metrics_->Started(Rpc::kEditTerrain);
    Caller caller;
    grpc::Status status = Authorize(context, "EditTerrain", caller);
    // Every answer goes through here: now, or from the edit feed's thread once applied.
    auto finish = [respond = std::move(respond), response, metrics = metrics_,
                   identity = caller.identity,
                   started = std::chrono::steady_clock::now()](const grpc::Status& outcome) {
        if (outcome.ok() && !response->repeated_edit()) {
            spdlog::info("edit to version {} by {}", response->terrain_version(), identity);
        }
        metrics->Handled(Rpc::kEditTerrain, outcome.error_code());
        metrics->ObserveHandling(Rpc::kEditTerrain, std::chrono::steady_clock::now() - started);
        respond(outcome);
    };
    if (status.ok() && feed_ != nullptr) {
        FeedDataset dataset;
        bool answered = false;
        status = CheckFeedEdit(live_, request, dataset, answered, *response);
        if (status.ok() && !answered) {
            feed_->Publish(dataset.name, dataset.pack_id, request,
                           [finish, response](const grpc::Status& outcome,
                                              const v1::EditTerrainResponse& answer) {
                               *response = answer;
                               finish(outcome);
                           });
            return;
        }
    } else if (status.ok()) {
        status = EditDataset(live_, request, *response);
    }
    finish(status);
}

grpc::ServerUnaryReactor* AdminServiceImpl::EditTerrain(grpc::CallbackServerContext* context,
                                                        const v1::EditTerrainRequest* request,
                                                        v1::EditTerrainResponse* response) {
    grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
    AnswerEdit(*context, *request, response,
               [reactor](const grpc::Status& status) { reactor->Finish(status); });
    return reactor;
}

void AdminServiceImpl::AnswerReload(grpc::ServerContextBase& context,
                                    const v1::ReloadRequest& /*request*/,
                                    v1::ReloadResponse* response, Answer respond) {
    metrics_->Started(Rpc::kReload);
    // Every answer goes through here, counted with its code and latency.
    auto finish = [respond = std::move(respond), metrics = metrics_,
                   started = std::chrono::steady_clock::now()](const grpc::Status& status) {
        metrics->Handled(Rpc::kReload, status.error_code());
        metrics->ObserveHandling(Rpc::kReload, std::chrono::steady_clock::now() - started);
        respond(status);
    };
    Caller caller;
    const grpc::Status status = Authorize(context, "Reload", caller);
    if (!status.ok()) {
        finish(status);
        return;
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
}

grpc::ServerUnaryReactor* AdminServiceImpl::Reload(grpc::CallbackServerContext* context,
                                                   const v1::ReloadRequest* request,
                                                   v1::ReloadResponse* response) {
    grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
    AnswerReload(*context, *request, response,
                 [reactor](const grpc::Status& status) { reactor->Finish(status); });
    return reactor;
}

}  // namespace terrain::server
