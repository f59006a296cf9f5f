#include "follow_stream.h"

#include <algorithm>

#include "frames.h"
#include "status_mapping.h"

namespace terrain::server {

FollowStream::FollowStream(const LiveCatalogue& catalogue, const ServerConfig& config,
                           std::shared_ptr<ClientAccount> account)
    : catalogue_(catalogue), config_(config), account_(std::move(account)) {}

grpc::Status FollowStream::ResolveTerrain(const v1::FollowRequest& request) {
    const std::shared_ptr<const Catalogue> catalogue = catalogue_.Get();
    if (served_ && !request.dataset().empty() && request.dataset() != dataset_) {
        return {grpc::StatusCode::INVALID_ARGUMENT,
                "FollowRequest.dataset: this stream's dataset is '" + dataset_ +
                    "' (set by its first request); open another stream for another dataset"};
    }
    // The first request names the stream's dataset; kept only once it is one (a log line
    // prints it).
    const std::string& wanted = served_                     ? dataset_
                                : request.dataset().empty() ? catalogue->default_name
                                                            : request.dataset();
    std::shared_ptr<const ServedTerrain> current;
    if (grpc::Status status = catalogue->Lookup(wanted, "FollowRequest.dataset", current);
        !status.ok()) {
        return status;
    }
    if (!served_) dataset_ = wanted;
    if (served_ && current != served_) {
        // A reload replaced the terrain: the sessions' triangles belong to the old mesh, so each
        // entity is located afresh on the new one at its next update.
        for (auto& [id, entity] : entities_) entity.session = Session{};
        ++totals_.terrain_switches;
    }
    served_ = std::move(current);
    return grpc::Status::OK;
}

FollowStream::~FollowStream() { account_->ReleaseSessions(entities_.size()); }

grpc::Status FollowStream::Process(const v1::FollowRequest& request, v1::FollowResponse& response,
                                   uint32_t now_s, MessageCounts& counts,
                                   std::optional<Refusal>& refusal) {
    ++totals_.messages;
    response.Clear();
    const auto& updates = request.updates();
    const auto count = static_cast<size_t>(updates.size());
    if (count > config_.max_batch_updates) {
        return BatchTooLarge("FollowRequest.updates", count, config_.max_batch_updates);
    }
    // The terrain and the frame before any update: if either cannot be served, no update is.
    if (grpc::Status status = ResolveTerrain(request); !status.ok()) return status;
    const ServedTerrain& served = *served_;
    // A frame that cannot be served ends the stream, so the stream may take it at once.
    if (request.has_frame()) frame_ = ToFrameSpec(request.frame());
    const geo::FrameTransform* frame = nullptr;
    if (!frame_.is_source()) {
        if (grpc::Status status = ResolveFrame(served, frame_, "FollowRequest.frame", frame);
            !status.ok()) {
            return status;
        }
    }
    if (count > 0) {
        refusal = account_->TryUpdates(count);
        if (refusal) return Refused(*refusal, account_->identity());
    }
    ExpireIdle(now_s);

    // The message's positions in the source CRS, converted in one PROJ call; in the source
    // frame (or one equivalent to it) they are the updates' own.
    const bool convert = frame != nullptr && !frame->identity();
    if (convert) {
        positions_.clear();
        for (const v1::EntityUpdate& u : updates) positions_.push_back({u.x(), u.y()});
        frame->ToSource(positions_);
    }
    const double height_offset = frame != nullptr ? frame->height_offset() : 0;

    response.mutable_results()->Reserve(updates.size());
    // In order: an entity updated twice in one message is answered twice, in that order.
    for (int i = 0; i < updates.size(); ++i) {
        const v1::EntityUpdate& update = updates[i];
        auto it = entities_.find(update.entity_id());
        if (it == entities_.end()) {
            if (entities_.size() >= config_.max_entities_per_stream) {
                return TooManyEntities(config_.max_entities_per_stream);
            }
            refusal = account_->TryAddSessions(1);
            if (refusal) return Refused(*refusal, account_->identity());
            it = entities_.emplace(update.entity_id(), Entity{}).first;
            SeedFromHint(update, it->second.session);
            totals_.peak_entities = std::max(totals_.peak_entities, entities_.size());
        }
        it->second.last_update_s = now_s;
        const Vec2 p = convert ? positions_[static_cast<size_t>(i)] : Vec2{update.x(), update.y()};
        const LocateResult located = served.Follow(it->second.session, p);

        v1::EntityResult& result = *response.add_results();
        result.set_entity_id(update.entity_id());
        result.set_sequence(update.sequence());
        FillGround(served, located, result, &it->second.session, height_offset);
        // The queried position as the client gave it, or where a blocked move stopped (in the
        // stream's frame).
        Vec2 at{update.x(), update.y()};
        if (located.status == LocateStatus::kBlocked) {
            at = frame != nullptr ? frame->FromSource(located.position) : located.position;
        }
        v1::Point2& position = *result.mutable_position();
        position.set_x(at.x);
        position.set_y(at.y);

        ++counts.by_status[static_cast<size_t>(located.status)];
        counts.tests += located.cost.triangle_tests;
    }
    counts.updates += count;
    for (const uint64_t id : request.released_entity_ids()) {
        if (entities_.erase(id) != 0) {
            account_->ReleaseSessions(1);
            ++totals_.released;
        }
    }

    for (size_t i = 0; i < counts.by_status.size(); ++i) {
        totals_.by_status[i] += counts.by_status[i];
    }
    totals_.tests += counts.tests;
    totals_.updates += count;
    return grpc::Status::OK;
}

template <typename Predicate>
size_t FollowStream::EraseIf(Predicate drop) {
    const size_t erased = std::erase_if(entities_, drop);
    account_->ReleaseSessions(erased);
    return erased;
}

size_t FollowStream::ExpireIdle(uint32_t now_s) {
    const uint32_t idle = config_.idle_session_seconds;
    // A sweep walks every entity, so it runs at most every quarter of the idle time.
    if (idle == 0 || now_s - last_sweep_s_ < std::max(idle / 4, 1u)) return 0;
    last_sweep_s_ = now_s;
    // Whole seconds: an entity updated at 0.99 s has last_update_s 0, so `>= idle` could drop it
    // after 10 ms. `> idle` keeps every session at least its idle time (at most a second more).
    const size_t expired =
        EraseIf([&](const auto& entry) { return now_s - entry.second.last_update_s > idle; });
    totals_.expired += expired;
    return expired;
}

void FollowStream::SeedFromHint(const v1::EntityUpdate& update, Session& session) const {
    if (!update.has_hint()) return;
    const v1::TriangleRef& hint = update.hint();
    const TriangleMesh& mesh = served_->terrain.mesh;
    if (hint.pack_id() != served_->pack_id || hint.triangle() >= mesh.triangle_count()) return;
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
    const LocateResult located = served_->locator->Follow(seed, centroid);
    if (located.status == LocateStatus::kOk && located.triangle == hint.triangle()) {
        session = seed;
    }
}

}  // namespace terrain::server
