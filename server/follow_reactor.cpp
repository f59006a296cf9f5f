#include "follow_reactor.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <utility>

#include "status_mapping.h"

namespace terrain::server {

FollowReactor::FollowReactor(const ServedTerrain& served, const ServerConfig& config,
                             Metrics& metrics, std::string peer)
    : served_(served), config_(config), metrics_(metrics), peer_(std::move(peer)) {
    spdlog::info("follow stream opened: peer={}", peer_);
    StartRead(&request_);
}

void FollowReactor::OnReadDone(bool ok) {
    read_at_ = Clock::now();
    if (!ok) {  // the client finished writing (or the call was cancelled)
        End(cancelled_ ? grpc::Status::CANCELLED : grpc::Status::OK);
        return;
    }
    const grpc::Status status = Process();
    if (!status.ok()) {
        End(status);
        return;
    }
    StartWrite(&response_);
}

void FollowReactor::OnWriteDone(bool ok) {
    if (!ok) {  // the client is gone: nothing more can be delivered
        End(grpc::Status::CANCELLED);
        return;
    }
    metrics_.ObserveMessageLatency(Clock::now() - read_at_,
                                   static_cast<uint64_t>(response_.results_size()));
    StartRead(&request_);
}

void FollowReactor::End(const grpc::Status& status) {
    if (!status.ok()) {
        end_status_ =
            std::to_string(static_cast<int>(status.error_code())) + " " + status.error_message();
    }
    Finish(status);
}

void FollowReactor::OnDone() {
    const double seconds = std::chrono::duration<double>(Clock::now() - opened_).count();
    spdlog::info(
        "follow stream closed: peer={} seconds={:.1f} messages={} updates={} ok={} outside={} "
        "blocked={} invalid={} tests_per_update={:.2f} released={} expired={} entities={} "
        "peak_entities={} status=\"{}\"",
        peer_, seconds, messages_, updates_, by_status_[0], by_status_[1], by_status_[2],
        by_status_[3],
        updates_ == 0 ? 0.0 : static_cast<double>(tests_) / static_cast<double>(updates_),
        released_, expired_, entities_.size(), peak_entities_, end_status_);
    metrics_.AddSessions(-static_cast<int64_t>(reported_sessions_));
    metrics_.CloseStream();
    delete this;
}

grpc::Status FollowReactor::Process() {
    ++messages_;
    response_.Clear();
    const auto& updates = request_.updates();
    if (static_cast<size_t>(updates.size()) > config_.max_batch_updates) {
        return BatchTooLarge("FollowRequest.updates", static_cast<size_t>(updates.size()),
                             config_.max_batch_updates);
    }
    const auto now_s = static_cast<uint32_t>(
        std::chrono::duration_cast<std::chrono::seconds>(Clock::now() - opened_).count());
    ExpireIdle(now_s);

    MessageCounts counts;  // this message's, added to the shared metrics once at the end
    response_.mutable_results()->Reserve(updates.size());
    // In order: an entity updated twice in one message is answered twice, in that order.
    for (const v1::EntityUpdate& update : updates) {
        auto it = entities_.find(update.entity_id());
        if (it == entities_.end()) {
            if (entities_.size() >= config_.max_entities_per_stream) {
                return TooManyEntities(config_.max_entities_per_stream);
            }
            it = entities_.emplace(update.entity_id(), Entity{}).first;
            SeedFromHint(update, it->second.session);
            peak_entities_ = std::max(peak_entities_, entities_.size());
        }
        it->second.last_update_s = now_s;
        const LocateResult located = served_.Follow(it->second.session, {update.x(), update.y()});

        v1::EntityResult& result = *response_.add_results();
        result.set_entity_id(update.entity_id());
        result.set_sequence(update.sequence());
        FillGround(served_, located, result, &it->second.session);
        v1::Point2& position = *result.mutable_position();
        const bool moved = located.status == LocateStatus::kBlocked;
        position.set_x(moved ? located.position.x : update.x());
        position.set_y(moved ? located.position.y : update.y());

        ++counts.by_status[static_cast<size_t>(located.status)];
        counts.tests += located.cost.triangle_tests;
    }
    counts.updates = static_cast<uint64_t>(updates.size());
    for (const uint64_t id : request_.released_entity_ids()) released_ += entities_.erase(id);

    for (size_t i = 0; i < counts.by_status.size(); ++i) by_status_[i] += counts.by_status[i];
    tests_ += counts.tests;
    updates_ += counts.updates;
    counts.session_delta =
        static_cast<int64_t>(entities_.size()) - static_cast<int64_t>(reported_sessions_);
    reported_sessions_ = entities_.size();
    metrics_.AddFollowMessage(counts);
    return grpc::Status::OK;
}

void FollowReactor::SeedFromHint(const v1::EntityUpdate& update, Session& session) const {
    if (!update.has_hint()) return;
    const v1::TriangleRef& hint = update.hint();
    const TriangleMesh& mesh = served_.terrain.mesh;
    if (hint.pack_id() != served_.pack_id || hint.triangle() >= mesh.triangle_count()) return;
    // A session on the triangle through the public API: locate its centroid from scratch. The
    // check that the centroid landed on the hinted triangle also rejects padding triangles.
    int64_t sx = 0, sy = 0;
    for (int i = 0; i < 3; ++i) {
        sx += mesh.corner(hint.triangle(), i).x;
        sy += mesh.corner(hint.triangle(), i).y;
    }
    const Vec2 centroid =
        mesh.frame().ToWorld(static_cast<double>(sx) / 3.0, static_cast<double>(sy) / 3.0);
    Session seed;
    const LocateResult located = served_.locator->Follow(seed, centroid);
    if (located.status == LocateStatus::kOk && located.triangle == hint.triangle()) {
        session = seed;
    }
}

void FollowReactor::ExpireIdle(uint32_t now_s) {
    const uint32_t idle = config_.idle_session_seconds;
    // A sweep walks every entity, so it runs at most every quarter of the idle time.
    if (idle == 0 || now_s - last_sweep_s_ < std::max(idle / 4, 1u)) return;
    last_sweep_s_ = now_s;
    // Whole seconds: an entity updated at 0.99 s has last_update_s 0, so `>= idle` could drop it
    // after 10 ms. `> idle` keeps every session at least its idle time (at most a second more).
    expired_ += std::erase_if(
        entities_, [&](const auto& entry) { return now_s - entry.second.last_update_s > idle; });
}

}  // namespace terrain::server
