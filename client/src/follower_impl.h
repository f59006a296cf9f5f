// Follower's insides: Impl (the state, under one mutex) and Stream (one Follow call's reactor).
// Private to terrain_client.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <thread>
#include <unordered_map>
#include <vector>

#include "terrain/client/follower.h"
#include "terrain/v1/terrain.grpc.pb.h"

namespace terrain::client {

// The follower's state. Every member below mu_ is guarded by it; user callbacks and gRPC
// operations (StartWrite, StartCall, RemoveHold) are always called without it.
class Follower::Impl {
  public:
    using Clock = std::chrono::steady_clock;

    Impl(std::shared_ptr<grpc::Channel> channel, ResultCallback on_result,
         ColumnCallback on_columns, FollowerOptions options, ErrorCallback on_error);
    ~Impl();

    void Send(std::span<const EntityUpdate> updates);
    void SendColumns(std::span<const uint64_t> entity_ids, std::span<const double> x,
                     std::span<const double> y, bool with_normals);
    void Release(std::span<const uint64_t> entity_ids);
    void DeclareBody(uint64_t entity_id, const v1::Footprint& footprint);
    bool Flush(Clock::time_point deadline);
    // How often the supervisor looks for a stalled stream, and the look itself.
    [[nodiscard]] std::chrono::milliseconds StallCheckPeriod() const;
    void CancelIfStalledLocked(std::unique_lock<std::mutex>& lock);
    FollowerStats stats() const;
    std::optional<v1::TriangleRef> LastHint(uint64_t entity_id) const;

  private:
    class Stream;
    struct Outgoing;
    using Message = std::shared_ptr<Outgoing>;
    // An empty message carrying the options' frame and dataset.
    [[nodiscard]] Message NewMessage() const;
    // Queues `message` (its updates numbered) and starts writing it if it can.
    void Enqueue(Message message, size_t updates);
    struct Entity {
        uint64_t next_sequence = 1;
        uint64_t last_delivered = 0;  // sequence of the last result delivered; 0: none yet
        std::optional<v1::TriangleRef> hint;
        uint64_t stream = 0;  // the stream this entity's last written update went on
        // A body's footprint, and whether its next written update must carry it (declared or
        // re-declared since); it goes again with the first update on every new stream.
        std::shared_ptr<const v1::Footprint> footprint;
        bool declare = false;
    };
    // A request and, for a columnar one, its rows' sequence numbers (the wire does not carry
    // them: the answer's rows are the request's).
    struct Outgoing {
        v1::FollowRequest request;
        std::vector<uint64_t> sequences;
        // A columnar one's entities, row by row (entities_ never erases one: the pointers stay
        // valid), so that hints and answers find them without a lookup.
        std::vector<Entity*> entities;
        [[nodiscard]] uint64_t updates() const {
            return static_cast<uint64_t>(request.has_columns() ? request.columns().entity_id_size()
                                                               : request.updates_size());
        }
    };
    // One write to start once the lock is released: a message, or WritesDone.
    struct WriteOp {
        Stream* stream = nullptr;  // null: nothing to write
        const v1::FollowRequest* message = nullptr;
        bool writes_done = false;
    };

    // Reactions of a Stream.
    void OnResponse(const v1::FollowResponse& response);
    void OnColumnResponse(const v1::FollowResponse& response);
    void OnReadFailed(Stream& stream);
    void OnWriteDone(Stream& stream, bool ok);
    void OnDone(Stream* stream, const grpc::Status& status);

    [[nodiscard]] WriteOp NextWriteLocked(Stream& stream);
    void PrepareHintsLocked(v1::FollowRequest& message, uint64_t stream_id);
    void PrepareColumnHintsLocked(Outgoing& message, uint64_t stream_id);
    [[nodiscard]] bool ReleaseHoldLocked(Stream& stream);
    void Issue(const WriteOp& op);
    void Supervise();
    // Connects and opens a stream; false when stopping, failed or given up.
    bool OpenStream(std::unique_lock<std::mutex>& lock);
    void Fail(std::unique_lock<std::mutex>& lock, const grpc::Status& status);

    const std::shared_ptr<grpc::Channel> channel_;
    const std::unique_ptr<v1::TerrainService::Stub> stub_;
    const ResultCallback on_result_;
    const ColumnCallback on_columns_;
    const ErrorCallback on_error_;
    const FollowerOptions options_;

    mutable std::mutex mu_;
    std::condition_variable changed_;  // answers, stream ends, failure, stopping
    std::unordered_map<uint64_t, Entity> entities_;
    std::deque<Message> queue_;      // not yet written on the current stream, in send order
    std::deque<Message> in_flight_;  // written on the current stream, unanswered, in order
    // When the stream last made progress: a response, or a write into an empty in_flight_.
    Clock::time_point progress_at_ = Clock::now();
    uint64_t pending_ = 0;       // updates sent and not yet answered
    Stream* stream_ = nullptr;   // the stream taking writes; null while there is none
    std::vector<Stream*> open_;  // every stream not yet done (stream_ and dying ones)
    uint64_t streams_opened_ = 0;
    std::optional<Clock::time_point> outage_since_ = Clock::now();  // no working stream since
    bool answered_since_open_ = false;  // the current stream has answered: reset the backoff
    bool stopping_ = false;
    bool failed_ = false;
    grpc::Status last_break_;                // how the last stream ended
    std::chrono::milliseconds pushback_{0};  // the server's wait before the next stream
    FollowerStats stats_;

    std::thread supervisor_;  // opens streams and reconnects; last, started last
};

// One Follow call; its public fields are guarded by the Impl's mu_. The hold (AddHold before
// StartCall) keeps OnDone away while writes may still be started from outside the reactions
// (Send, on the caller's thread); it is removed once the stream takes no more writes and none is
// in flight.
class Follower::Impl::Stream final
    : public grpc::ClientBidiReactor<v1::FollowRequest, v1::FollowResponse> {
  public:
    Stream(Impl& impl, uint64_t stream_id) : id(stream_id), impl_(impl) {
        impl_.stub_->async()->Follow(context_.get(), this);
        AddHold();
    }
    void Start() {
        StartRead(&response_);
        StartCall();
    }
    void Write(const WriteOp& op) {
        if (op.writes_done) {
            StartWritesDone();
        } else {
            StartWrite(op.message);
        }
    }
    // Shared so that the destructor can cancel the call without holding mu_ while OnDone may
    // delete the stream: the context outlives the call either way.
    [[nodiscard]] std::shared_ptr<grpc::ClientContext> context() const { return context_; }

    void OnReadDone(bool ok) override {
        if (!ok) {
            impl_.OnReadFailed(*this);
            return;
        }
        impl_.OnResponse(response_);
        StartRead(&response_);
    }
    void OnWriteDone(bool ok) override { impl_.OnWriteDone(*this, ok); }
    void OnWritesDoneDone(bool ok) override { impl_.OnWriteDone(*this, ok); }
    void OnDone(const grpc::Status& status) override { impl_.OnDone(this, status); }

    const uint64_t id;
    Message writing;          // the message being written, kept alive until OnWriteDone
    bool write_busy = false;  // a write or WritesDone is in flight
    bool closed = false;      // takes no more writes (broken, or WritesDone sent)
    bool hold_removed = false;

  private:
    Impl& impl_;
    const std::shared_ptr<grpc::ClientContext> context_ = std::make_shared<grpc::ClientContext>();
    v1::FollowResponse response_;
};

}  // namespace terrain::client
