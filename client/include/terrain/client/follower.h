// Follower: terrain following over one Follow stream that survives the server. It numbers each
// entity's updates, pipelines them on gRPC's callback API, delivers every update's result exactly
// once and in order per entity, and when the stream breaks (the server restarts, a replica dies,
// the connection resets) it reconnects with exponential backoff and re-sends every unanswered
// update, each entity resuming from the triangle of its last answer (EntityUpdate.hint).
#pragma once

#include <grpcpp/channel.h>
#include <grpcpp/support/status.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>

#include "terrain/v1/terrain.pb.h"

namespace terrain::client {

// One entity's new plan position, source CRS. [(x, y)]
struct EntityUpdate {
    uint64_t entity_id = 0;
    double x = 0;
    double y = 0;
    // A body's heading (DeclareBody): radians counter-clockwise from +x. Ignored for a point.
    double heading = 0;
};

// One answered columnar message (Follower::SendColumns): row i answers entity_ids[i]'s update
// to (x[i], y[i]), numbered sequences[i]. Rows in `stale_rows` (normally none) were answered
// before and are not to be delivered again.
struct ColumnAnswer {
    std::span<const uint64_t> entity_ids;
    std::span<const uint64_t> sequences;
    std::span<const double> x, y;
    const v1::EntityResultColumns& columns;
    std::span<const uint32_t> stale_rows;

    // Calls fn(i) for every row i to deliver (not in stale_rows), in order.
    template <typename Fn>
    void ForEachRow(Fn&& fn) const {
        size_t stale = 0;
        for (size_t i = 0; i < entity_ids.size(); ++i) {
            if (stale < stale_rows.size() && stale_rows[stale] == i) {
                ++stale;
                continue;
            }
            fn(i);
        }
    }
};

struct FollowerOptions {
    // Wait between reconnect attempts: initial_backoff, doubling up to max_backoff; back to
    // initial_backoff once a stream answers again.
    std::chrono::milliseconds initial_backoff{50};
    std::chrono::milliseconds max_backoff{2000};
    // No working stream for this long (from construction, or from when the last one broke):
    // the follower fails with UNAVAILABLE.
    std::chrono::milliseconds give_up_after{30000};
    // A stream with updates in flight and no answer for this long is cancelled and its updates
    // resent on a new one: behind a proxy, a replica cut off from the network leaves the
    // client's connection open and silent. 0: wait for ever.
    std::chrono::milliseconds answer_timeout{10000};
    // The frame of the updates' positions and the results' (every message carries it, so a new
    // stream after a reconnect has it too); unset: the source CRS.
    v1::Frame frame{};
    // The dataset followed; empty: the server's default.
    std::string dataset{};
    // The lowest terrain version to be answered from (FollowerStats::terrain_version starts
    // here): a new follower for a client that has seen newer ground elsewhere.
    uint64_t min_terrain_version = 0;
};

struct FollowerStats {
    uint64_t sent_updates = 0;        // updates given to Send
    uint64_t answered = 0;            // results delivered to the callback
    uint64_t reconnects = 0;          // streams opened after the first
    uint64_t resent_updates = 0;      // updates written again after their stream broke
    uint64_t duplicates_dropped = 0;  // results not newer than their entity's last delivered one
    uint64_t stalls = 0;              // streams cancelled for answer_timeout
    // The highest terrain version answered. Every message carries it as min_terrain_version,
    // so a replica behind it (a failover to one still catching up with the edit feed) refuses
    // with UNAVAILABLE and the message is resent, never answered from older ground.
    uint64_t terrain_version = 0;
};

class Follower {
  public:
    // Called for every result, on a gRPC thread, one at a time, in order per entity, each update's
    // result exactly once. Must not throw, block for long, or destroy the Follower; it may call
    // Send and Release.
    using ResultCallback = std::function<void(const v1::EntityResult&)>;
    // Called for every answered SendColumns message, as ResultCallback is for rows.
    using ColumnCallback = std::function<void(const ColumnAnswer&)>;
    // The follower gave up: a permanent error (retry_policy.h: the server refused what the client
    // sent, a limit of the request, credentials) or no stream for give_up_after (UNAVAILABLE).
    // Called at most once, on a gRPC thread or the follower's own; nothing is sent after it.
    using ErrorCallback = std::function<void(const grpc::Status&)>;

    // Opens the stream at once (on the follower's thread; the constructor never waits for it).
    Follower(std::shared_ptr<grpc::Channel> channel, ResultCallback on_result,
             FollowerOptions options = {}, ErrorCallback on_error = {});
    // A follower that sends columns (SendColumns) and takes their answers as columns.
    Follower(std::shared_ptr<grpc::Channel> channel, ColumnCallback on_columns,
             FollowerOptions options = {}, ErrorCallback on_error = {});
    // Waits up to 2 s for outstanding answers, closes the stream (WritesDone; cancels it after
    // another 2 s), and joins: no callback runs after it returns.
    ~Follower();
    Follower(const Follower&) = delete;
    Follower& operator=(const Follower&) = delete;

    // Queues one FollowRequest carrying `updates` in this order, numbering each entity's updates
    // 1, 2, 3, ... (EntityUpdate.sequence, echoed in its result). Returns at once, never waiting
    // for the network. Thread-safe. [Limit: updates.size() <= the server's max_batch_updates,
    // else the follower fails with INVALID_ARGUMENT; several messages are never merged]
    void Send(std::span<const EntityUpdate> updates);
    // Queues one columnar FollowRequest (EntityColumns): entity entity_ids[i] moves to
    // (x[i], y[i]), its answer going to the ColumnCallback.
    // `with_normals` asks for the normal columns. As Send otherwise. [Limit: the three spans of
    // one length, and a follower made with a ColumnCallback, else std::invalid_argument]
    void SendColumns(std::span<const uint64_t> entity_ids, std::span<const double> x,
                     std::span<const double> y, bool with_normals = false);
    // Makes the entity a body with `footprint` (contact points or a disk, metres in the body's
    // frame: terrain.proto's Footprint): it goes with the entity's next update, and again with
    // its first update on every new stream (after a reconnect), so the body outlives the
    // stream. Its answers carry EntityResult.body. Thread-safe. [Limit: rows only (Send); a
    // footprint the server cannot follow fails the follower with INVALID_ARGUMENT]
    void DeclareBody(uint64_t entity_id, const v1::Footprint& footprint);
    // Frees the entities' sessions on the server after every update sent before (sent with the
    // next message) and forgets their hints and footprints; their numbering goes on (the follower
    // keeps about 100 bytes for every entity it has seen). Thread-safe.
    void Release(std::span<const uint64_t> entity_ids);
    // Blocks until every update sent so far has been answered (true), the deadline passes
    // (false) or the follower failed (false).
    [[nodiscard]] bool Flush(std::chrono::steady_clock::time_point deadline);

    [[nodiscard]] FollowerStats stats() const;
    // The triangle of the entity's last delivered answer that had one, if any.
    [[nodiscard]] std::optional<v1::TriangleRef> LastHint(uint64_t entity_id) const;

  private:
    class Impl;
    std::unique_ptr<Impl> impl_;
};

// Whether a stream ending with `status` (and no retry pushback) means the client itself is wrong
// (retrying the same messages cannot succeed), as Follower decides it (retry_policy.h).
[[nodiscard]] bool IsPermanentStreamError(const grpc::Status& status);

}  // namespace terrain::client
