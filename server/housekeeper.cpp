#include "housekeeper.h"

#include <malloc.h>

#include <algorithm>
#include <utility>

namespace terrain::server {

Housekeeper::Housekeeper(std::chrono::milliseconds period, std::function<void()> after_sweep)
    : period_(period), after_sweep_(std::move(after_sweep)), thread_([this] { Run(); }) {}

Housekeeper::~Housekeeper() {
    Stop();
    // The last Remove ran on a gRPC thread, ordered before this by the server's shutdown through
    // gRPC's own (uninstrumented) locks; taking mu_ makes that order visible to TSan too.
    std::lock_guard lock(mu_);
    objects_.clear();
}

void Housekeeper::Add(Sweepable* object) {
    std::lock_guard lock(mu_);
    objects_.insert(object);
}

void Housekeeper::Remove(Sweepable* object) {
    std::lock_guard lock(mu_);
    objects_.erase(object);
}

void Housekeeper::Stop() {
    {
        std::lock_guard lock(stop_mu_);
        stop_ = true;
    }
    stop_cv_.notify_all();
    if (thread_.joinable()) thread_.join();
}

void Housekeeper::Run() {
    std::unique_lock stop_lock(stop_mu_);
    while (!stop_cv_.wait_for(stop_lock, period_, [this] { return stop_; })) {
        stop_lock.unlock();
        {
            std::lock_guard lock(mu_);
            const auto now = Sweepable::Clock::now();
            for (Sweepable* object : objects_) object->Sweep(now);
        }
        if (after_sweep_) after_sweep_();
        stop_lock.lock();
    }
}

void MemoryTrimmer::Observe(int64_t sessions, int64_t pending_bytes, int64_t open_calls) {
    high_sessions_ = std::max(high_sessions_, sessions);
    high_pending_ = std::max(high_pending_, pending_bytes);
    high_calls_ = std::max(high_calls_, open_calls);
    const bool sessions_went = high_sessions_ - sessions >= kTrimSessions;
    const bool answers_went = high_pending_ - pending_bytes >= kTrimBytes;
    // Every stream or call gone: whatever they allocated is free now.
    const bool all_closed = open_calls == 0 && high_calls_ > 0;
    if (!sessions_went && !answers_went && !all_closed) return;
    malloc_trim(0);
    high_sessions_ = sessions;
    high_pending_ = pending_bytes;
    high_calls_ = open_calls;
}

}  // namespace terrain::server
