// FollowPollers: Follow streams on completion queues that threads of our own poll, instead of
// gRPC's callback API (tf-server --follow-threads N). gRPC 1.51's callback API hands each
// completion from the thread that polled it to one of its own, about 8 thread wake-ups per
// single-update message on this project's VR room (docs/benchmarks.md); a thread that polls its
// own queue handles the completion where it found it. Unary calls stay on the callback API.
//
// Each thread owns one queue and keeps one Follow call requested on it; every step of a stream
// accepted there (accept, reads, writes, finish, done) completes on that queue, so on one
// thread, beside the housekeeper's visits.
#pragma once

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

namespace terrain::server {

class TerrainServiceImpl;
class LiveCalls;

class FollowPollers {
  public:
    // Adds `threads` (> 0) completion queues to `builder` and serves `service`'s Follow on them;
    // call before BuildAndStart. `service` outlives the pollers.
    FollowPollers(grpc::ServerBuilder& builder, TerrainServiceImpl& service, uint32_t threads);
    // Stop().
    ~FollowPollers();
    FollowPollers(const FollowPollers&) = delete;
    FollowPollers& operator=(const FollowPollers&) = delete;

    // Starts the threads; call once the server is built.
    void Start();
    // Waits for every call on the queues to end, then shuts the queues down, drains them and
    // joins the threads (idempotent). Call after the server's Shutdown has returned: every call
    // then ends by itself.
    void Stop();

  private:
    TerrainServiceImpl& service_;
    std::unique_ptr<LiveCalls> live_;
    std::vector<std::unique_ptr<grpc::ServerCompletionQueue>> queues_;
    std::vector<std::thread> threads_;
    bool stopped_ = false;
};

}  // namespace terrain::server
