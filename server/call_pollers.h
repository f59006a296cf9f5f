// CallPollers: tf-server's calls on completion queues that threads of our own poll (tf-server
// --poll-threads N), instead of gRPC's callback API. gRPC 1.51's callback API runs two threads
// of its own ("nexting" threads) that poll the same epoll set as everyone else and hand each
// completion over, about 6 thread wake-ups per single-update Follow message; they start as soon
// as one callback method is registered. A thread that polls its own queue handles the completion
// where it found it. So every method moves: TerrainService, TerrainAdmin and grpc.health.v1.
//
// Each thread owns one queue, and each method keeps one call requested on every queue; every step
// of a call accepted there (accept, reads, writes, finish, done) completes on that queue, so on
// one thread, beside the housekeeper's visits and answers given later from other threads (a
// reload, an edit applied from the feed, a health change).
#pragma once

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

#include "polled_call.h"

namespace terrain::server {

class CallPollers {
  public:
    // Requests one call of a method on `queue`; the call, once accepted, requests the next one.
    using Acceptor = std::function<void(grpc::ServerCompletionQueue* queue, LiveCalls& live)>;

    // Adds `threads` (> 0) completion queues to `builder`; call before BuildAndStart.
    CallPollers(grpc::ServerBuilder& builder, uint32_t threads);
    // Stop().
    ~CallPollers();
    CallPollers(const CallPollers&) = delete;
    CallPollers& operator=(const CallPollers&) = delete;

    // Serves a method on every queue (before Start).
    void Add(Acceptor acceptor) { acceptors_.push_back(std::move(acceptor)); }
    // Requests every method's first call on every queue, then starts the threads; call once the
    // server is built.
    void Start();
    // Waits for every call on the queues to end, then shuts the queues down, drains them and
    // joins the threads (idempotent). Call after the server's Shutdown has returned: every call
    // then ends by itself.
    void Stop();

  private:
    std::unique_ptr<LiveCalls> live_;
    std::vector<Acceptor> acceptors_;
    std::vector<std::unique_ptr<grpc::ServerCompletionQueue>> queues_;
    std::vector<std::thread> threads_;
    bool stopped_ = false;
};

}  // namespace terrain::server
