// UnaryCall: the reactor of one unary call. It holds the call's slot and its answer's bytes
// against the client's budgets until the answer is sent (OnDone), and cancels the call when the
// peer does not take the answer within write_timeout_seconds. It counts the call in the
// grpc_server_* metrics: started when built, handled (with its code and latency) when it responds.
#pragma once

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <memory>

#include "client_accounts.h"
#include "housekeeper.h"
#include "metrics.h"

namespace terrain::server {

class UnaryCall final : public grpc::ServerUnaryReactor, public Sweepable {
  public:
    UnaryCall(grpc::CallbackServerContext* context, Rpc rpc, Housekeeper& housekeeper,
              Metrics& metrics, std::chrono::seconds write_timeout);

    // The call's slot, taken from `account` (returned in OnDone).
    void HoldSlot(std::shared_ptr<ClientAccount> account) { account_ = std::move(account); }
    // `bytes` of answer, held against the account (returned in OnDone).
    void HoldAnswer(uint64_t bytes) { held_bytes_ = bytes; }
    // Sends `status` (and the response buffer, when OK). Once.
    void Respond(const grpc::Status& status);

    void OnDone() override;
    void Sweep(Clock::time_point now) override;

  private:
    grpc::CallbackServerContext* const context_;
    const Rpc rpc_;
    const Clock::time_point started_at_ = Clock::now();
    Housekeeper& housekeeper_;
    Metrics& metrics_;
    const std::chrono::seconds write_timeout_;
    std::shared_ptr<ClientAccount> account_;
    uint64_t held_bytes_ = 0;
    std::atomic<int64_t> responded_at_ns_{0};  // steady clock; 0 until Respond
};

}  // namespace terrain::server
