// ResultQueue: a Follower's results through a thread-safe blocking queue instead of a callback,
// for callers that want them on their own thread.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>

#include "terrain/v1/terrain.pb.h"

namespace terrain::client {

class ResultQueue {
  public:
    using ResultCallback = std::function<void(const v1::EntityResult&)>;  // as Follower's

    // A callback that pushes into this queue; the queue must outlive whoever calls it (destroy
    // the Follower first).
    [[nodiscard]] ResultCallback Callback();
    // A callback that pushes into `queue` and keeps it alive.
    [[nodiscard]] static ResultCallback Callback(std::shared_ptr<ResultQueue> queue);

    void Push(v1::EntityResult result);
    // The oldest result, waiting for one until `deadline`; nullopt when none came by then.
    [[nodiscard]] std::optional<v1::EntityResult> Pop(
        std::chrono::steady_clock::time_point deadline);
    // The oldest result if there is one, without waiting.
    [[nodiscard]] std::optional<v1::EntityResult> TryPop();
    [[nodiscard]] size_t size() const;

  private:
    mutable std::mutex mu_;
    std::condition_variable pushed_;
    std::deque<v1::EntityResult> results_;  // guarded by mu_
};

}  // namespace terrain::client
