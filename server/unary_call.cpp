#include "unary_call.h"

namespace terrain::server {

UnaryCall::UnaryCall(Rpc rpc, Housekeeper& housekeeper, Metrics& metrics,
                     std::chrono::seconds write_timeout)
    : rpc_(rpc), housekeeper_(housekeeper), metrics_(metrics), write_timeout_(write_timeout) {}

void UnaryCall::Begin() {
    begun_ = true;
    started_at_ = Clock::now();
    metrics_.Started(rpc_);
    housekeeper_.Add(this);
}

void UnaryCall::Respond(const grpc::Status& status) {
    const Clock::time_point now = Clock::now();
    responded_at_ns_.store(now.time_since_epoch().count());
    metrics_.Handled(rpc_, status.error_code());
    metrics_.ObserveHandling(rpc_, now - started_at_);
    Send(status);
}

void UnaryCall::Sweep(Clock::time_point now) {
    const int64_t at = responded_at_ns_.load();
    if (at == 0) return;
    if (now - Clock::time_point(Clock::duration(at)) > write_timeout_) {
        // The peer does not take its answer: it stopped reading. Cancelling frees the answer.
        responded_at_ns_.store(now.time_since_epoch().count());  // once per timeout
        metrics_.CountRefusal(Limit::kWriteTimeout);
        Cancel();
    }
}

void UnaryCall::Release() {
    if (!begun_) return;
    housekeeper_.Remove(this);
    if (account_) {
        if (held_bytes_ != 0) account_->ReleaseAnswer(held_bytes_);
        account_->EndUnary();
    }
}

}  // namespace terrain::server
