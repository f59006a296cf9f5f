#include "follow_stream.h"

#include <algorithm>
#include <span>
#include <string>

#include "body_answers.h"
#include "frames.h"
#include "ground_columns.h"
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
        if (current->pack_id == served_->pack_id && current->changed_at &&
            current->terrain_version > served_->terrain_version) {
            // Edits since the stream's version: only the sessions on a triangle they changed
            // hold stale corners; those start afresh at their next update, the rest go on.
            const uint64_t since = served_->terrain_version;
            const auto changed = [&](TriangleId t) { return current->ChangedSince(t, since); };
            for (auto& [id, entity] : entities_) {
                if (entity.session.triangle != kNoTriangle && changed(entity.session.triangle)) {
                    entity.session = Session{};
                    ++totals_.sessions_edited;
                }
            }
            // A body's contacts likewise, each on its own.
            for (auto& [id, body] : bodies_) {
                totals_.sessions_edited += body.ForgetSessions(changed);
            }
            ++totals_.edit_switches;
        } else {
            // A reload replaced the terrain: the sessions' triangles belong to the old mesh, so
            // each entity is located afresh on the new one at its next update.
            for (auto& [id, entity] : entities_) entity.session = Session{};
            for (auto& [id, body] : bodies_) body = Body(body.footprint());
            ++totals_.terrain_switches;
        }
    }
    served_ = std::move(current);
    return grpc::Status::OK;
}

FollowStream::~FollowStream() { account_->ReleaseSessions(entities_.size() + body_units_); }

namespace {

// A request's updates, whichever shape they came in: rows (EntityUpdate) or columns.
class UpdateRows {
  public:
    explicit UpdateRows(const v1::FollowRequest& request)
        : request_(request), columns_(request.columns()), columnar_(request.has_columns()) {}

    [[nodiscard]] bool columnar() const { return columnar_; }
    [[nodiscard]] size_t size() const {
        return static_cast<size_t>(columnar_ ? columns_.entity_id_size() : request_.updates_size());
    }
    [[nodiscard]] uint64_t entity_id(int i) const {
        return columnar_ ? columns_.entity_id(i) : request_.updates(i).entity_id();
    }
    [[nodiscard]] Vec2 position(int i) const {
        if (columnar_) return {columns_.x(i), columns_.y(i)};
        const v1::EntityUpdate& u = request_.updates(i);
        return {u.x(), u.y()};
    }
    // Row i's hint, if it has one.
    [[nodiscard]] std::optional<v1::TriangleRef> hint(int i) const {
        v1::TriangleRef ref;
        if (columnar_) {
            if (columns_.hint_triangle_size() == 0) return std::nullopt;
            const uint32_t triangle = columns_.hint_triangle(i);
            if (triangle == kNoTriangleColumn) return std::nullopt;
            ref.set_pack_id(columns_.hint_pack_id());
            ref.set_triangle(triangle);
            ref.set_terrain_version(columns_.hint_terrain_version());
            return ref;
        }
        const v1::EntityUpdate& u = request_.updates(i);
        if (!u.has_hint()) return std::nullopt;
        return u.hint();
    }

    // INVALID_ARGUMENT for both shapes at once, or columns of different lengths.
    [[nodiscard]] grpc::Status CheckShape() const {
        if (!columnar_) return grpc::Status::OK;
        if (request_.updates_size() != 0) {
            return {grpc::StatusCode::INVALID_ARGUMENT,
                    "FollowRequest: both updates and columns are set; send one shape"};
        }
        const int rows = columns_.entity_id_size();
        auto mismatch = [&](const char* field, int n) {
            return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                                std::string("FollowRequest.columns.") + field + ": " +
                                    std::to_string(n) + " values for " + std::to_string(rows) +
                                    " entity ids");
        };
        if (columns_.x_size() != rows) return mismatch("x", columns_.x_size());
        if (columns_.y_size() != rows) return mismatch("y", columns_.y_size());
        if (columns_.hint_triangle_size() != 0 && columns_.hint_triangle_size() != rows) {
            return mismatch("hint_triangle (none, or one per row)", columns_.hint_triangle_size());
        }
        return grpc::Status::OK;
    }

  private:
    const v1::FollowRequest& request_;
    const v1::EntityColumns& columns_;
    const bool columnar_;
};

}  // namespace

grpc::Status FollowStream::Process(const v1::FollowRequest& request, v1::FollowResponse& response,
                                   uint32_t now_s, MessageCounts& counts,
                                   std::optional<Refusal>& refusal) {
    ++totals_.messages;
    response.Clear();
    const UpdateRows rows(request);
    const size_t count = rows.size();
    if (count > config_.max_batch_updates) {
        return BatchTooLarge(rows.columnar() ? "FollowRequest.columns" : "FollowRequest.updates",
                             count, config_.max_batch_updates);
    }
    if (grpc::Status status = rows.CheckShape(); !status.ok()) return status;
    // The terrain and the frame before any update: if either cannot be served, no update is.
    if (grpc::Status status = ResolveTerrain(request); !status.ok()) return status;
    const ServedTerrain& served = *served_;
    if (grpc::Status status = VersionReached(served.terrain_version, request.min_terrain_version(),
                                             "FollowRequest.min_terrain_version");
        !status.ok()) {
        return status;
    }
    response.set_terrain_version(served.terrain_version);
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

    // The message's positions in the source CRS, converted in one PROJ call.
    positions_.resize(count);
    for (size_t i = 0; i < count; ++i) positions_[i] = rows.position(static_cast<int>(i));
    if (frame != nullptr && !frame->identity()) frame->ToSource(positions_);
    const double height_offset = frame != nullptr ? frame->height_offset() : 0;

    // Every update's session, new entities' made (and seeded from their hints) first. The
    // locator answers runs of distinct entities at once; an entity updated twice in one message
    // starts a new run, so that it is answered twice, in order.
    // A body's row is a run of its own, answered by its Body rather than the batch.
    sessions_.resize(count);
    body_rows_.assign(count, nullptr);
    run_starts_.clear();
    run_starts_.push_back(0);
    ++run_mark_;
    for (size_t i = 0; i < count; ++i) {
        const int row = static_cast<int>(i);
        const uint64_t id = rows.entity_id(row);
        auto it = entities_.find(id);
        const uint32_t mark = run_mark_ & kRunMarkMask;
        if (it == entities_.end()) {
            if (entities_.size() >= config_.max_entities_per_stream) {
                return TooManyEntities(config_.max_entities_per_stream);
            }
            refusal = account_->TryAddSessions(1);
            if (refusal) return Refused(*refusal, account_->identity());
            it = entities_.emplace(id, Entity{}).first;
            if (const auto hint = rows.hint(row)) SeedFromHint(*hint, it->second.session);
            totals_.peak_entities = std::max(totals_.peak_entities, entities_.size());
        } else if (it->second.run_mark == mark && !it->second.is_body) {
            run_starts_.push_back(i);
            ++run_mark_;
        }
        Entity& entity = it->second;
        entity.last_update_s = now_s;
        if (!rows.columnar() && request.updates(row).has_footprint()) {
            if (grpc::Status status =
                    DeclareBody(id, entity, request.updates(row).footprint(), row, refusal);
                !status.ok()) {
                return status;
            }
        }
        if (entity.is_body) {
            if (rows.columnar()) {
                return {grpc::StatusCode::INVALID_ARGUMENT,
                        "FollowRequest.columns: entity " + std::to_string(id) +
                            " is a body; bodies update in rows (FollowRequest.updates)"};
            }
            if (run_starts_.back() != i) run_starts_.push_back(i);
            run_starts_.push_back(i + 1);
            ++run_mark_;
            body_rows_[i] = &bodies_.at(id);
            sessions_[i] = nullptr;
            continue;
        }
        entity.run_mark = run_mark_ & kRunMarkMask;
        sessions_[i] = &entity.session;  // node-based map: stays valid through rehashes
    }
    if (run_starts_.back() != count) run_starts_.push_back(count);
    located_.resize(count);
    for (size_t r = 0; r + 1 < run_starts_.size(); ++r) {
        const size_t begin = run_starts_[r], n = run_starts_[r + 1] - begin;
        if (body_rows_[begin] != nullptr) continue;  // answered below, with its result
        served.FollowBatch(std::span(sessions_).subspan(begin, n),
                           std::span<const Vec2>(positions_).subspan(begin, n),
                           std::span(located_).subspan(begin, n));
    }

    // Where a blocked move stopped, in the stream's frame.
    auto stopped_at = [&](const LocateResult& located) {
        return frame != nullptr ? frame->FromSource(located.position) : located.position;
    };
    if (rows.columnar()) {
        v1::EntityResultColumns& out = *response.mutable_columns();
        out.mutable_ground()->set_pack_id(served.pack_id);
        GroundColumnsWriter writer(*out.mutable_ground(), count, request.columns().with_normals());
        for (size_t i = 0; i < count; ++i) {
            const LocateResult& located = located_[i];
            writer.Set(i, served, located, sessions_[i], height_offset);
            if (located.status == LocateStatus::kBlocked) {
                const Vec2 at = stopped_at(located);
                out.add_stopped_row(static_cast<uint32_t>(i));
                out.add_stopped_x(at.x);
                out.add_stopped_y(at.y);
            }
        }
    } else {
        response.mutable_results()->Reserve(static_cast<int>(count));
        for (size_t i = 0; i < count; ++i) {
            const v1::EntityUpdate& update = request.updates(static_cast<int>(i));
            v1::EntityResult& result = *response.add_results();
            result.set_entity_id(update.entity_id());
            result.set_sequence(update.sequence());
            if (body_rows_[i] != nullptr) {
                FollowBody(update, *body_rows_[i], frame, height_offset, result, located_[i]);
                continue;
            }
            const LocateResult& located = located_[i];
            FillGround(served, located, result, sessions_[i], height_offset);
            // The queried position as the client gave it, or where a blocked move stopped.
            const Vec2 at = located.status == LocateStatus::kBlocked ? stopped_at(located)
                                                                     : Vec2{update.x(), update.y()};
            v1::Point2& position = *result.mutable_position();
            position.set_x(at.x);
            position.set_y(at.y);
        }
    }
    for (const LocateResult& located : std::span(located_).first(count)) {
        counts.results.Add(served.StatusOf(located));
        counts.tests += located.cost.triangle_tests;
    }
    counts.updates += count;
    for (const uint64_t id : request.released_entity_ids()) {
        const auto it = entities_.find(id);
        if (it == entities_.end()) continue;
        if (it->second.is_body) ForgetBody(id);
        entities_.erase(it);
        account_->ReleaseSessions(1);
        ++totals_.released;
    }

    totals_.results.Add(counts.results);
    totals_.tests += counts.tests;
    totals_.updates += count;
    return grpc::Status::OK;
}

template <typename Predicate>
size_t FollowStream::EraseIf(Predicate drop) {
    const size_t erased = std::erase_if(entities_, [&](const auto& entry) {
        if (!drop(entry)) return false;
        if (entry.second.is_body) ForgetBody(entry.first);
        return true;
    });
    account_->ReleaseSessions(erased);
    return erased;
}

grpc::Status FollowStream::DeclareBody(uint64_t id, Entity& entity, const v1::Footprint& proto,
                                       int row, std::optional<Refusal>& refusal) {
    Footprint footprint;
    if (grpc::Status status = ReadFootprint(
            proto, *served_, config_.max_body_extent,
            "FollowRequest.updates[" + std::to_string(row) + "].footprint", footprint);
        !status.ok()) {
        return status;
    }
    if (entity.is_body) {
        const Footprint& now = bodies_.at(id).footprint();
        if (now.radius == footprint.radius && now.contacts.size() == footprint.contacts.size() &&
            std::equal(now.contacts.begin(), now.contacts.end(), footprint.contacts.begin(),
                       [](Vec2 a, Vec2 b) { return a.x == b.x && a.y == b.y; })) {
            return grpc::Status::OK;  // the same footprint again: the body goes on
        }
        ForgetBody(id);
        entity.is_body = 0;
    }
    Body body(std::move(footprint));
    const uint32_t extra = BodyExtraUnits(body, kSessionBytes);
    refusal = account_->TryAddSessions(extra);
    if (refusal) return Refused(*refusal, account_->identity());
    body_units_ += extra;
    bodies_.emplace(id, std::move(body));
    entity.is_body = 1;
    return grpc::Status::OK;
}

void FollowStream::ForgetBody(uint64_t id) {
    const auto it = bodies_.find(id);
    if (it == bodies_.end()) return;
    const uint32_t extra = BodyExtraUnits(it->second, kSessionBytes);
    account_->ReleaseSessions(extra);
    body_units_ -= extra;
    bodies_.erase(it);
}

void FollowStream::FollowBody(const v1::EntityUpdate& update, Body& body,
                              const geo::FrameTransform* frame, double height_offset,
                              v1::EntityResult& result, LocateResult& summary) {
    const ServedTerrain& served = *served_;
    PlaceContacts(body.footprint(), {update.x(), update.y()}, update.heading(), frame, served,
                  contacts_in_frame_, contacts_in_source_);
    // Through the served terrain's Follow: lone raster samples and the null service too.
    body.FollowWith([&](Session& s, Vec2 p) { return served.Follow(s, p); }, served.terrain,
                    contacts_in_source_, update.heading(), body_answer_);
    FillBody(served, body_answer_, contacts_in_frame_, frame, height_offset,
             BodyExtraUnits(body, kSessionBytes), result, summary);
    result.mutable_position()->set_x(update.x());
    result.mutable_position()->set_y(update.y());
    ++totals_.body_updates;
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

void FollowStream::SeedFromHint(const v1::TriangleRef& hint, Session& session) {
    const Terrain& terrain = served_->terrain;
    const uint32_t triangle = hint.triangle();
    if (hint.pack_id() != served_->pack_id || !terrain.IsTriangle(triangle)) return;
    // A salted reference: refused when an edit changed its triangle after the hint's version
    // (or the hint names a version this terrain has not reached: another replica's).
    if (hint.terrain_version() > served_->terrain_version ||
        served_->ChangedSince(triangle, hint.terrain_version())) {
        ++totals_.stale_hints;
        return;
    }
    // A session on the triangle through the public API: locate its centroid from scratch, and
    // keep it only if it landed on the hinted triangle.
    const Terrain::Corners corners = terrain.CornersOf(triangle);
    int64_t sx = 0, sy = 0;
    for (const LatticePoint c : corners.xy) {
        sx += c.x;
        sy += c.y;
    }
    const Vec2 centroid =
        terrain.frame().ToWorld(static_cast<double>(sx) / 3.0, static_cast<double>(sy) / 3.0);
    Session seed;
    const LocateResult located = served_->locator->Follow(seed, centroid);
    if (located.status == LocateStatus::kOk && located.triangle == triangle) {
        session = seed;
    }
}

}  // namespace terrain::server
