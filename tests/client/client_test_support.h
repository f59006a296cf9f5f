// What the client tests share: a small terrain served by in-process tf-servers on loopback ports,
// the brute-force oracle over it, and a collector of Follower results.
#pragma once

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "server.h"
#include "terrain/client/follower.h"
#include "terrain/locator.h"

namespace terrain::client::testing {

inline constexpr uint32_t kMaxBatch = 500;
inline constexpr uint32_t kMaxEntities = 64;

// 40 x 30 cells of 10 m far east and north (as a UTM terrain), served with nas; built once.
[[nodiscard]] std::shared_ptr<const server::ServedTerrain> SharedTerrain();
// The brute-force oracle over SharedTerrain().
[[nodiscard]] const Locator& Oracle();
// SharedTerrain()'s bounds shrunk by `margin` on every side.
[[nodiscard]] Bounds Inner(double margin = 1.0);

// A tf-server in-process on 127.0.0.1:`port` (0: any free port) serving SharedTerrain(), with
// max_batch_updates = kMaxBatch and max_entities_per_stream = kMaxEntities.
[[nodiscard]] std::unique_ptr<server::RunningServer> StartServer(int port = 0);
// The same with `config`'s other settings (its address, batch and entity limits are replaced).
[[nodiscard]] std::unique_ptr<server::RunningServer> StartServer(server::ServerConfig config,
                                                                 int port = 0);
// A loopback port nothing listens on right now.
[[nodiscard]] int FreePort();
[[nodiscard]] std::string Target(int port);

// A TCP forwarder on a loopback port to 127.0.0.1:`target_port` that holds every chunk it reads,
// either way, for `delay` before passing it on: a link with a round trip of about 2 x delay.
class SlowLink {
  public:
    SlowLink(int target_port, std::chrono::milliseconds delay);
    ~SlowLink();
    SlowLink(const SlowLink&) = delete;
    SlowLink& operator=(const SlowLink&) = delete;
    [[nodiscard]] int port() const { return port_; }

  private:
    void Accept();
    void Pipe(int from, int to);

    int target_port_;
    std::chrono::milliseconds delay_;
    int listener_ = -1;
    int port_ = 0;
    std::atomic<bool> stopping_{false};
    std::mutex mu_;
    std::vector<int> sockets_;
    std::vector<std::thread> threads_;
    std::thread acceptor_;
};

// Results by entity, in delivery order; thread-safe.
class Collector {
  public:
    [[nodiscard]] Follower::ResultCallback Callback();
    [[nodiscard]] std::map<uint64_t, std::vector<v1::EntityResult>> Results() const;

  private:
    mutable std::mutex mu_;
    std::map<uint64_t, std::vector<v1::EntityResult>> results_;
};

// Expects `results` to hold exactly one result per position of `walk`, in order (sequences
// 1, 2, ...), each at that position with the oracle's status, triangle and height. Returns the
// number of failures.
int ExpectWalkAnswered(const std::vector<v1::EntityResult>& results, const std::vector<Vec2>& walk,
                       const std::string& label);

}  // namespace terrain::client::testing
