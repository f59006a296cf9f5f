#include "load_run.h"

#include <grpcpp/grpcpp.h>
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <queue>
#include <span>
#include <stdexcept>
#include <thread>

#include "height_checker.h"
#include "load_editor.h"
#include "terrain/client/follower.h"
#include "terrain/tools/random_waypoint.h"
#include "terrain/v1/terrain.grpc.pb.h"

namespace terrain::load {

static_assert(kLocateStatuses == v1::LocateStatus_ARRAYSIZE);
namespace {

using Clock = std::chrono::steady_clock;

// Positions of a checked entity's recent updates, by sequence (a ring: an answer more than
// kCheckRing ticks late is counted but not checked).
constexpr size_t kCheckRing = 256;
// Send times of closed-loop ticks, by sequence; a closed-loop stream has one tick in flight.
constexpr size_t kTickRing = 64;
constexpr size_t kMaxTimelineBins = 100'000;  // 10,000 s

double CpuSeconds() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    auto seconds = [](const timeval& t) {
        return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6;
    };
    return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

// Each stream its own connection, as separate participants would have; gRPC otherwise shares one
// connection among channels to the same target.
client::FollowerOptions FollowerOptionsOf(const LoadSpec& spec) {
    client::FollowerOptions options;
    options.answer_timeout = std::chrono::milliseconds(
        static_cast<int64_t>(std::max(spec.answer_timeout_s, 0.0) * 1000));
    return options;
}

std::shared_ptr<grpc::Channel> OwnConnection(const std::string& target,
                                             const client::ChannelSecurity& security) {
    client::ChannelOptions options;
    options.own_connection = true;
    options.min_reconnect_backoff = std::chrono::milliseconds(100);
    options.max_reconnect_backoff = std::chrono::milliseconds(1000);
    options.max_receive_message_bytes = 64 << 20;
    options.security = security;
    return client::MakeChannel(target, options);
}

// Entity ids carry an incarnation above kIdBits: a replaced entity (churn) comes back under a
// new id, whose follower numbering starts again at 1.
constexpr int kIdBits = 40;
constexpr uint64_t kIdMask = (uint64_t{1} << kIdBits) - 1;

struct Entity {
    tools::RandomWaypointWalker walker;
    uint64_t last_sequence = 0;  // the tick of the last answer
    int32_t check_slot = -1;     // its ring of positions when its heights are checked
    uint32_t incarnation = 0;    // how often it was replaced
    uint64_t sequence_base = 0;  // tick = follower sequence + this (its current id's start)
    uint64_t previous_base = 0;  // the same for the id before (answers to it may still come)
    double heading = 0;          // a body's: where it last went
    bool declared = false;       // a body declared on the present follower, under its id
};

struct CheckedPosition {
    uint64_t sequence = 0;
    double x = 0, y = 0, heading = 0;
};

class Stream {
  public:
    Stream(size_t index, uint64_t first_id, uint32_t entity_count, const Bounds& box,
           const LoadSpec& spec, uint64_t seed)
        : index_(index), first_id_(first_id), spec_(spec), churn_rng_(seed * 7919 + 17) {
        for (const Vec2 c : spec.contacts) {
            v1::Point2& p = *footprint_.add_contacts();
            p.set_x(c.x);
            p.set_y(c.y);
        }
        entities_.reserve(entity_count);
        for (uint32_t i = 0; i < entity_count; ++i) {
            int32_t slot = -1;
            if (spec.check_every != 0 && (first_id + i) % spec.check_every == 0) {
                slot = static_cast<int32_t>(checked_positions_.size());
                checked_positions_.emplace_back();
            }
            entities_.push_back({tools::RandomWaypointWalker(box, seed * 1'000'003 + i), 0, slot});
        }
    }

    void Open(const std::string& target, std::function<void(Stream&)> on_tick_answered) {
        target_ = target;
        on_tick_answered_ = std::move(on_tick_answered);
        auto on_error = [this](const grpc::Status& status) {
            std::lock_guard lock(mutex_);
            ++errors_;
            error_messages_.push_back(status.error_message());
        };
        // A reopened stream starts from the newest version this one saw.
        client::FollowerOptions options = FollowerOptionsOf(spec_);
        {
            std::lock_guard lock(mutex_);
            options.min_terrain_version = seen_version_;
        }
        if (spec_.columns) {
            follower_ = std::make_unique<client::Follower>(
                OwnConnection(target, spec_.security),
                [this](const client::ColumnAnswer& a) { OnColumns(a); }, options, on_error);
        } else {
            follower_ = std::make_unique<client::Follower>(
                OwnConnection(target, spec_.security),
                [this](const v1::EntityResult& r) {
                    const Answer answer = Answer::Of(r);
                    OnAnswers(std::span(&answer, 1));
                },
                options, on_error);
        }
        if (spec_.stream_lifetime_s > 0) {
            std::exponential_distribution<double> lifetime(1.0 / spec_.stream_lifetime_s);
            reopen_at_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                            std::chrono::duration<double>(lifetime(churn_rng_)));
        }
    }

    // Tick 1's planned time (open loop: every tick k is planned at it + (k - 1) / rate).
    void SetFirstPlanned(Clock::time_point t) { first_planned_ = t; }
    [[nodiscard]] Clock::time_point Planned(uint64_t sequence) const {
        if (!(spec_.rate_hz > 0)) return first_planned_;  // closed loop, unpaced
        return first_planned_ +
               std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                   static_cast<double>(sequence - 1) / spec_.rate_hz));
    }

    // Moves every entity one step and sends them as the next tick; returns the updates sent.
    // Churn first: the stream may be replaced by a new one, and entities by new ones.
    size_t Tick(double step, uint32_t batch) {
        if (spec_.stream_lifetime_s > 0 && Clock::now() >= reopen_at_) Reopen();
        std::vector<uint64_t> released;
        if (spec_.entity_churn_per_s > 0) {
            std::bernoulli_distribution replaced(
                std::min(1.0, spec_.entity_churn_per_s / spec_.rate_hz));
            std::lock_guard lock(mutex_);
            for (size_t i = 0; i < entities_.size(); ++i) {
                if (!replaced(churn_rng_)) continue;
                Entity& e = entities_[i];
                // Not before its present id was answered once: then no answer to the id before
                // it is still on the way, and one id back is all OnResult needs to know.
                if (e.last_sequence <= e.sequence_base) continue;
                released.push_back(Id(i, e));
                ++e.incarnation;
                e.previous_base = e.sequence_base;
                e.sequence_base = ticks_;  // the new id's first update is the next tick
                e.declared = false;
                ++replaced_;
            }
        }
        if (!released.empty()) follower_->Release(released);
        const uint64_t sequence = ++ticks_;
        {
            std::lock_guard lock(mutex_);
            tick_sent_at_[sequence % kTickRing] = Clock::now();
        }
        updates_.clear();
        for (size_t i = 0; i < entities_.size(); ++i) {
            Entity& e = entities_[i];
            const Vec2 from = e.walker.position();
            const Vec2 at = e.walker.Step(step);
            if (spec_.columns) {
                ids_.push_back(Id(i, e));
                xs_.push_back(at.x);
                ys_.push_back(at.y);
            } else {
                if (!spec_.contacts.empty()) {
                    if (at.x != from.x || at.y != from.y) {
                        e.heading = std::atan2(at.y - from.y, at.x - from.x);
                    }
                    if (!e.declared) {
                        follower_->DeclareBody(Id(i, e), footprint_);
                        e.declared = true;
                    }
                }
                updates_.push_back({Id(i, e), at.x, at.y, e.heading});
            }
            if (e.check_slot >= 0) {
                std::lock_guard lock(mutex_);
                checked_positions_[static_cast<size_t>(e.check_slot)][sequence % kCheckRing] = {
                    sequence, at.x, at.y, e.heading};
            }
        }
        const size_t count = entities_.size();
        const size_t per_message = batch == 0 ? count : batch;
        for (size_t at = 0; at < count; at += per_message) {
            const size_t n = std::min(per_message, count - at);
            if (spec_.columns) {
                follower_->SendColumns(std::span(ids_).subspan(at, n),
                                       std::span(xs_).subspan(at, n),
                                       std::span(ys_).subspan(at, n));
            } else {
                follower_->Send(std::span(updates_).subspan(at, n));
            }
        }
        ids_.clear();
        xs_.clear();
        ys_.clear();
        sent_ += count;
        return count;
    }

    [[nodiscard]] size_t index() const { return index_; }
    [[nodiscard]] uint64_t ticks() const { return ticks_; }
    [[nodiscard]] uint64_t sent() const { return sent_; }
    [[nodiscard]] bool Flush(Clock::time_point deadline) { return follower_->Flush(deadline); }
    // Ends the stream; no callback runs after it.
    void Close() {
        if (!follower_) return;
        AddStats(follower_->stats());
        follower_.reset();
    }

    // Measurement window: ticks planned from `from` count for latency; answers received within
    // [from, to) for throughput.
    void SetWindow(Clock::time_point from, Clock::time_point to) {
        std::lock_guard lock(mutex_);
        window_from_ = from;
        window_to_ = to;
    }
    void SetChecker(const HeightChecker* checker) { checker_ = checker; }
    // When this stream first answered from terrain version v or a later one; none if never.
    [[nodiscard]] std::optional<Clock::time_point> FirstSeen(uint64_t version) {
        std::lock_guard lock(mutex_);
        for (const auto& [v, t] : versions_seen_) {
            if (v >= version) return t;
        }
        return std::nullopt;
    }
    void SetTimelineOrigin(Clock::time_point origin) { timeline_origin_ = origin; }

    void AddTo(LoadReport& report) {
        std::lock_guard lock(mutex_);
        report.sent += sent_;
        report.answered += answered_;
        report.answered_in_window += answered_in_window_;
        report.latency.Merge(latency_);
        report.duplicates += duplicates_;
        report.out_of_order += out_of_order_;
        report.unknown_entities += unknown_;
        for (size_t i = 0; i < kLocateStatuses; ++i) {
            report.by_status[i] += by_status_[i];
        }
        report.tests += tests_;
        if (report.timeline.size() < timeline_.size()) report.timeline.resize(timeline_.size());
        for (size_t i = 0; i < timeline_.size(); ++i) {
            report.timeline[i].answers += timeline_[i].answers;
            report.timeline[i].max_latency_ns =
                std::max(report.timeline[i].max_latency_ns, timeline_[i].max_latency_ns);
        }
        report.checked += checked_;
        report.mismatches += mismatches_;
        report.version_regressions += version_regressions_;
        for (const std::string& m : mismatch_examples_) {
            if (report.mismatch_examples.size() < 5) report.mismatch_examples.push_back(m);
        }
        report.errors += errors_ + by_status_[v1::LOCATE_STATUS_INVALID_POSITION];
        for (const std::string& m : error_messages_) report.error_messages.push_back(m);
        client::FollowerStats stats = stats_;
        if (follower_) {
            const client::FollowerStats now = follower_->stats();
            stats.reconnects += now.reconnects;
            stats.resent_updates += now.resent_updates;
            stats.duplicates_dropped += now.duplicates_dropped;
            stats.stalls += now.stalls;
        }
        report.reconnects += stats.reconnects;
        report.resent += stats.resent_updates;
        report.dropped_duplicates += stats.duplicates_dropped;
        report.stalls += stats.stalls;
        report.streams_reopened += reopened_;
        report.entities_replaced += replaced_;
    }

  private:
    [[nodiscard]] uint64_t Id(size_t index, const Entity& e) const {
        return (uint64_t{e.incarnation} << kIdBits) | (first_id_ + index);
    }

    void AddStats(const client::FollowerStats& s) {
        stats_.reconnects += s.reconnects;
        stats_.resent_updates += s.resent_updates;
        stats_.duplicates_dropped += s.duplicates_dropped;
        stats_.stalls += s.stalls;
    }

    // Closes the stream (the Follower waits for its answers first) and opens a new one; every
    // entity starts a new session there, numbered from 1 again.
    void Reopen() {
        Close();
        {
            std::lock_guard lock(mutex_);
            for (Entity& e : entities_) {
                e.sequence_base = ticks_;
                e.declared = false;  // a new follower: declared again
            }
            ++reopened_;
        }
        Open(target_, on_tick_answered_);
    }

    // A columnar answer's rows.
    void OnColumns(const client::ColumnAnswer& a) {
        const v1::GroundColumns& g = a.columns.ground();
        answers_.clear();
        a.ForEachRow([&](size_t i) {
            const auto row = static_cast<int>(i);
            answers_.push_back({a.entity_ids[i], a.sequences[i], g.status(row), g.height(row),
                                g.triangle(row), g.tests(row)});
        });
        OnAnswers(answers_);
    }

    void OnAnswers(std::span<const Answer> answers) {
        const Clock::time_point now = Clock::now();
        to_check_.clear();
        size_t ticks_done = 0;
        {
            std::lock_guard lock(mutex_);
            for (const Answer& answer : answers) {
                if (answer.terrain_version > seen_version_) {
                    seen_version_ = answer.terrain_version;
                    versions_seen_.emplace_back(seen_version_, now);
                } else if (answer.terrain_version < seen_version_) {
                    // Older ground than this stream was answered from (a replica behind).
                    ++version_regressions_;
                }
                if (const auto p = Record(answer, now, ticks_done))
                    to_check_.push_back({answer, *p});
            }
        }
        for (const auto& [answer, at] : to_check_) {
            const std::string problem =
                spec_.contacts.empty()
                    ? checker_->Compare(answer, at.x, at.y)
                    : checker_->CompareBody(answer, spec_.contacts, at.x, at.y, at.heading);
            std::lock_guard lock(mutex_);
            ++checked_;
            if (!problem.empty()) {
                ++mismatches_;
                if (mismatch_examples_.size() < 5) {
                    mismatch_examples_.push_back("entity " + std::to_string(answer.entity_id) +
                                                 " #" + std::to_string(answer.sequence) + " at (" +
                                                 std::to_string(at.x) + ", " +
                                                 std::to_string(at.y) + "): " + problem);
                }
            }
        }
        if (on_tick_answered_) {
            for (size_t i = 0; i < ticks_done; ++i) on_tick_answered_(*this);
        }
    }

    // One answer's bookkeeping (under mutex_); returns its position when it is to be checked.
    std::optional<CheckedPosition> Record(const Answer& answer, Clock::time_point now,
                                          size_t& ticks_done) {
        ++answered_;
        if (now >= window_from_ && now < window_to_) ++answered_in_window_;
        const uint64_t id = answer.entity_id & kIdMask;
        if (id < first_id_ || id - first_id_ >= entities_.size()) {
            ++unknown_;
            return std::nullopt;
        }
        const size_t index = id - first_id_;
        Entity& e = entities_[index];
        const uint64_t incarnation = answer.entity_id >> kIdBits;
        // The id before the entity's present one may still be answered (in order, before the
        // new id's first answer); an older one may not.
        if (incarnation != e.incarnation && incarnation + 1 != e.incarnation) {
            ++unknown_;
            return std::nullopt;
        }
        const uint64_t sequence =  // the tick
            answer.sequence + (incarnation == e.incarnation ? e.sequence_base : e.previous_base);
        if (sequence <= e.last_sequence) {
            ++duplicates_;
            return std::nullopt;
        }
        if (sequence != e.last_sequence + 1) ++out_of_order_;
        e.last_sequence = sequence;
        const auto status = static_cast<size_t>(answer.status);
        if (status < kLocateStatuses) ++by_status_[status];
        tests_ += answer.tests;
        const Clock::time_point began = Began(sequence);
        if (began >= window_from_) latency_.Record(now - began);
        if (now >= timeline_origin_) {
            const auto bin =
                static_cast<size_t>(std::chrono::duration<double>(now - timeline_origin_).count() /
                                    kTimelineBinSeconds);
            if (bin < kMaxTimelineBins) {
                if (timeline_.size() <= bin) timeline_.resize(bin + 1);
                ++timeline_[bin].answers;
                timeline_[bin].max_latency_ns =
                    std::max(timeline_[bin].max_latency_ns, (now - began).count());
            }
        }
        // Closed loop: the tick is answered once every entity answered its sequence.
        if (sequence == ticks_answered_ + 1 && ++answered_of_tick_ == entities_.size()) {
            ++ticks_answered_;
            answered_of_tick_ = 0;
            ++ticks_done;
        }
        if (e.check_slot < 0 || checker_ == nullptr) return std::nullopt;
        const CheckedPosition& p =
            checked_positions_[static_cast<size_t>(e.check_slot)][sequence % kCheckRing];
        if (p.sequence != sequence) return std::nullopt;
        return p;
    }

    // Where an update's round trip starts. Open loop: its tick's planned time, so that a
    // backlog shows in the latency instead of hiding it (no coordinated omission). Closed loop:
    // when it was sent (one tick in flight, so the ring entry is still its own).
    [[nodiscard]] Clock::time_point Began(uint64_t sequence) const {
        return spec_.closed_loop ? tick_sent_at_[sequence % kTickRing] : Planned(sequence);
    }

    const size_t index_;
    const uint64_t first_id_;
    const LoadSpec& spec_;
    std::vector<Entity> entities_;
    std::vector<std::array<CheckedPosition, kCheckRing>> checked_positions_;
    std::vector<client::EntityUpdate> updates_;
    std::vector<uint64_t> ids_;  // a columnar tick's columns
    std::vector<double> xs_, ys_;
    v1::Footprint footprint_;  // spec_.contacts, declared for every entity when there are some
    // The callback's (one at a time per follower): answers of a message and those to check.
    std::vector<Answer> answers_;
    std::vector<std::pair<Answer, CheckedPosition>> to_check_;
    std::unique_ptr<client::Follower> follower_;
    client::FollowerStats stats_{};  // of the followers closed so far
    std::string target_;
    std::mt19937_64 churn_rng_;
    Clock::time_point reopen_at_ = Clock::time_point::max();
    uint64_t reopened_ = 0, replaced_ = 0;
    std::function<void(Stream&)> on_tick_answered_;
    const HeightChecker* checker_ = nullptr;
    uint64_t ticks_ = 0, sent_ = 0;  // the scheduler's
    Clock::time_point first_planned_{};

    std::mutex mutex_;  // the rest: shared between the scheduler and gRPC's callback thread
    std::array<Clock::time_point, kTickRing> tick_sent_at_{};
    Clock::time_point window_from_ = Clock::time_point::max(),
                      window_to_ = Clock::time_point::max();
    uint64_t answered_ = 0, answered_in_window_ = 0, duplicates_ = 0, out_of_order_ = 0,
             unknown_ = 0, tests_ = 0, checked_ = 0, mismatches_ = 0, errors_ = 0;
    uint64_t by_status_[kLocateStatuses] = {};
    uint64_t ticks_answered_ = 0;
    size_t answered_of_tick_ = 0;
    LatencyHistogram latency_;
    Clock::time_point timeline_origin_ = Clock::time_point::max();
    std::vector<TimelineBin> timeline_;
    std::vector<std::string> mismatch_examples_, error_messages_;
    uint64_t seen_version_ = 0;         // the newest terrain version answers named
    uint64_t version_regressions_ = 0;  // answers naming an older one after it
    std::vector<std::pair<uint64_t, Clock::time_point>> versions_seen_;  // each first seen
};

v1::GetTerrainInfoResponse AskInfo(const std::string& target,
                                   const client::ChannelSecurity& security) {
    client::ChannelOptions options;
    options.security = security;
    auto stub = v1::TerrainService::NewStub(client::MakeChannel(target, options));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    context.set_wait_for_ready(true);
    v1::GetTerrainInfoResponse info;
    const grpc::Status status = stub->GetTerrainInfo(&context, {}, &info);
    if (!status.ok()) {
        throw std::runtime_error("cannot reach " + target + ": " + status.error_message());
    }
    return info;
}

}  // namespace

LoadReport RunLoad(const std::string& target, const LoadSpec& spec) {
    if (spec.entities == 0 || spec.streams == 0 || spec.streams > spec.entities) {
        throw std::runtime_error("need 1 <= streams <= entities");
    }
    if (!spec.closed_loop && !(spec.rate_hz > 0)) {
        throw std::runtime_error("an open-loop run needs a rate > 0");
    }
    if (spec.closed_loop && (spec.stream_lifetime_s > 0 || spec.entity_churn_per_s > 0)) {
        throw std::runtime_error("churn needs an open-loop run");
    }
    const v1::GetTerrainInfoResponse info = AskInfo(target, spec.security);
    LoadReport report;
    report.target = target;
    report.locator = info.locator();
    report.pack_id = info.pack_id();
    const uint32_t per_stream_max = (spec.entities + spec.streams - 1) / spec.streams;
    const uint32_t per_message = spec.batch == 0 ? per_stream_max : spec.batch;
    if (per_message > info.max_batch_updates()) {
        throw std::runtime_error("messages of " + std::to_string(per_message) +
                                 " updates exceed the server's max_batch_updates = " +
                                 std::to_string(info.max_batch_updates()));
    }
    std::unique_ptr<HeightChecker> checker;
    if (!spec.check_pack.empty() && info.locator() != "null") {
        checker = std::make_unique<HeightChecker>(spec.check_pack, info.pack_id(),
                                                  info.terrain_version());
    }
    // The null service (the ceiling) has no terrain to edit.
    const bool editing = spec.edit_every_s > 0 && info.locator() != "null";
    if (editing && (spec.columns || !checker)) {
        throw std::runtime_error("edits during a run (--edit-every) need rows and --check-pack");
    }

    // A margin keeps walkers off the outer border, where float rounding of a client's
    // coordinates could decide between inside and outside.
    const double margin = 1e-6 * std::max(info.max_x() - info.min_x(), info.max_y() - info.min_y());
    const Bounds box{info.min_x() + margin, info.min_y() + margin, info.max_x() - margin,
                     info.max_y() - margin};
    const double step = spec.speed / (spec.rate_hz > 0 ? spec.rate_hz : 10.0);

    const Clock::time_point run_started = Clock::now();
    std::mutex ready_mutex;
    std::condition_variable ready_changed;
    std::vector<Stream*> ready;  // closed loop: streams whose last tick is answered
    std::vector<std::unique_ptr<Stream>> streams;
    uint64_t next_id = 1;
    for (uint32_t s = 0; s < spec.streams; ++s) {
        const uint32_t count = spec.entities / spec.streams + (s < spec.entities % spec.streams);
        streams.push_back(
            std::make_unique<Stream>(streams.size(), next_id, count, box, spec, spec.seed + s));
        next_id += count;
        streams.back()->SetChecker(checker.get());
        streams.back()->Open(target, [&](Stream& done) {
            std::lock_guard lock(ready_mutex);
            ready.push_back(&done);
            ready_changed.notify_one();
        });
    }

    const double period_s = spec.rate_hz > 0 ? 1.0 / spec.rate_hz : 0.0;
    const Clock::time_point start = Clock::now() + std::chrono::milliseconds(100);
    auto at = [&](double seconds) {
        return start +
               std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
    };
    const Clock::time_point window_from = at(spec.warmup_s), window_to = at(spec.duration_s);
    for (auto& s : streams) {
        s->SetWindow(window_from, window_to);
        s->SetTimelineOrigin(start);
    }
    report.origin_unix_s =
        std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch() +
                                      (start - Clock::now()))
            .count();
    report.offered_per_s =
        spec.closed_loop && period_s == 0 ? 0.0 : static_cast<double>(spec.entities) * spec.rate_hz;

    // The schedule: streams by next planned tick, phases spread over one period.
    using Due = std::pair<Clock::time_point, size_t>;
    std::priority_queue<Due, std::vector<Due>, std::greater<>> due;
    for (size_t s = 0; s < streams.size(); ++s) {
        const double phase =
            period_s * static_cast<double>(s) / static_cast<double>(streams.size());
        streams[s]->SetFirstPlanned(at(phase));
        due.emplace(at(phase), s);
    }
    std::vector<Clock::time_point> next_planned(streams.size());
    std::unique_ptr<Editor> editor;
    if (editing) {
        editor = std::make_unique<Editor>(target, spec, box, info.mean_edge_length(), *checker,
                                          start, window_to);
    }
    const double cpu_before = CpuSeconds();
    uint64_t sent = 0;
    while (true) {
        if (spec.closed_loop) {  // answered streams become due again at their planned time
            std::unique_lock lock(ready_mutex);
            for (const Stream* s : ready) {
                due.emplace(std::max(Clock::now(), next_planned[s->index()]), s->index());
            }
            ready.clear();
            if (due.empty()) {
                if (Clock::now() >= window_to) break;
                ready_changed.wait_until(lock, window_to);
                continue;
            }
            if (due.top().first > Clock::now()) {
                ready_changed.wait_until(lock, std::min(due.top().first, window_to));
                if (Clock::now() >= window_to) break;
                continue;
            }
        } else {
            std::this_thread::sleep_until(due.top().first);
        }
        const auto [planned, index] = due.top();
        if (planned >= window_to || (spec.max_updates != 0 && sent >= spec.max_updates)) break;
        due.pop();
        Stream& stream = *streams[index];
        sent += stream.Tick(step, per_message);
        const Clock::time_point next = stream.Planned(stream.ticks() + 1);
        if (spec.closed_loop) {
            next_planned[index] = next;
        } else {
            due.emplace(next, index);
        }
    }
    const Clock::time_point sending_ended = Clock::now();
    // Stopped by the count: answers after the sending count for correctness only.
    const Clock::time_point measured_to = std::min(sending_ended, window_to);
    for (auto& s : streams) s->SetWindow(window_from, measured_to);
    const Clock::time_point flush_deadline =
        sending_ended + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(spec.flush_timeout_s));
    if (editor) editor->Join();
    for (auto& s : streams) (void)s->Flush(flush_deadline);
    report.client_cpu_s = CpuSeconds() - cpu_before;
    report.run_s = std::chrono::duration<double>(Clock::now() - run_started).count();
    report.seconds = std::chrono::duration<double>(measured_to - window_from).count();
    for (auto& s : streams) s->Close();  // every callback has run
    for (auto& s : streams) s->AddTo(report);
    if (editor) {
        // An edit is visible once every stream has answered from its version or a later one.
        report.edits = editor->acks().size();
        report.edit_answer = editor->answer();
        report.edit_retries = editor->retries();
        for (const auto& [version, answered] : editor->acks()) {
            Clock::time_point last = answered;
            bool everywhere = true;
            for (auto& s : streams) {
                const std::optional<Clock::time_point> seen = s->FirstSeen(version);
                if (!seen) {
                    everywhere = false;
                    break;
                }
                last = std::max(last, *seen);
            }
            if (everywhere) {
                report.edit_visible.Record(last - answered);
            } else {
                ++report.edits_never_seen;
            }
        }
        for (const std::string& e : editor->errors()) {
            ++report.errors;
            report.error_messages.push_back(e);
        }
    }
    const uint64_t delivered = report.answered - report.duplicates - report.unknown_entities;
    report.lost = report.sent - std::min(report.sent, delivered);
    report.throughput_per_s =
        report.seconds > 0 ? static_cast<double>(report.answered_in_window) / report.seconds : 0;
    return report;
}

}  // namespace terrain::load
