// UnaryCall: what one unary call of TerrainService holds, whichever gRPC API carries it. It
// holds the call's slot and its answer's bytes against the client's budgets until the answer is
// sent (Release), and cancels the call when the peer does not take the answer within
// write_timeout_seconds. It counts the call in the grpc_server_* metrics: started in Begin,
// handled (with its code and latency) when it responds. CallbackUnaryCall carries it on gRPC's
// callback API; PolledUnaryCall (polled_terrain_calls.cpp) on our own completion queues.
#pragma once

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <memory>

#include "client_accounts.h"
#include "housekeeper.h"
#include "metrics.h"

namespace terrain::server {

class UnaryCall : public Sweepable {
  public:
    UnaryCall(Rpc rpc, Housekeeper& housekeeper, Metrics& metrics,
              std::chrono::seconds write_timeout);
    UnaryCall(const UnaryCall&) = delete;
    UnaryCall& operator=(const UnaryCall&) = delete;

    [[nodiscard]] Rpc rpc() const { return rpc_; }
    // The call came: counted, and visited by the housekeeper until released. Once.
    void Begin();
    // The call's slot, taken from `account` (returned in Release).
    void HoldSlot(std::shared_ptr<ClientAccount> account) { account_ = std::move(account); }
    // `bytes` of answer, held against the account (returned in Release).
    void HoldAnswer(uint64_t bytes) { held_bytes_ = bytes; }
    // Sends `status` (and the response buffer, when OK). Once.
    void Respond(const grpc::Status& status);

    void Sweep(Clock::time_point now) override;

  protected:
    ~UnaryCall() = default;
    // The answer went out (or the call failed): returns what the call held. Once, from the
    // driver, when the call is done.
    void Release();
    // The driver's part: send the answer; cancel the call (from the housekeeper's thread).
    virtual void Send(const grpc::Status& status) = 0;
    virtual void Cancel() = 0;

  private:
    const Rpc rpc_;
    Clock::time_point started_at_{};
    Housekeeper& housekeeper_;
    Metrics& metrics_;
    const std::chrono::seconds write_timeout_;
    std::shared_ptr<ClientAccount> account_;
    uint64_t held_bytes_ = 0;
    bool begun_ = false;
    std::atomic<int64_t> responded_at_ns_{0};  // steady clock; 0 until Respond
};

// A UnaryCall on gRPC's callback API: its own reactor, deleted when done.
class CallbackUnaryCall final : public grpc::ServerUnaryReactor, public UnaryCall {
  public:
    CallbackUnaryCall(grpc::CallbackServerContext* context, Rpc rpc, Housekeeper& housekeeper,
                      Metrics& metrics, std::chrono::seconds write_timeout)
        : UnaryCall(rpc, housekeeper, metrics, write_timeout), context_(context) {
        Begin();
    }

    void OnDone() override {
        Release();
        delete this;
    }

  private:
    ~CallbackUnaryCall() override = default;
    void Send(const grpc::Status& status) override { Finish(status); }
    void Cancel() override { context_->TryCancel(); }

    grpc::CallbackServerContext* const context_;
};

}  // namespace terrain::server
