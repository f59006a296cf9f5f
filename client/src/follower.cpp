#include "terrain/client/follower.h"

#include <grpcpp/client_context.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

#include "follower_impl.h"
#include "terrain/client/retry_policy.h"
#include "terrain/client/terrain_client.h"

namespace terrain::client {
namespace {

using Clock = std::chrono::steady_clock;

// The destructor's two bounds: for outstanding answers, then for the server to end the stream.
constexpr std::chrono::seconds kCloseWait{2};
// WaitForConnected runs in slices this long, so that the destructor never waits on it for long.
constexpr std::chrono::milliseconds kConnectSlice{100};

}  // namespace

bool IsPermanentStreamError(const grpc::Status& status) {
    return !AdviseRetry(status.error_code(), std::nullopt).retry;
}

Follower::Impl::Impl(std::shared_ptr<grpc::Channel> channel, ResultCallback on_result,
                     ColumnCallback on_columns, FollowerOptions options, ErrorCallback on_error)
    : channel_(std::move(channel)),
      stub_(v1::TerrainService::NewStub(channel_)),
      on_result_(std::move(on_result)),
      on_columns_(std::move(on_columns)),
      on_error_(std::move(on_error)),
      options_(options) {
    stats_.terrain_version = options_.min_terrain_version;
    supervisor_ = std::thread([this] { Supervise(); });
}

Follower::Impl::~Impl() {
    std::vector<WriteOp> ops;
    {
        std::unique_lock lock(mu_);
        changed_.wait_until(lock, Clock::now() + kCloseWait,
                            [this] { return pending_ == 0 || failed_; });
        stopping_ = true;
        queue_.clear();  // no more is written: only WritesDone
        if (stream_ != nullptr) ops.push_back(NextWriteLocked(*stream_));
    }
    changed_.notify_all();
    for (const WriteOp& op : ops) Issue(op);
    supervisor_.join();
    std::unique_lock lock(mu_);
    if (!changed_.wait_until(lock, Clock::now() + kCloseWait, [this] { return open_.empty(); })) {
        // The server does not end the stream: cancel it.
        std::vector<std::shared_ptr<grpc::ClientContext>> contexts;
        for (const Stream* stream : open_) contexts.push_back(stream->context());
        lock.unlock();
        for (const auto& context : contexts) context->TryCancel();
        lock.lock();
    }
    changed_.wait(lock, [this] { return open_.empty(); });
}

Follower::Impl::Message Follower::Impl::NewMessage() const {
    auto message = std::make_shared<Outgoing>();
    if (options_.frame.kind_case() != v1::Frame::KIND_NOT_SET) {
        *message->request.mutable_frame() = options_.frame;
    }
    message->request.set_dataset(options_.dataset);
    return message;
}

void Follower::Impl::Send(std::span<const EntityUpdate> updates) {
    if (updates.empty()) return;
    auto message = NewMessage();
    auto& rows = *message->request.mutable_updates();
    rows.Reserve(static_cast<int>(updates.size()));
    for (const EntityUpdate& u : updates) {
        v1::EntityUpdate& out = *rows.Add();
        out.set_entity_id(u.entity_id);
        out.set_x(u.x);
        out.set_y(u.y);
        out.set_heading(u.heading);
    }
    Enqueue(std::move(message), updates.size());
}

void Follower::Impl::SendColumns(std::span<const uint64_t> entity_ids, std::span<const double> x,
                                 std::span<const double> y, bool with_normals) {
    if (!on_columns_) {
        throw std::invalid_argument(
            "Follower::SendColumns: the follower takes rows (make it with "
            "a ColumnCallback)");
    }
    if (x.size() != entity_ids.size() || y.size() != entity_ids.size()) {
        throw std::invalid_argument("Follower::SendColumns: " + std::to_string(entity_ids.size()) +
                                    " ids, " + std::to_string(x.size()) + " x and " +
                                    std::to_string(y.size()) + " y values");
    }
    if (entity_ids.empty()) return;
    auto message = NewMessage();
    v1::EntityColumns& columns = *message->request.mutable_columns();
    columns.mutable_entity_id()->Add(entity_ids.begin(), entity_ids.end());
    columns.mutable_x()->Add(x.begin(), x.end());
    columns.mutable_y()->Add(y.begin(), y.end());
    columns.set_with_normals(with_normals);
    Enqueue(std::move(message), entity_ids.size());
}

void Follower::Impl::Enqueue(Message message, size_t updates) {
    WriteOp op;
    {
        std::lock_guard lock(mu_);
        v1::FollowRequest& request = message->request;
        if (request.has_columns()) {
            message->sequences.reserve(updates);
            message->entities.reserve(updates);
            for (const uint64_t id : request.columns().entity_id()) {
                Entity& entity = entities_[id];
                message->sequences.push_back(entity.next_sequence++);
                message->entities.push_back(&entity);
            }
        } else {
            for (v1::EntityUpdate& u : *request.mutable_updates()) {
                u.set_sequence(entities_[u.entity_id()].next_sequence++);
            }
        }
        stats_.sent_updates += updates;
        pending_ += updates;
        queue_.push_back(std::move(message));
        if (stream_ != nullptr) op = NextWriteLocked(*stream_);
    }
    Issue(op);
}

void Follower::Impl::Release(std::span<const uint64_t> entity_ids) {
    if (entity_ids.empty()) return;
    WriteOp op;
    {
        std::lock_guard lock(mu_);
        // The newest unwritten message, so the release follows every update sent before it.
        if (queue_.empty()) queue_.push_back(NewMessage());
        v1::FollowRequest& message = queue_.back()->request;
        for (const uint64_t id : entity_ids) {
            message.add_released_entity_ids(id);
            if (auto it = entities_.find(id); it != entities_.end()) {
                it->second.hint.reset();
                it->second.stream = 0;
                it->second.footprint.reset();
                it->second.declare = false;
            }
        }
        if (stream_ != nullptr) op = NextWriteLocked(*stream_);
    }
    Issue(op);
}

void Follower::Impl::DeclareBody(uint64_t entity_id, const v1::Footprint& footprint) {
    auto shared = std::make_shared<const v1::Footprint>(footprint);
    std::lock_guard lock(mu_);
    Entity& entity = entities_[entity_id];
    entity.footprint = std::move(shared);
    entity.declare = true;
}

bool Follower::Impl::Flush(Clock::time_point deadline) {
    std::unique_lock lock(mu_);
    changed_.wait_until(lock, deadline, [this] { return pending_ == 0 || failed_; });
    return pending_ == 0 && !failed_;
}

FollowerStats Follower::Impl::stats() const {
    std::lock_guard lock(mu_);
    return stats_;
}

std::optional<v1::TriangleRef> Follower::Impl::LastHint(uint64_t entity_id) const {
    std::lock_guard lock(mu_);
    const auto it = entities_.find(entity_id);
    if (it == entities_.end()) return std::nullopt;
    return it->second.hint;
}

// Messages are written one at a time, in order; the server answers each with one response, in
// order, so in_flight_.front() is always the message the next response answers.
Follower::Impl::WriteOp Follower::Impl::NextWriteLocked(Stream& stream) {
    if (stream.write_busy || stream.closed || failed_) return {};
    if (!queue_.empty()) {
        Message message = std::move(queue_.front());
        queue_.pop_front();
        if (message->request.has_columns()) {
            PrepareColumnHintsLocked(*message, stream.id);
        } else {
            PrepareHintsLocked(message->request, stream.id);
        }
        message->request.set_min_terrain_version(stats_.terrain_version);
        if (in_flight_.empty()) progress_at_ = Clock::now();  // the answer clock starts here
        in_flight_.push_back(message);
        stream.write_busy = true;
        stream.writing = std::move(message);
        return {&stream, &stream.writing->request, false};
    }
    if (stopping_) {
        stream.write_busy = true;
        stream.closed = true;
        return {&stream, nullptr, true};
    }
    return {};
}

// The server seeds a new session from the hint only when the stream has none for the entity:
// so the hint goes with each entity's first update on a stream (after a reconnect, the first
// re-sent one), and nowhere else. A body's footprint goes there too (a new stream knows no
// bodies), and with the first update written after it was declared.
void Follower::Impl::PrepareHintsLocked(v1::FollowRequest& message, uint64_t stream_id) {
    for (v1::EntityUpdate& update : *message.mutable_updates()) {
        Entity& entity = entities_[update.entity_id()];
        const bool first_on_stream = entity.stream != stream_id;
        if (first_on_stream && entity.hint) {
            *update.mutable_hint() = *entity.hint;
        } else {
            update.clear_hint();
        }
        if (entity.footprint && (first_on_stream || entity.declare)) {
            *update.mutable_footprint() = *entity.footprint;
            entity.declare = false;
        } else {
            update.clear_footprint();
        }
        entity.stream = stream_id;
    }
}

// As PrepareHintsLocked; one pack id per message, so a hint of another terrain than the first
// hint's (a reload between two answers) is left out: the server would refuse it anyway. One
// terrain version per message too: the oldest of its hints' (an older salt is only stricter).
void Follower::Impl::PrepareColumnHintsLocked(Outgoing& message, uint64_t stream_id) {
    v1::EntityColumns& columns = *message.request.mutable_columns();
    columns.clear_hint_triangle();
    columns.clear_hint_pack_id();
    columns.clear_hint_terrain_version();
    bool versioned = false;
    const int rows = columns.entity_id_size();
    for (int i = 0; i < rows; ++i) {
        Entity& entity = *message.entities[static_cast<size_t>(i)];
        if (entity.stream != stream_id && entity.hint) {
            if (columns.hint_triangle_size() == 0) {
                columns.mutable_hint_triangle()->Resize(rows, kNoTriangleColumn);
                columns.set_hint_pack_id(entity.hint->pack_id());
            }
            if (entity.hint->pack_id() == columns.hint_pack_id()) {
                columns.set_hint_triangle(i, entity.hint->triangle());
                const uint64_t version = entity.hint->terrain_version();
                if (!versioned || version < columns.hint_terrain_version()) {
                    columns.set_hint_terrain_version(version);
                    versioned = true;
                }
            }
        }
        entity.stream = stream_id;
    }
}

bool Follower::Impl::ReleaseHoldLocked(Stream& stream) {
    if (stream.hold_removed || stream.write_busy || !stream.closed) return false;
    stream.hold_removed = true;
    return true;
}

void Follower::Impl::Issue(const WriteOp& op) {
    if (op.stream != nullptr) op.stream->Write(op);
}

void Follower::Impl::OnResponse(const v1::FollowResponse& response) {
    bool columnar = response.has_columns();
    {
        std::lock_guard lock(mu_);
        columnar = columnar || (!in_flight_.empty() && in_flight_.front()->request.has_columns());
    }
    if (columnar) {
        OnColumnResponse(response);
        return;
    }
    uint64_t answered_updates = 0;
    std::vector<int> deliver;
    deliver.reserve(static_cast<size_t>(response.results_size()));
    {
        std::lock_guard lock(mu_);
        if (!in_flight_.empty()) {
            answered_updates = in_flight_.front()->updates();
            in_flight_.pop_front();
        }
        for (int i = 0; i < response.results_size(); ++i) {
            const v1::EntityResult& result = response.results(i);
            auto it = entities_.find(result.entity_id());
            if (it == entities_.end() || result.sequence() <= it->second.last_delivered) {
                ++stats_.duplicates_dropped;
                continue;
            }
            it->second.last_delivered = result.sequence();
            if (result.has_triangle()) it->second.hint = result.triangle();
            deliver.push_back(i);
        }
        stats_.terrain_version = std::max(stats_.terrain_version, response.terrain_version());
        outage_since_.reset();
        answered_since_open_ = true;
        progress_at_ = Clock::now();
    }
    // Outside the lock (the callback may Send). Deliveries of one stream never overlap: the next
    // read starts after this returns, and the next stream opens after this one's OnDone.
    if (on_result_) {
        for (const int i : deliver) on_result_(response.results(i));
    }
    {
        std::lock_guard lock(mu_);
        pending_ -= std::min(pending_, answered_updates);
        stats_.answered += deliver.size();
    }
    changed_.notify_all();
}

// A columnar answer: its rows are the message's at in_flight_.front(), whose ids and sequence
// numbers the follower kept.
void Follower::Impl::OnColumnResponse(const v1::FollowResponse& response) {
    const v1::EntityResultColumns& columns = response.columns();
    const v1::GroundColumns& ground = columns.ground();
    Message message;
    std::vector<uint32_t> stale;
    uint64_t delivered = 0;
    grpc::Status mismatch;
    {
        std::lock_guard lock(mu_);
        if (!in_flight_.empty()) {
            message = std::move(in_flight_.front());
            in_flight_.pop_front();
        }
        const int rows = message ? message->request.columns().entity_id_size() : 0;
        // An answer that is not the message's shape cannot be matched to its rows (a server
        // without columns answers a columnar message with no rows): the follower fails, never
        // answering wrongly or dropping the rows silently.
        const bool matches = message != nullptr && message->request.has_columns() &&
                             ground.status_size() == rows && ground.height_size() == rows &&
                             ground.triangle_size() == rows && ground.tests_size() == rows;
        if (matches) {
            for (int i = 0; i < rows; ++i) {
                Entity& entity = *message->entities[static_cast<size_t>(i)];
                const uint64_t sequence = message->sequences[static_cast<size_t>(i)];
                if (sequence <= entity.last_delivered) {
                    stale.push_back(static_cast<uint32_t>(i));
                    continue;
                }
                entity.last_delivered = sequence;
                if (ground.triangle(i) != kNoTriangleColumn) {
                    if (!entity.hint) entity.hint.emplace();
                    entity.hint->set_pack_id(ground.pack_id());
                    entity.hint->set_triangle(ground.triangle(i));
                    entity.hint->set_terrain_version(response.terrain_version());
                }
            }
            delivered = static_cast<uint64_t>(rows) - stale.size();
        }
        stats_.duplicates_dropped += stale.size();
        stats_.terrain_version = std::max(stats_.terrain_version, response.terrain_version());
        outage_since_.reset();
        answered_since_open_ = true;
        progress_at_ = Clock::now();
        if (!matches && !failed_) {
            failed_ = true;
            mismatch = grpc::Status(
                grpc::StatusCode::FAILED_PRECONDITION,
                "terrain follower: an answer with " + std::to_string(ground.status_size()) +
                    " result rows for a message of " + std::to_string(rows) +
                    (message && message->request.has_columns() ? " column" : "") +
                    " rows (a server without columnar Follow?)");
        }
        if (!matches) message.reset();
    }
    if (!mismatch.ok()) {
        changed_.notify_all();
        if (on_error_) on_error_(mismatch);
        return;
    }
    if (message && delivered > 0 && on_columns_) {
        const v1::EntityColumns& sent = message->request.columns();
        const auto rows = static_cast<size_t>(sent.entity_id_size());
        on_columns_(ColumnAnswer{std::span(sent.entity_id().data(), rows), message->sequences,
                                 std::span(sent.x().data(), rows), std::span(sent.y().data(), rows),
                                 columns, stale});
    }
    {
        std::lock_guard lock(mu_);
        if (message) pending_ -= std::min(pending_, message->updates());
        stats_.answered += delivered;
    }
    changed_.notify_all();
}

void Follower::Impl::OnReadFailed(Stream& stream) {
    bool remove_hold = false;
    {
        std::lock_guard lock(mu_);
        stream.closed = true;
        if (stream_ == &stream) stream_ = nullptr;
        remove_hold = ReleaseHoldLocked(stream);
    }
    if (remove_hold) stream.RemoveHold();
}

void Follower::Impl::OnWriteDone(Stream& stream, bool ok) {
    WriteOp op;
    bool remove_hold = false;
    {
        std::lock_guard lock(mu_);
        stream.write_busy = false;
        stream.writing.reset();
        if (!ok) {  // the stream is broken; its read fails too and OnDone tells how
            stream.closed = true;
            if (stream_ == &stream) stream_ = nullptr;
        }
        op = NextWriteLocked(stream);
        remove_hold = ReleaseHoldLocked(stream);
    }
    Issue(op);
    if (remove_hold) stream.RemoveHold();
}

void Follower::Impl::OnDone(Stream* stream, const grpc::Status& status) {
    bool report = false;
    const std::shared_ptr<grpc::ClientContext> stream_context = stream->context();
    {
        std::lock_guard lock(mu_);
        if (stream_ == stream) stream_ = nullptr;
        if (!stopping_ && !failed_) {
            const RetryAdvice advice = AdviseRetry(
                status.error_code(), RetryPushback(stream_context->GetServerTrailingMetadata()));
            if (!advice.retry) {
                failed_ = true;
                report = true;
            } else {
                // Unanswered messages go back to the front of the queue, in their order, for the
                // next stream.
                for (auto it = in_flight_.rbegin(); it != in_flight_.rend(); ++it) {
                    stats_.resent_updates += (*it)->updates();
                    queue_.push_front(std::move(*it));
                }
                in_flight_.clear();
                last_break_ = status;
                pushback_ = advice.wait_at_least;
                if (!outage_since_) outage_since_ = Clock::now();
            }
        }
    }
    // While the stream is still in open_, Close waits: this object outlives the callback.
    if (report && on_error_) on_error_(status);
    // The last touch of this object: once the lock is released with open_ empty, Close may
    // return and the Follower be destroyed, so the notification is sent under the lock.
    std::lock_guard lock(mu_);
    std::erase(open_, stream);
    delete stream;
    changed_.notify_all();
}

void Follower::Impl::Fail(std::unique_lock<std::mutex>& lock, const grpc::Status& status) {
    failed_ = true;
    lock.unlock();
    changed_.notify_all();
    if (on_error_) on_error_(status);
    lock.lock();
}

void Follower::Impl::Supervise() {
    std::unique_lock lock(mu_);
    std::chrono::milliseconds backoff = options_.initial_backoff;
    while (true) {
        // One stream at a time: the next opens once the last is done (its unanswered messages
        // are back in the queue then). Meanwhile, a stream that stops answering (a partitioned
        // replica behind a proxy that keeps the connection open) is cancelled, so that its
        // updates go to another.
        while (!changed_.wait_for(lock, StallCheckPeriod(),
                                  [this] { return stopping_ || failed_ || open_.empty(); })) {
            CancelIfStalledLocked(lock);
        }
        if (stopping_ || failed_) return;
        if (streams_opened_ > 0) {
            if (answered_since_open_) backoff = options_.initial_backoff;
            // The server's pushback (a full server, a rate limit) when it asked for longer.
            const auto wait = std::max(backoff, pushback_);
            pushback_ = std::chrono::milliseconds(0);
            if (changed_.wait_for(lock, wait, [this] { return stopping_; })) return;
            backoff = std::min(backoff * 2, options_.max_backoff);
        }
        if (!OpenStream(lock)) return;
    }
}

std::chrono::milliseconds Follower::Impl::StallCheckPeriod() const {
    if (options_.answer_timeout.count() <= 0) return std::chrono::hours(1);
    return std::max(std::chrono::milliseconds(10), options_.answer_timeout / 4);
}

void Follower::Impl::CancelIfStalledLocked(std::unique_lock<std::mutex>& lock) {
    if (options_.answer_timeout.count() <= 0 || in_flight_.empty() || stream_ == nullptr) return;
    if (Clock::now() - progress_at_ < options_.answer_timeout) return;
    ++stats_.stalls;
    progress_at_ = Clock::now();  // once per timeout, while the cancellation takes effect
    const std::shared_ptr<grpc::ClientContext> context = stream_->context();
    lock.unlock();
    context->TryCancel();  // OnDone requeues the unanswered messages; the loop reconnects
    lock.lock();
}

bool Follower::Impl::OpenStream(std::unique_lock<std::mutex>& lock) {
    // Wait for the channel to connect, in slices, giving up after give_up_after without a
    // working stream.
    while (true) {
        if (stopping_ || failed_) return false;
        if (outage_since_ && Clock::now() - *outage_since_ >= options_.give_up_after) {
            const std::string why =
                last_break_.ok() ? std::string("cannot connect")
                                 : "the last stream ended with " + last_break_.error_message();
            Fail(lock, grpc::Status(grpc::StatusCode::UNAVAILABLE,
                                    "terrain follower: no Follow stream for " +
                                        std::to_string(options_.give_up_after.count()) + " ms (" +
                                        why + ")"));
            return false;
        }
        lock.unlock();
        const bool connected =
            channel_->WaitForConnected(std::chrono::system_clock::now() + kConnectSlice);
        lock.lock();
        if (connected) break;
    }
    if (stopping_ || failed_) return false;
    auto* stream = new Stream(*this, ++streams_opened_);
    if (streams_opened_ > 1) ++stats_.reconnects;
    open_.push_back(stream);
    stream_ = stream;
    answered_since_open_ = false;
    // A stream with nothing to answer counts as working from the start.
    if (queue_.empty()) outage_since_.reset();
    const WriteOp op = NextWriteLocked(*stream);
    lock.unlock();
    // Writes queue until StartCall; after StartCall this thread no longer touches the stream
    // unless a write holds it open (OnDone may delete it at once otherwise).
    Issue(op);
    stream->Start();
    lock.lock();
    return true;
}

Follower::Follower(std::shared_ptr<grpc::Channel> channel, ResultCallback on_result,
                   FollowerOptions options, ErrorCallback on_error)
    : impl_(std::make_unique<Impl>(std::move(channel), std::move(on_result), ColumnCallback{},
                                   options, std::move(on_error))) {}

Follower::Follower(std::shared_ptr<grpc::Channel> channel, ColumnCallback on_columns,
                   FollowerOptions options, ErrorCallback on_error)
    : impl_(std::make_unique<Impl>(std::move(channel), ResultCallback{}, std::move(on_columns),
                                   options, std::move(on_error))) {}

Follower::~Follower() = default;

void Follower::Send(std::span<const EntityUpdate> updates) { impl_->Send(updates); }

void Follower::SendColumns(std::span<const uint64_t> entity_ids, std::span<const double> x,
                           std::span<const double> y, bool with_normals) {
    impl_->SendColumns(entity_ids, x, y, with_normals);
}

void Follower::Release(std::span<const uint64_t> entity_ids) { impl_->Release(entity_ids); }

void Follower::DeclareBody(uint64_t entity_id, const v1::Footprint& footprint) {
    impl_->DeclareBody(entity_id, footprint);
}

bool Follower::Flush(std::chrono::steady_clock::time_point deadline) {
    return impl_->Flush(deadline);
}

FollowerStats Follower::stats() const { return impl_->stats(); }

std::optional<v1::TriangleRef> Follower::LastHint(uint64_t entity_id) const {
    return impl_->LastHint(entity_id);
}

}  // namespace terrain::client
