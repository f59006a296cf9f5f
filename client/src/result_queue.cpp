#include "terrain/client/result_queue.h"

#include <utility>

namespace terrain::client {

ResultQueue::ResultCallback ResultQueue::Callback() {
    return [this](const v1::EntityResult& result) { Push(result); };
}

ResultQueue::ResultCallback ResultQueue::Callback(std::shared_ptr<ResultQueue> queue) {
    return [queue = std::move(queue)](const v1::EntityResult& result) { queue->Push(result); };
}

void ResultQueue::Push(v1::EntityResult result) {
    {
        std::lock_guard lock(mu_);
        results_.push_back(std::move(result));
    }
    pushed_.notify_one();
}

std::optional<v1::EntityResult> ResultQueue::Pop(std::chrono::steady_clock::time_point deadline) {
    std::unique_lock lock(mu_);
    if (!pushed_.wait_until(lock, deadline, [this] { return !results_.empty(); })) {
        return std::nullopt;
    }
    v1::EntityResult result = std::move(results_.front());
    results_.pop_front();
    return result;
}

std::optional<v1::EntityResult> ResultQueue::TryPop() {
    std::lock_guard lock(mu_);
    if (results_.empty()) return std::nullopt;
    v1::EntityResult result = std::move(results_.front());
    results_.pop_front();
    return result;
}

size_t ResultQueue::size() const {
    std::lock_guard lock(mu_);
    return results_.size();
}

}  // namespace terrain::client
