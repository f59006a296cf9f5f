#include "call_pollers.h"

#include <spdlog/spdlog.h>

namespace terrain::server {

CallPollers::CallPollers(grpc::ServerBuilder& builder, uint32_t threads)
    : live_(std::make_unique<LiveCalls>()) {
    for (uint32_t i = 0; i < threads; ++i) queues_.push_back(builder.AddCompletionQueue());
}

CallPollers::~CallPollers() { Stop(); }

void CallPollers::Start() {
    // Logged before the threads start, which log too: spdlog's registry is made on first use,
    // in a library TSan does not see synchronise.
    spdlog::info("calls served on {} polled completion queues", queues_.size());
    // Armed here, before anyone can stop the server: a request on a queue already shut down
    // is a fatal assertion in gRPC, and a new thread may start late.
    for (const auto& queue : queues_) {
        for (const Acceptor& accept : acceptors_) accept(queue.get(), *live_);
    }
    for (const auto& queue : queues_) {
        threads_.emplace_back([queue = queue.get()] { Poll(queue); });
    }
}

void CallPollers::Stop() {
    if (stopped_) return;
    stopped_ = true;
    if (!threads_.empty()) live_->WaitForNone();
    for (const auto& queue : queues_) queue->Shutdown();
    for (std::thread& thread : threads_) thread.join();
    // A queue never polled (Start not called) must still be drained before it is destroyed.
    if (threads_.empty()) {
        void* tag = nullptr;
        bool ok = false;
        for (const auto& queue : queues_) {
            while (queue->Next(&tag, &ok)) {
            }
        }
    }
}

}  // namespace terrain::server
