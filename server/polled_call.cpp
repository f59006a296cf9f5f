#include "polled_call.h"

#include <spdlog/spdlog.h>

#include <chrono>

namespace terrain::server {

void Poll(grpc::ServerCompletionQueue* queue) {
    void* tag = nullptr;
    bool ok = false;
    while (queue->Next(&tag, &ok)) static_cast<CompletionTag*>(tag)->Complete(ok);
}

void LiveCalls::Add() {
    std::lock_guard lock(mu_);
    ++count_;
}

void LiveCalls::Remove() {
    std::lock_guard lock(mu_);
    if (--count_ == 0) none_.notify_all();
}

void LiveCalls::WaitForNone() {
    std::unique_lock lock(mu_);
    while (!none_.wait_for(lock, std::chrono::seconds(5), [&] { return count_ == 0; })) {
        spdlog::warn("shutdown: {} calls have not ended yet", count_);
    }
}

PolledCall::PolledCall(LiveCalls& live) : live_(live) { live_.Add(); }

PolledCall::~PolledCall() { live_.Remove(); }

void PolledCall::OperationStarted() {
    std::lock_guard lock(mu_);
    ++in_flight_;
}

void PolledCall::OperationEnded() {
    bool last = false;
    {
        std::lock_guard lock(mu_);
        --in_flight_;
        last = done_ && in_flight_ == 0;
    }
    if (last) {
        Released();
        delete this;
    }
}

void PolledCall::CallDone(bool /*ok*/) {
    Ended(context_.IsCancelled());  // only now may IsCancelled be asked (gRPC's async API)
    bool last = false;
    {
        std::lock_guard lock(mu_);
        done_ = true;
        last = in_flight_ == 0;
    }
    if (last) {
        Released();
        delete this;
    }
}

}  // namespace terrain::server
