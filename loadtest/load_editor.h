// Live edits during a load run (tf-load --edit-every): EditTerrain calls on a thread of their
// own, each applied to the height checker first.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "height_checker.h"
#include "latency_histogram.h"
#include "load_run.h"
#include "terrain/client/terrain_client.h"

namespace terrain::load {

// Live edits during a run: every `every_s` an EditTerrain raising or lowering a disk of 20 mean
// edge lengths at a random place of `box`, each applied to the checker first (so that it knows
// the version before any answer names it).
class Editor {
  public:
    using Clock = std::chrono::steady_clock;

    Editor(const std::string& target, const LoadSpec& spec, const Bounds& box, double edge,
           HeightChecker& checker, Clock::time_point from, Clock::time_point to)
        : spec_(spec), box_(box), edge_(edge), checker_(checker) {
        client::ChannelOptions options;
        options.security = spec.security;
        client_ = std::make_unique<client::TerrainClient>(client::MakeChannel(target, options));
        thread_ = std::thread([this, from, to] { Run(from, to); });
    }
    ~Editor() { Join(); }
    void Join() {
        if (thread_.joinable()) thread_.join();
    }
    // Each edit's version and when its answer came.
    [[nodiscard]] const std::vector<std::pair<uint64_t, Clock::time_point>>& acks() const {
        return acks_;
    }
    [[nodiscard]] const LatencyHistogram& answer() const { return answer_; }
    [[nodiscard]] const std::vector<std::string>& errors() const { return errors_; }
    // Edits sent again under their id after UNAVAILABLE or DEADLINE_EXCEEDED (a replica gone).
    [[nodiscard]] uint64_t retries() const { return retries_; }

  private:
    void Run(Clock::time_point from, Clock::time_point to);
    [[nodiscard]] v1::EditTerrainResponse Send(const v1::EditTerrainRequest& request);

    const LoadSpec& spec_;
    const Bounds box_;
    const double edge_;
    HeightChecker& checker_;
    std::unique_ptr<client::TerrainClient> client_;
    std::vector<std::pair<uint64_t, Clock::time_point>> acks_;
    LatencyHistogram answer_;
    std::vector<std::string> errors_;
    uint64_t retries_ = 0;
    std::thread thread_;
};

}  // namespace terrain::load
