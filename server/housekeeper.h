// Housekeeper: one thread that visits every open stream and call once a period, for what must
// happen when no message arrives: idle sessions expire, idle streams close, answers a peer does
// not take time out. Then it gives freed memory back to the system.
//
// Lifetime: a stream or call Adds itself when it starts and Removes itself in OnDone, before it
// deletes itself. Remove waits while a sweep runs (both hold mu_), so Sweep never sees a deleted
// object. Sweep may call Finish or TryCancel: gRPC runs the reactions they cause (OnDone
// included) on its own threads, never inline, so they cannot deadlock on mu_.
#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <unordered_set>

namespace terrain::server {

class Sweepable {
  public:
    using Clock = std::chrono::steady_clock;
    // Called by the housekeeper's thread, beside the object's own reactions.
    virtual void Sweep(Clock::time_point now) = 0;

  protected:
    ~Sweepable() = default;
};

class Housekeeper {
  public:
    // `after_sweep` runs on the thread after each round, outside the lock.
    Housekeeper(std::chrono::milliseconds period, std::function<void()> after_sweep = {});
    ~Housekeeper();
    Housekeeper(const Housekeeper&) = delete;
    Housekeeper& operator=(const Housekeeper&) = delete;

    void Add(Sweepable* object);
    void Remove(Sweepable* object);
    // Ends the thread (idempotent). Objects still registered are not visited any more.
    void Stop();

  private:
    void Run();

    const std::chrono::milliseconds period_;
    const std::function<void()> after_sweep_;
    std::mutex mu_;
    std::unordered_set<Sweepable*> objects_;  // guarded by mu_
    std::mutex stop_mu_;
    std::condition_variable stop_cv_;
    bool stop_ = false;  // guarded by stop_mu_
    std::thread thread_;
};

// Gives memory that streams and calls freed back to the system (glibc keeps freed heap pages
// otherwise) when enough was freed since the last time: the sessions gauge fell by
// kTrimSessions or the pending answer bytes by kTrimBytes. Call it from the housekeeper.
class MemoryTrimmer {
  public:
    static constexpr int64_t kTrimSessions = 4096;
    static constexpr int64_t kTrimBytes = 16 << 20;
    void Observe(int64_t sessions, int64_t pending_bytes, int64_t open_calls);

  private:
    int64_t high_sessions_ = 0;
    int64_t high_pending_ = 0, high_calls_ = 0;
};

}  // namespace terrain::server
