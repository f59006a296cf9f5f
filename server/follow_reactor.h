// FollowReactor: one Follow stream's I/O on gRPC's callback API, on raw byte buffers so that a
// message that does not parse ends the stream with INVALID_ARGUMENT (gRPC's own parsing would
// end it as if the client had finished). The answers come from its FollowStream.
//
// Strictly read -> compute -> write -> read, as route_guide's chat: one message in flight, so a
// peer that stops reading holds one answer at most (counted against its pending-answer budget)
// and the stream is cancelled when that answer is not taken within write_timeout_seconds.
#pragma once

#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/codegen/proto_utils.h>  // SerializationTraits for protobuf messages

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "catalogue.h"
#include "client_accounts.h"
#include "follow_stream.h"
#include "housekeeper.h"
#include "metrics.h"
#include "server_config.h"
#include "terrain/v1/terrain.pb.h"

namespace terrain::server {

class FollowReactor final : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>,
                            public Sweepable {
  public:
    // `catalogue`, `config`, `metrics` and `housekeeper` outlive the reactor (the server waits for
    // every stream to end). The stream is already counted in metrics' open streams and in the
    // account's; OnDone uncounts both.
    FollowReactor(grpc::CallbackServerContext* context, const LiveCatalogue& catalogue,
                  const ServerConfig& config, Metrics& metrics, Housekeeper& housekeeper,
                  std::shared_ptr<ClientAccount> account);

    void OnReadDone(bool ok) override;
    void OnWriteDone(bool ok) override;
    void OnCancel() override { cancelled_ = true; }
    void OnDone() override;
    void Sweep(Clock::time_point now) override;

  private:
    // Answers the message in read_buffer_ into write_buffer_; a non-OK status ends the stream.
    [[nodiscard]] grpc::Status Answer();
    // Finishes once, whoever asks first (a reaction or the housekeeper). Call without mu_.
    void End(const grpc::Status& status);
    [[nodiscard]] uint32_t SecondsOpen(Clock::time_point now) const;

    grpc::CallbackServerContext* const context_;
    const ServerConfig& config_;
    Metrics& metrics_;
    Housekeeper& housekeeper_;
    const std::shared_ptr<ClientAccount> account_;
    const Clock::time_point opened_ = Clock::now();

    std::mutex mu_;  // the reactions and the housekeeper's Sweep
    FollowStream stream_;
    v1::FollowRequest request_;
    v1::FollowResponse response_;
    grpc::ByteBuffer read_buffer_, write_buffer_;
    uint64_t held_bytes_ = 0;               // write_buffer_'s share of the pending-answer budget
    Clock::time_point last_message_at_;     // when the last message was read (or the open)
    Clock::time_point write_started_at_{};  // when the answer in flight was written; {} if none
    bool ended_ = false;                    // End was called
    std::atomic<bool> cancelled_{false};    // OnCancel may run beside the other reactions
    std::string end_status_ = "OK";
};

}  // namespace terrain::server
