#include "follow_reactor.h"

#include <spdlog/spdlog.h>

#include <utility>

#include "status_mapping.h"
#include "terrain/text_safety.h"

namespace terrain::server {

FollowReactor::FollowReactor(grpc::CallbackServerContext* context, const LiveCatalogue& catalogue,
                             const ServerConfig& config, Metrics& metrics, Housekeeper& housekeeper,
                             std::shared_ptr<ClientAccount> account)
    : context_(context),
      config_(config),
      metrics_(metrics),
      housekeeper_(housekeeper),
      account_(std::move(account)),
      stream_(catalogue, config, account_),
      last_message_at_(opened_) {
    spdlog::info("follow stream opened: peer={} client={}", context_->peer(),
                 EscapeForMessage(account_->identity()));
    housekeeper_.Add(this);
    StartRead(&read_buffer_);
}

uint32_t FollowReactor::SecondsOpen(Clock::time_point now) const {
    return static_cast<uint32_t>(
        std::chrono::duration_cast<std::chrono::seconds>(now - opened_).count());
}

void FollowReactor::OnReadDone(bool ok) {
    const Clock::time_point now = Clock::now();
    if (!ok) {  // the client finished writing (or the call was cancelled)
        End(cancelled_ ? grpc::Status::CANCELLED : grpc::Status::OK);
        return;
    }
    grpc::Status status;
    {
        std::lock_guard lock(mu_);
        if (ended_) return;
        last_message_at_ = now;
        status = Answer();
        if (status.ok()) write_started_at_ = Clock::now();
    }
    if (!status.ok()) {
        End(status);
        return;
    }
    StartWrite(&write_buffer_);
}

grpc::Status FollowReactor::Answer() {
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
    write_buffer_.Clear();
    if (!grpc::SerializationTraits<v1::FollowResponse>::Serialize(response_, &write_buffer_,
                                                                  &own_buffer)
             .ok()) {
        return {grpc::StatusCode::INTERNAL, "terrain service: cannot serialize an answer"};
    }
    held_bytes_ = write_buffer_.Length();
    refusal = account_->TryHoldAnswer(held_bytes_);
    if (refusal) {
        held_bytes_ = 0;
        AddRetryHint(*context_, *refusal);
        return Refused(*refusal, account_->identity());
    }
    return grpc::Status::OK;
}

void FollowReactor::OnWriteDone(bool ok) {
    const Clock::time_point now = Clock::now();
    {
        std::lock_guard lock(mu_);
        account_->ReleaseAnswer(held_bytes_);
        held_bytes_ = 0;
        write_started_at_ = {};
        if (ok) {
            metrics_.ObserveMessageLatency(now - last_message_at_,
                                           static_cast<uint64_t>(response_.results_size()));
        }
        if (ended_) return;
    }
    if (!ok) {  // the client is gone: nothing more can be delivered
        End(grpc::Status::CANCELLED);
        return;
    }
    StartRead(&read_buffer_);
}

void FollowReactor::Sweep(Clock::time_point now) {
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
        context_->TryCancel();  // the write in flight fails: OnWriteDone ends the stream
    } else if (idle) {
        metrics_.CountRefusal(Limit::kIdleStream);
        End(IdleStream(config_.idle_stream_seconds));
    }
}

void FollowReactor::End(const grpc::Status& status) {
    {
        std::lock_guard lock(mu_);
        if (ended_) return;
        ended_ = true;
        if (!status.ok() && end_status_ == "OK") {
            end_status_ = std::to_string(static_cast<int>(status.error_code())) + " " +
                          status.error_message();
        }
    }
    Finish(status);
}

void FollowReactor::OnDone() {
    housekeeper_.Remove(this);  // no Sweep runs after this
    const FollowStream::Totals& t = stream_.totals();
    const double seconds = std::chrono::duration<double>(Clock::now() - opened_).count();
    spdlog::info(
        "follow stream closed: peer={} client={} seconds={:.1f} messages={} updates={} ok={} "
        "outside={} blocked={} invalid={} tests_per_update={:.2f} released={} expired={} "
        "entities={} peak_entities={} dataset={} terrain_switches={} status=\"{}\"",
        context_->peer(), EscapeForMessage(account_->identity()), seconds, t.messages, t.updates,
        t.by_status[0], t.by_status[1], t.by_status[2], t.by_status[3],
        t.updates == 0 ? 0.0 : static_cast<double>(t.tests) / static_cast<double>(t.updates),
        t.released, t.expired, stream_.entity_count(), t.peak_entities,
        stream_.dataset().empty() ? "-" : stream_.dataset(), t.terrain_switches,
        EscapeForMessage(end_status_));
    if (held_bytes_ != 0) account_->ReleaseAnswer(held_bytes_);
    account_->CloseStream();
    metrics_.CloseStream();
    delete this;
}

}  // namespace terrain::server
