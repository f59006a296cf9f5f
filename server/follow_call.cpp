#include "follow_call.h"

#include <spdlog/spdlog.h>

#include <utility>

#include "status_mapping.h"
#include "terrain/text_safety.h"

namespace terrain::server {

FollowCall::FollowCall(grpc::ServerContextBase* context, FollowIo& io,
                       const LiveCatalogue& catalogue, const ServerConfig& config, Metrics& metrics,
                       Housekeeper& housekeeper, std::shared_ptr<ClientAccount> account)
    : context_(context),
      io_(io),
      config_(config),
      metrics_(metrics),
      housekeeper_(housekeeper),
      account_(std::move(account)),
      stream_(catalogue, config, account_),
      last_message_at_(opened_) {}

void FollowCall::Begin() {
    spdlog::info("follow stream opened: peer={} client={}", context_->peer(),
                 EscapeForMessage(account_->identity()));
    housekeeper_.Add(this);
    {
        std::lock_guard lock(mu_);
        read_busy_ = true;
    }
    io_.StartRead(&read_buffer_);
}

uint32_t FollowCall::SecondsOpen(Clock::time_point now) const {
    return static_cast<uint32_t>(
        std::chrono::duration_cast<std::chrono::seconds>(now - opened_).count());
}

void FollowCall::ReadDone(bool ok) {
    const Clock::time_point now = Clock::now();
    if (!ok) {  // the client finished writing (or the call was cancelled)
        {
            std::lock_guard lock(mu_);
            read_busy_ = false;
        }
        End(cancelled_ ? grpc::Status::CANCELLED : grpc::Status::OK);
        return;
    }
    grpc::Status status;
    grpc::ByteBuffer* write = nullptr;
    bool read_more = false;
    {
        std::lock_guard lock(mu_);
        read_busy_ = false;
        if (ended_) return;
        last_message_at_ = now;
        // Into the free buffer: the one to write now, or the one to wait behind the write in
        // flight (then no read starts until that write is taken).
        Outgoing& out = outgoing_[write_busy_ ? 1 - writing_ : writing_];
        status = Answer(out);
        if (status.ok()) {
            out.read_at = now;
            if (write_busy_) {
                queued_ = true;
            } else {
                write = BeginWriteLocked(Clock::now());
                read_busy_ = read_more = true;
            }
        }
    }
    if (!status.ok()) {
        End(status);
        return;
    }
    if (write != nullptr) io_.StartWrite(write);
    if (read_more) io_.StartRead(&read_buffer_);
}

grpc::ByteBuffer* FollowCall::BeginWriteLocked(Clock::time_point now) {
    write_busy_ = true;
    write_started_at_ = now;
    return &outgoing_[writing_].bytes;
}

grpc::Status FollowCall::Answer(Outgoing& out) {
    const size_t bytes = read_buffer_.Length();
    if (!grpc::SerializationTraits<v1::FollowRequest>::Deserialize(&read_buffer_, &request_).ok()) {
        metrics_.CountUnparsable();
        return Unparsable("terrain.v1.FollowRequest", bytes);
    }
    MessageCounts counts;  // this message's, added to the shared metrics once at the end
    std::optional<Refusal> refusal;
    grpc::Status status =
        stream_.Process(request_, response_, SecondsOpen(last_message_at_), counts, refusal);
    if (refusal) AddRetryHint(*context_, *refusal);
    if (!status.ok()) return status;
    metrics_.AddFollowMessage(counts);
    bool own_buffer = false;
    out.bytes.Clear();
    if (!grpc::SerializationTraits<v1::FollowResponse>::Serialize(response_, &out.bytes,
                                                                  &own_buffer)
             .ok()) {
        return {grpc::StatusCode::INTERNAL, "terrain service: cannot serialize an answer"};
    }
    out.results = counts.updates;
    out.held_bytes = out.bytes.Length();
    refusal = account_->TryHoldAnswer(out.held_bytes);
    if (refusal) {
        out.held_bytes = 0;
        AddRetryHint(*context_, *refusal);
        return Refused(*refusal, account_->identity());
    }
    return grpc::Status::OK;
}

void FollowCall::WriteDone(bool ok) {
    const Clock::time_point now = Clock::now();
    grpc::ByteBuffer* write = nullptr;
    bool read_more = false, finish = false, lost = false;
    {
        std::lock_guard lock(mu_);
        Outgoing& done = outgoing_[writing_];
        account_->ReleaseAnswer(done.held_bytes);
        done.held_bytes = 0;
        if (ok) metrics_.ObserveMessageLatency(now - done.read_at, done.results);
        write_busy_ = false;
        write_started_at_ = {};
        if (!ok) {
            // The client is gone: nothing more can be delivered, the waiting answer neither.
            if (queued_) {
                account_->ReleaseAnswer(outgoing_[1 - writing_].held_bytes);
                outgoing_[1 - writing_].held_bytes = 0;
                queued_ = false;
            }
            lost = !ended_;
        } else if (queued_) {
            writing_ = 1 - writing_;
            queued_ = false;
            write = BeginWriteLocked(now);
            if (!ended_ && !read_busy_) read_busy_ = read_more = true;
        }
        // An ended stream finishes once its last answer is written.
        if (ended_ && !write_busy_ && !finished_) finish = finished_ = true;
    }
    if (lost) {
        End(grpc::Status::CANCELLED);
        return;
    }
    if (write != nullptr) io_.StartWrite(write);
    if (read_more) io_.StartRead(&read_buffer_);
    if (finish) io_.Finish(final_status_);
}

void FollowCall::Sweep(Clock::time_point now) {
    bool stalled = false;  // the peer stopped reading: an answer waits past the write timeout
    bool idle = false;     // the peer sent nothing for idle_stream_seconds
    {
        std::lock_guard lock(mu_);
        if (ended_) return;
        stream_.ExpireIdle(SecondsOpen(now));
        if (write_started_at_ != Clock::time_point{}) {
            stalled = now - write_started_at_ > std::chrono::seconds(config_.write_timeout_seconds);
            if (stalled) end_status_ = "write timeout: the peer does not read its answers";
        } else {
            idle = config_.idle_stream_seconds != 0 &&
                   now - last_message_at_ > std::chrono::seconds(config_.idle_stream_seconds);
        }
    }
    // Outside mu_: the reactions these cause run on gRPC's threads and take mu_.
    if (stalled) {
        metrics_.CountRefusal(Limit::kWriteTimeout);
        context_->TryCancel();  // the write in flight fails: WriteDone ends the stream
    } else if (idle) {
        metrics_.CountRefusal(Limit::kIdleStream);
        End(IdleStream(config_.idle_stream_seconds));
    }
}

void FollowCall::End(const grpc::Status& status) {
    {
        std::lock_guard lock(mu_);
        if (ended_) return;
        ended_ = true;
        final_status_ = status;
        if (!status.ok() && end_status_ == "OK") {
            end_status_ = std::to_string(static_cast<int>(status.error_code())) + " " +
                          status.error_message();
        }
        // The answers already computed go out first (nothing accepted is lost): WriteDone
        // finishes after the last one.
        if (write_busy_ || finished_) return;
        finished_ = true;
    }
    io_.Finish(status);
}

void FollowCall::Done() {
    housekeeper_.Remove(this);  // no Sweep runs after this
    const FollowStream::Totals& t = stream_.totals();
    const double seconds = std::chrono::duration<double>(Clock::now() - opened_).count();
    spdlog::info(
        "follow stream closed: peer={} client={} seconds={:.1f} messages={} updates={} ok={} "
        "outside={} blocked={} invalid={} nodata={} tests_per_update={:.2f} released={} expired={} "
        "entities={} peak_entities={} dataset={} terrain_switches={} edit_switches={} "
        "sessions_edited={} stale_hints={} body_updates={} status=\"{}\"",
        context_->peer(), EscapeForMessage(account_->identity()), seconds, t.messages, t.updates,
        t.results[v1::LOCATE_STATUS_OK], t.results[v1::LOCATE_STATUS_OUTSIDE],
        t.results[v1::LOCATE_STATUS_BLOCKED], t.results[v1::LOCATE_STATUS_INVALID_POSITION],
        t.results[v1::LOCATE_STATUS_NODATA],
        t.updates == 0 ? 0.0 : static_cast<double>(t.tests) / static_cast<double>(t.updates),
        t.released, t.expired, stream_.entity_count(), t.peak_entities,
        stream_.dataset().empty() ? "-" : stream_.dataset(), t.terrain_switches, t.edit_switches,
        t.sessions_edited, t.stale_hints, t.body_updates, EscapeForMessage(end_status_));
    for (const Outgoing& out : outgoing_) {
        if (out.held_bytes != 0) account_->ReleaseAnswer(out.held_bytes);
    }
    account_->CloseStream();
    metrics_.CloseStream();
    // Every stream ends through End, unless gRPC cancelled it before a reaction ran.
    metrics_.Handled(Rpc::kFollow, ended_ && !(cancelled_ && final_status_.ok())
                                       ? final_status_.error_code()
                                       : grpc::StatusCode::CANCELLED);
}

}  // namespace terrain::server
