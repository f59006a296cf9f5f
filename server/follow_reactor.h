// FollowReactor: a Follow stream's FollowCall driven by gRPC's callback API, whose threads run
// the reactions (tf-server --poll-threads 0).
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>

#include "follow_call.h"

namespace terrain::server {

class FollowReactor final : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>,
                            private FollowIo {
  public:
    // As FollowCall's; reading starts at once.
    FollowReactor(grpc::CallbackServerContext* context, const LiveCatalogue& catalogue,
                  const ServerConfig& config, Metrics& metrics, Housekeeper& housekeeper,
                  std::shared_ptr<ClientAccount> account)
        : call_(context, *this, catalogue, config, metrics, housekeeper, std::move(account)) {
        call_.Begin();
    }

    void OnReadDone(bool ok) override { call_.ReadDone(ok); }
    void OnWriteDone(bool ok) override { call_.WriteDone(ok); }
    void OnCancel() override { call_.Cancelled(); }
    void OnDone() override {
        call_.Done();
        delete this;
    }

  private:
    void StartRead(grpc::ByteBuffer* into) override { ServerBidiReactor::StartRead(into); }
    void StartWrite(const grpc::ByteBuffer* bytes) override {
        ServerBidiReactor::StartWrite(bytes);
    }
    void Finish(const grpc::Status& status) override { ServerBidiReactor::Finish(status); }

    FollowCall call_;
};

}  // namespace terrain::server
