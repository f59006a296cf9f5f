// FollowStream: what one Follow stream knows and does, apart from gRPC's I/O. It owns the
// stream's entity sessions in a plain map (streams share nothing but the immutable terrain, so no
// lock sits on the hot path) and answers one FollowRequest at a time. A FollowCall drives it
// from the network; the fuzz target and the unit tests drive it directly.
#pragma once

#include <grpcpp/support/status.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <unordered_map>
#include <utility>
#include <vector>

#include "catalogue.h"
#include "client_accounts.h"
#include "metrics.h"
#include "served_terrain.h"
#include "server_config.h"
#include "terrain/body.h"
#include "terrain/frame.h"
#include "terrain/v1/terrain.pb.h"

namespace terrain::server {

class FollowStream {
    // A session and when its entity was last updated (seconds since the stream opened: four
    // bytes instead of eight, and a stream lives far less than 136 years).
    struct Entity {
        Session session;
        uint32_t last_update_s = 0;
        uint32_t run_mark : 31 = 0;  // the run of a message that last updated it (Process)
        uint32_t is_body : 1 = 0;    // its Body is in bodies_ (a bit: points pay no byte)
    };
    static constexpr uint32_t kRunMarkMask = (1u << 31) - 1;

  public:
    // Memory of one entity's session, estimated: the unordered_map node (key, Entity and the
    // next pointer) plus one bucket pointer (load factor <= 1). Allocator overhead not counted.
    static constexpr size_t kSessionBytes =
        sizeof(std::pair<const uint64_t, Entity>) + 2 * sizeof(void*);

    // `catalogue` and `config` outlive the stream; `account` is the client's, charged for every
    // session and update. The stream's dataset is its first request's; each request is answered
    // from that dataset's terrain in the catalogue of the moment (a reload may have replaced it).
    FollowStream(const LiveCatalogue& catalogue, const ServerConfig& config,
                 std::shared_ptr<ClientAccount> account);
    // Returns the sessions to the account.
    ~FollowStream();
    FollowStream(const FollowStream&) = delete;
    FollowStream& operator=(const FollowStream&) = delete;

    // Answers `request` into `response` (cleared first) at `now_s` seconds of the stream's life,
    // and adds the message's counts to `counts`. A non-OK status ends the stream; then
    // `refusal` says which client limit refused it, if one did.
    [[nodiscard]] grpc::Status Process(const v1::FollowRequest& request,
                                       v1::FollowResponse& response, uint32_t now_s,
                                       MessageCounts& counts, std::optional<Refusal>& refusal);
    // Forgets the entities not updated for idle_session_seconds, at most every quarter of it.
    // Returns how many went.
    size_t ExpireIdle(uint32_t now_s);

    [[nodiscard]] size_t entity_count() const { return entities_.size(); }
    [[nodiscard]] const ClientAccount& account() const { return *account_; }
    // The stream's dataset; empty before its first request.
    [[nodiscard]] const std::string& dataset() const { return dataset_; }

    // For the close log line.
    struct Totals {
        uint64_t messages = 0, updates = 0, tests = 0, released = 0, expired = 0;
        uint64_t terrain_switches = 0;  // a reload replaced the stream's terrain
        uint64_t edit_switches = 0;     // edits made a new version of it
        uint64_t sessions_edited = 0;   // sessions an edit's change sent to be located afresh
        uint64_t stale_hints = 0;       // hints refused: their triangle changed since
        uint64_t body_updates = 0;
        ResultCounts results;
        size_t peak_entities = 0;
    };
    [[nodiscard]] const Totals& totals() const { return totals_; }

  private:
    // The terrain of the stream's dataset now, into served_ (sessions start afresh when a reload
    // replaced it), or why not (the dataset changed or was removed).
    [[nodiscard]] grpc::Status ResolveTerrain(const v1::FollowRequest& request);
    // Starts a new entity's session on the hint's triangle, when the hint names one of ours
    // that no edit changed since the hint's version.
    void SeedFromHint(const v1::TriangleRef& hint, Session& session);
    // Erases entities for which `drop` holds, returning their sessions to the account.
    template <typename Predicate>
    size_t EraseIf(Predicate drop);
    // Makes entity `id` the body `footprint` declares (row `row`), charging the account for it.
    [[nodiscard]] grpc::Status DeclareBody(uint64_t id, Entity& entity,
                                           const v1::Footprint& footprint, int row,
                                           std::optional<Refusal>& refusal);
    // Forgets entity `id`'s body, returning its memory to the account.
    void ForgetBody(uint64_t id);
    // Answers body update `row` into `result`, and what the metrics count into `summary`.
    void FollowBody(const v1::EntityUpdate& update, Body& body, const geo::FrameTransform* frame,
                    double height_offset, v1::EntityResult& result, LocateResult& summary);

    const LiveCatalogue& catalogue_;
    std::shared_ptr<const ServedTerrain> served_;  // null until the first request
    std::string dataset_;                          // the stream's, set by its first request
    const ServerConfig& config_;
    const std::shared_ptr<ClientAccount> account_;
    std::unordered_map<uint64_t, Entity> entities_;
    // Entities that are bodies, and the sessions' worth of memory they hold beyond their
    // entities (charged to the account).
    std::unordered_map<uint64_t, Body> bodies_;
    uint64_t body_units_ = 0;
    geo::FrameSpec frame_;  // the stream's frame: the last one a request set
    // A request's positions (source CRS), sessions and answers, kept for reuse.
    std::vector<Vec2> positions_;
    std::vector<Session*> sessions_;
    std::vector<LocateResult> located_;
    std::vector<size_t> run_starts_;  // rows where a run of distinct entities starts
    std::vector<Body*> body_rows_;    // row i's body, or null for a point
    BodyAnswer body_answer_;          // a body update's, reused
    std::vector<Vec2> contacts_in_frame_, contacts_in_source_;
    uint32_t run_mark_ = 0;  // numbers runs; wraps harmlessly (a spare split at most)
    uint32_t last_sweep_s_ = 0;
    Totals totals_;
};

}  // namespace terrain::server
