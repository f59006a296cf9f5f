// FollowReactor: one Follow stream. The stream is the session scope: the reactor owns its
// entities' sessions in a plain map, so streams share nothing but the immutable terrain and no
// lock sits on the hot path.
#pragma once

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <utility>

#include "metrics.h"
#include "served_terrain.h"
#include "server_config.h"
#include "terrain/v1/terrain.grpc.pb.h"

namespace terrain::server {

class FollowReactor final : public grpc::ServerBidiReactor<v1::FollowRequest, v1::FollowResponse> {
  public:
    // `served`, `config` and `metrics` outlive the reactor (the server waits for every stream
    // to end). The stream is already counted in metrics' open streams; OnDone uncounts it.
    FollowReactor(const ServedTerrain& served, const ServerConfig& config, Metrics& metrics,
                  std::string peer);

    void OnReadDone(bool ok) override;
    void OnWriteDone(bool ok) override;
    void OnCancel() override { cancelled_ = true; }
    void OnDone() override;

  private:
    using Clock = std::chrono::steady_clock;

    // A session and when its entity was last updated (seconds since the stream opened: four
    // bytes instead of eight, and a stream lives far less than 136 years).
    struct Entity {
        Session session;
        uint32_t last_update_s = 0;
    };

  public:
    // Memory of one entity's session, estimated: the unordered_map node (key, Entity and the
    // next pointer) plus one bucket pointer (load factor <= 1). Allocator overhead not counted.
    static constexpr size_t kSessionBytes =
        sizeof(std::pair<const uint64_t, Entity>) + 2 * sizeof(void*);

  private:
    // Answers request_ into response_; a non-OK status ends the stream.
    [[nodiscard]] grpc::Status Process();
    // Starts a new entity's session on its hint's triangle, when the hint names one of ours.
    void SeedFromHint(const v1::EntityUpdate& update, Session& session) const;
    void ExpireIdle(uint32_t now_s);
    void End(const grpc::Status& status);

    const ServedTerrain& served_;
    const ServerConfig& config_;
    Metrics& metrics_;
    const std::string peer_;
    const Clock::time_point opened_ = Clock::now();

    // Strictly read -> compute -> write -> read, as route_guide's chat: one operation in flight
    // at a time, so the reactor needs no lock.
    v1::FollowRequest request_;
    v1::FollowResponse response_;
    std::unordered_map<uint64_t, Entity> entities_;
    uint32_t last_sweep_s_ = 0;
    std::atomic<bool> cancelled_{false};  // OnCancel may run beside the other reactions
    Clock::time_point read_at_{};         // when the message being answered was read
    size_t reported_sessions_ = 0;        // this stream's share of the terrain_sessions gauge

    // For the close log line.
    uint64_t messages_ = 0, updates_ = 0, tests_ = 0, released_ = 0, expired_ = 0;
    uint64_t by_status_[4] = {0, 0, 0, 0};  // LocateStatus order
    size_t peak_entities_ = 0;
    std::string end_status_ = "OK";
};

}  // namespace terrain::server
