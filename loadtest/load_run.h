// One load-test run: N random-waypoint entities over S Follow streams against one server, open
// loop (every tick sent on its schedule, whatever is still unanswered) or closed loop (a
// stream's next tick once its last one is answered), with every answer checked for loss,
// duplication and order, and a sample of heights against a local copy of the pack.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "latency_histogram.h"
#include "terrain/client/channel.h"
#include "terrain/types.h"

namespace terrain::load {

// v1::LocateStatus's values, UNSPECIFIED to NODATA (load_run.cpp checks it against the proto).
inline constexpr size_t kLocateStatuses = 6;

struct LoadSpec {
    uint32_t entities = 64;
    uint32_t streams = 64;
    // Ticks per second of each stream: every entity of the stream moves and is sent once per
    // tick. Closed loop with rate 0: each tick as soon as the last one is answered.
    double rate_hz = 90;
    double speed = 1.5;  // plan units (metres) per second; a step is speed / rate
    // Updates per FollowRequest: a tick's updates go in messages of at most this many.
    // 0: one message per tick.
    uint32_t batch = 0;
    // The wire shape of Follow messages: EntityColumns (packed columns) instead of EntityUpdate
    // rows.
    bool columns = false;
    // Bodies (rows only): every entity a body on these contact points (metres, x forward along
    // its travel, y to its left), heading where it goes. Empty: points.
    std::vector<Vec2> contacts{};
    // Live edits during the run (rows and a check pack): every this many seconds an EditTerrain
    // raises or lowers a disk at a random place; the checker applies each edit too and checks
    // every answer against the terrain version it names. 0: none.
    double edit_every_s = 0;
    double duration_s = 10;    // sending time, warm-up included ...
    uint64_t max_updates = 0;  // ... or stop after this many updates sent (0: no count)
    double warmup_s = 1;       // ticks scheduled in the first seconds count for correctness only
    bool closed_loop = false;
    uint64_t seed = 1;
    uint32_t check_every = 61;  // check every n-th entity's heights (0: none)
    double flush_timeout_s = 60;
    std::string check_pack{};  // the served pack, to check heights against (empty: no checks)
    // Churn (open loop only), as a long-running service sees it: each stream is closed and a new
    // one opened after a random lifetime of this mean (0: streams live for the run), and this
    // fraction of the entities per second is released and replaced by new ones (new ids).
    double stream_lifetime_s = 0;
    double entity_churn_per_s = 0;
    // A stream with no answer for this long is cancelled and its updates resent (a replica cut
    // off behind a balancer); client::FollowerOptions::answer_timeout.
    double answer_timeout_s = 10;
    client::ChannelSecurity security{};  // TLS and token of every stream
};

// Answers over time, in bins of kTimelineBinSeconds from the run's start: a failover's gap and
// latency spike show here.
inline constexpr double kTimelineBinSeconds = 0.1;
struct TimelineBin {
    uint64_t answers = 0;
    int64_t max_latency_ns = 0;
};

struct LoadReport {
    std::string target, locator;
    uint64_t pack_id = 0;
    double offered_per_s = 0;         // the schedule's rate (open loop; 0 in closed loop at rate 0)
    double seconds = 0;               // the measured window: from warm-up's end to sending's end
    uint64_t sent = 0, answered = 0;  // all updates, warm-up included
    uint64_t answered_in_window = 0;  // answers received within the measured window
    double throughput_per_s = 0;      // answered_in_window / seconds
    LatencyHistogram latency;         // each measured update: scheduled send to its answer
    uint64_t lost = 0;                // sent and never answered (after the flush)
    uint64_t duplicates = 0, out_of_order = 0, unknown_entities = 0;
    uint64_t by_status[kLocateStatuses] = {};              // v1::LocateStatus order
    uint64_t streams_reopened = 0, entities_replaced = 0;  // churn
    uint64_t stalls = 0;                                   // streams cancelled for answer_timeout_s
    uint64_t tests = 0;  // point-in-triangle tests reported by the answers
    uint64_t checked = 0, mismatches = 0;
    // Answers from an older terrain version than their stream was answered from before (a
    // failover to a replica behind the edit feed, had the floor not refused it).
    uint64_t version_regressions = 0;
    std::vector<std::string> mismatch_examples;
    uint64_t errors = 0;  // streams failed (follower gave up) and invalid positions
    std::vector<std::string> error_messages;
    uint64_t reconnects = 0, resent = 0, dropped_duplicates = 0;
    double client_cpu_s = 0;   // tf-load's own CPU time during the run
    double run_s = 0;          // wall time of the run: streams opened to last answer
    double origin_unix_s = 0;  // when bin 0 of the timeline starts (the sending's start)
    std::vector<TimelineBin> timeline;
    // Live edits: how many, each one's round trip (sent to answered), and from its answer until
    // every stream had answered from its version or a later one.
    uint64_t edits = 0;
    LatencyHistogram edit_answer, edit_visible;
    uint64_t edits_never_seen = 0;  // by some stream before the run ended
    uint64_t edit_retries = 0;      // edits sent again under their id (a replica gone)

    [[nodiscard]] bool Correct() const {
        return lost == 0 && duplicates == 0 && out_of_order == 0 && unknown_entities == 0 &&
               mismatches == 0 && errors == 0 && version_regressions == 0;
    }
};

// Runs `spec` against the server at `target` ("host:port"). Throws std::runtime_error when the
// server cannot be asked for its terrain or the check pack is not the served one.
[[nodiscard]] LoadReport RunLoad(const std::string& target, const LoadSpec& spec);

}  // namespace terrain::load
