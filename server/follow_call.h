// FollowCall: one Follow stream's flow of messages, apart from which gRPC API moves them. It
// reads raw byte buffers so that a message that does not parse ends the stream with
// INVALID_ARGUMENT (gRPC's own parsing would end it as if the client had finished), and answers
// from its FollowStream. Two drivers move its bytes: FollowReactor on gRPC's callback API and
// PolledFollowCall on a completion queue that one of our own threads polls
// (polled_terrain_calls.h).
//
// One message read ahead: while answer n is written, message n + 1 is read and answered, so a
// simulation host's stream keeps the server busy instead of waiting for each write. Then reading
// stops until answer n is taken, so a peer that stops reading holds two answers at most (both
// counted against its pending-answer budget), and the stream is cancelled when the one being
// written is not taken within write_timeout_seconds. The stream finishes only once its answers
// are written.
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

// What a driver does for FollowCall. At most one read and one write are in flight; Finish comes
// once, never while a write is in flight. Each completes later, on the driver's thread, by
// ReadDone or WriteDone (a finish needs no answer).
class FollowIo {
  public:
    virtual void StartRead(grpc::ByteBuffer* into) = 0;
    virtual void StartWrite(const grpc::ByteBuffer* bytes) = 0;
    virtual void Finish(const grpc::Status& status) = 0;

  protected:
    ~FollowIo() = default;
};

class FollowCall final : public Sweepable {
  public:
    // `catalogue`, `config`, `metrics` and `housekeeper` outlive the call (the server waits for
    // every stream to end); `context` and `io` outlive it too (its driver owns both). The stream
    // is already counted in metrics' open streams and in the account's; Done uncounts both.
    FollowCall(grpc::ServerContextBase* context, FollowIo& io, const LiveCatalogue& catalogue,
               const ServerConfig& config, Metrics& metrics, Housekeeper& housekeeper,
               std::shared_ptr<ClientAccount> account);
    FollowCall(const FollowCall&) = delete;
    FollowCall& operator=(const FollowCall&) = delete;

    // Starts reading, and the housekeeper's visits. Call once, when the driver can take I/O.
    void Begin();
    void ReadDone(bool ok);
    void WriteDone(bool ok);
    // The peer cancelled the call (may be called beside the other reactions).
    void Cancelled() { cancelled_ = true; }
    // The call is over and no I/O is in flight: logs it, releases what it held. The driver
    // deletes the call afterwards.
    void Done();
    void Sweep(Clock::time_point now) override;

  private:
    // An answer to write: its bytes, its share of the pending-answer budget, and for the latency
    // metric when its message was read and how many results it carries.
    struct Outgoing {
        grpc::ByteBuffer bytes;
        uint64_t held_bytes = 0;
        Clock::time_point read_at{};
        uint64_t results = 0;
    };
    // Answers the message in read_buffer_ into `out`; a non-OK status ends the stream.
    [[nodiscard]] grpc::Status Answer(Outgoing& out);
    // Starts writing outgoing_[writing_] (under mu_; the write itself is started by the caller
    // after unlocking, through the returned buffer).
    [[nodiscard]] grpc::ByteBuffer* BeginWriteLocked(Clock::time_point now);
    // Finishes once, whoever asks first (a reaction or the housekeeper), after the answers in
    // flight are written. Call without mu_.
    void End(const grpc::Status& status);
    [[nodiscard]] uint32_t SecondsOpen(Clock::time_point now) const;

    grpc::ServerContextBase* const context_;
    FollowIo& io_;
    const ServerConfig& config_;
    Metrics& metrics_;
    Housekeeper& housekeeper_;
    const std::shared_ptr<ClientAccount> account_;
    const Clock::time_point opened_ = Clock::now();

    std::mutex mu_;  // the reactions (a read's and a write's may run at once) and Sweep
    FollowStream stream_;
    v1::FollowRequest request_;
    v1::FollowResponse response_;
    grpc::ByteBuffer read_buffer_;
    Outgoing outgoing_[2];                  // the answer being written and the one waiting
    int writing_ = 0;                       // outgoing_[writing_] is in flight when write_busy_
    bool write_busy_ = false;               // a write is in flight
    bool queued_ = false;                   // outgoing_[1 - writing_] waits for it
    bool read_busy_ = false;                // a read is in flight
    Clock::time_point last_message_at_;     // when the last message was read (or the open)
    Clock::time_point write_started_at_{};  // when the answer in flight was written; {} if none
    bool ended_ = false;                    // End was called: no more reads or answers
    bool finished_ = false;                 // Finish was called
    grpc::Status final_status_;             // what End was given, sent once the writes are done
    std::atomic<bool> cancelled_{false};    // Cancelled may run beside the other reactions
    std::string end_status_ = "OK";
};

}  // namespace terrain::server
