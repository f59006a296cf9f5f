// terrain.v1.TerrainAdmin: Reload and EditTerrain, behind the admin scope (or, without tokens, a
// local peer). On gRPC's callback API, or once ServeOnQueues was called on our own polled
// completion queues (polled_terrain_calls.h); AnswerReload and AnswerEdit are the same either way.
#pragma once

#include <grpcpp/grpcpp.h>

#include <functional>
#include <memory>

#include "auth.h"
#include "edit_feed.h"
#include "metrics.h"
#include "reloader.h"
#include "terrain/v1/terrain.grpc.pb.h"

namespace terrain::server {

class AdminServiceImpl final : public v1::TerrainAdmin::CallbackService {
  public:
    // Both outlive the service. Reload calls are counted in `metrics` (a reload's answer may
    // come after the service is gone, from the reloader's thread, hence shared).
    // With `feed` (may be null), edits are published to it and answered once applied from it.
    AdminServiceImpl(const Authenticator& authenticator, Reloader& reloader, LiveCatalogue& live,
                     std::shared_ptr<Metrics> metrics, EditFeed* feed = nullptr)
        : authenticator_(authenticator),
          reloader_(reloader),
          live_(live),
          metrics_(std::move(metrics)),
          feed_(feed) {}

    // Gives a call's answer (once; from any thread).
    using Answer = std::function<void(const grpc::Status&)>;

    // Both methods on completion queues, requested by Request (call before the server is built).
    void ServeOnQueues();
    template <typename Request, typename Response>
    void RequestCall(Rpc rpc, grpc::ServerContext* context, Request* request,
                     grpc::ServerAsyncResponseWriter<Response>* responder,
                     grpc::ServerCompletionQueue* queue, void* tag) {
        RequestAsyncUnary(MethodIndex(rpc), context, request, responder, queue, queue, tag);
    }

    // A reload: started now, answered once done (from the reloader's thread).
    void AnswerReload(grpc::ServerContextBase& context, const v1::ReloadRequest& request,
                      v1::ReloadResponse* response, Answer respond);
    // Applied on the calling thread: an edit takes milliseconds (a copy of the changed tables
    // and an fsync), and edits are one at a time anyway. With an edit feed, published and
    // answered from the feed's thread once this replica applied it in the feed's order.
    void AnswerEdit(grpc::ServerContextBase& context, const v1::EditTerrainRequest& request,
                    v1::EditTerrainResponse* response, Answer respond);

    grpc::ServerUnaryReactor* Reload(grpc::CallbackServerContext* context,
                                     const v1::ReloadRequest* request,
                                     v1::ReloadResponse* response) override;
    grpc::ServerUnaryReactor* EditTerrain(grpc::CallbackServerContext* context,
                                          const v1::EditTerrainRequest* request,
                                          v1::EditTerrainResponse* response) override;

  private:
    // The admin scope's check (a token with it, or a local peer when there are no tokens).
    [[nodiscard]] grpc::Status Authorize(grpc::ServerContextBase& context, const char* rpc,
                                         Caller& caller) const;

    const Authenticator& authenticator_;
    Reloader& reloader_;
    LiveCatalogue& live_;
    const std::shared_ptr<Metrics> metrics_;
    EditFeed* const feed_;
};

// Whether a gRPC peer ("ipv4:127.0.0.1:5678", "ipv6:[::1]:5678", "unix:...") is this machine.
[[nodiscard]] bool IsLocalPeer(const std::string& peer);

}  // namespace terrain::server
