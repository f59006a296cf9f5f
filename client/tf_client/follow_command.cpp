// tf-client follow: entities walking over the terrain through one Follower, each result printed
// as it comes (or only a summary).
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "commands.h"
#include "input.h"
#include "output.h"
#include "terrain/client/follower.h"
#include "terrain/client/result_queue.h"
#include "terrain/tools/random_waypoint.h"

namespace tf_client {
namespace {

namespace v1 = terrain::v1;
using terrain::client::EntityUpdate;
using terrain::client::Point;
using Clock = std::chrono::steady_clock;

// Random-waypoint walkers (terrain::tools, the model of every benchmark and load test).
class Walkers {
  public:
    Walkers(int count, const terrain::Bounds& box, double step, uint64_t seed)
        : step_(step),
          walkers_(terrain::tools::RandomWaypointWalkers(box, static_cast<size_t>(count), seed)) {}
    // Every walker's position now, then moves them all one step.
    std::vector<Point> Step() {
        std::vector<Point> now;
        now.reserve(walkers_.size());
        for (terrain::tools::RandomWaypointWalker& w : walkers_) {
            now.push_back({w.position().x, w.position().y});
            (void)w.Step(step_);
        }
        return now;
    }

  private:
    double step_;
    std::vector<terrain::tools::RandomWaypointWalker> walkers_;
};

struct Summary {
    std::array<uint64_t, v1::LocateStatus_ARRAYSIZE> by_status{};  // v1::LocateStatus order
    uint64_t results = 0, tests = 0;

    void Add(const v1::EntityResult& r) {
        ++results;
        tests += r.tests();
        const auto s = static_cast<size_t>(r.status());
        if (s < by_status.size()) ++by_status[s];
    }
};

JsonObject BodyJson(const v1::BodyResult& body) {
    JsonObject o;
    std::vector<JsonObject> contacts;
    for (const v1::ContactGround& c : body.contacts()) {
        JsonObject contact;
        contact.Add("x", c.position().x())
            .Add("y", c.position().y())
            .Add("status", StatusName(c.status()))
            .Add("height", c.height());
        contacts.push_back(std::move(contact));
    }
    o.Add("contacts", contacts);
    if (body.has_pose()) {
        JsonObject pose;
        pose.Add("height", body.pose().height())
            .Add("pitch_degrees", body.pose().pitch() * (180 / M_PI))
            .Add("roll_degrees", body.pose().roll() * (180 / M_PI))
            .Add("clearance", body.pose().clearance());
        o.Add("pose", pose);
    }
    if (body.has_highest()) {
        JsonObject highest;
        highest.Add("x", body.highest().position().x())
            .Add("y", body.highest().position().y())
            .Add("height", body.highest().height())
            .Add("triangles", body.highest().triangles());
        o.Add("highest", highest);
    }
    if (body.has_blocked_contact()) o.Add("blocked_contact", body.blocked_contact());
    return o;
}

void PrintResult(const v1::EntityResult& r, bool json) {
    if (json) {
        JsonObject o;
        o.Add("entity", r.entity_id())
            .Add("sequence", r.sequence())
            .Add("x", r.position().x())
            .Add("y", r.position().y())
            .Add("status", StatusName(r.status()))
            .Add("height", r.height());
        if (r.has_triangle()) o.Add("triangle", r.triangle().triangle());
        o.Add("slope_degrees", r.slope_degrees()).Add("tests", r.tests());
        if (r.has_body()) o.Add("body", BodyJson(r.body()));
        std::printf("%s\n", o.Render().c_str());
        return;
    }
    const std::string triangle = r.has_triangle() ? std::to_string(r.triangle().triangle()) : "-";
    std::printf("%8llu  %8llu  %16.3f  %16.3f  %-16s  %12s  %10s  %5u\n",
                static_cast<unsigned long long>(r.entity_id()),
                static_cast<unsigned long long>(r.sequence()), r.position().x(), r.position().y(),
                StatusName(r.status()).c_str(), Fixed(r.height(), 3).c_str(), triangle.c_str(),
                r.tests());
}

}  // namespace

int Follow(const Global& global, const FollowArgs& args) {
    if (args.path.empty() && (args.entities < 1 || args.steps < 1)) {
        throw InputError("--entities and --steps must be at least 1");
    }
    if (!(args.step_length >= 0) || !(args.rate_hz >= 0)) {
        throw InputError("--step-length and --rate must not be negative");
    }
    const std::vector<Point> path =
        args.path.empty() ? std::vector<Point>{} : ReadPoints(args.path);
    if (!args.path.empty() && path.empty()) throw InputError(args.path + ": no points");
    if (global.frame.kind_case() != v1::Frame::KIND_NOT_SET && args.path.empty()) {
        throw InputError("--frame and --local apply to --path: random walks are in the source CRS");
    }
    if (global.datasets.size() > 1) throw InputError("follow takes one --dataset");
    std::optional<v1::Footprint> footprint;
    if (!args.contacts.empty() || args.radius != 0) {
        if (!args.contacts.empty() && args.radius != 0) {
            throw InputError("--contacts or --radius: a body stands on one or the other");
        }
        footprint.emplace();
        for (const Point c : ParsePairs(Words(args.contacts))) {
            v1::Point2& p = *footprint->add_contacts();
            p.set_x(c.x);
            p.set_y(c.y);
        }
        footprint->set_radius(args.radius);
    }

    const terrain::client::TerrainClient client(global.Channel());
    const v1::GetTerrainInfoResponse info = client.Info(global.Call());
    const size_t batch = std::max<uint32_t>(1, info.max_batch_updates());
    const double step = args.step_length > 0 ? args.step_length : info.mean_edge_length();
    // Inside the bounds by a hair, so that a walker does not start on the border.
    const double mx = (info.max_x() - info.min_x()) * 1e-6,
                 my = (info.max_y() - info.min_y()) * 1e-6;
    Walkers walkers(args.path.empty() ? args.entities : 0,
                    {info.min_x() + mx, info.min_y() + my, info.max_x() - mx, info.max_y() - my},
                    step, args.seed);
    const size_t steps = args.path.empty() ? static_cast<size_t>(args.steps) : path.size();
    // The heading of a body: the direction it last travelled (east before it has moved).
    std::vector<Point> last;
    std::vector<double> headings;
    auto heading_of = [&](size_t e, Point now) {
        if (e >= last.size()) {
            last.resize(e + 1, now);
            headings.resize(e + 1, 0);
        }
        if (now.x != last[e].x || now.y != last[e].y) {
            headings[e] = std::atan2(now.y - last[e].y, now.x - last[e].x);
        }
        last[e] = now;
        return headings[e];
    };

    terrain::client::ResultQueue queue;
    std::mutex error_mu;
    std::optional<grpc::Status> error;
    terrain::client::FollowerOptions options;
    options.give_up_after = global.Call().timeout;
    options.frame = global.frame;
    if (!global.datasets.empty()) options.dataset = global.datasets.front();
    terrain::client::Follower follower(client.channel(), queue.Callback(), options,
                                       [&](const grpc::Status& status) {
                                           std::lock_guard lock(error_mu);
                                           error = status;
                                       });
    auto failed = [&] {
        std::lock_guard lock(error_mu);
        return error.has_value();
    };

    Summary summary;
    const bool print = !args.summary;
    if (print && !global.json) {
        std::printf("%8s  %8s  %16s  %16s  %-16s  %12s  %10s  %5s\n", "entity", "step", "x", "y",
                    "status", "height", "triangle", "tests");
    }
    auto drain = [&] {
        while (std::optional<v1::EntityResult> r = queue.TryPop()) {
            summary.Add(*r);
            if (print) PrintResult(*r, global.json);
        }
    };

    const Clock::time_point start = Clock::now();
    std::vector<EntityUpdate> updates;
    for (size_t s = 0; s < steps && !failed(); ++s) {
        if (args.rate_hz > 0) {
            std::this_thread::sleep_until(
                start + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(static_cast<double>(s) / args.rate_hz)));
        }
        updates.clear();
        if (args.path.empty()) {
            const std::vector<Point> now = walkers.Step();
            for (size_t e = 0; e < now.size(); ++e) {
                updates.push_back({e + 1, now[e].x, now[e].y, heading_of(e, now[e])});
            }
        } else {
            updates.push_back({1, path[s].x, path[s].y, heading_of(0, path[s])});
        }
        if (footprint && s == 0) {
            for (const EntityUpdate& u : updates) follower.DeclareBody(u.entity_id, *footprint);
        }
        for (size_t i = 0; i < updates.size(); i += batch) {
            follower.Send(std::span(updates).subspan(i, std::min(batch, updates.size() - i)));
        }
        drain();
    }
    const bool flushed = follower.Flush(Clock::now() + global.Call().timeout);
    drain();
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    const terrain::client::FollowerStats stats = follower.stats();

    if (args.summary) {
        const double per_update = summary.results == 0 ? 0.0
                                                       : static_cast<double>(summary.tests) /
                                                             static_cast<double>(summary.results);
        if (global.json) {
            JsonObject o;
            o.Add("sent", stats.sent_updates)
                .Add("answered", stats.answered)
                .Add("ok", summary.by_status[v1::LOCATE_STATUS_OK])
                .Add("outside", summary.by_status[v1::LOCATE_STATUS_OUTSIDE])
                .Add("blocked", summary.by_status[v1::LOCATE_STATUS_BLOCKED])
                .Add("invalid_position", summary.by_status[v1::LOCATE_STATUS_INVALID_POSITION])
                .Add("nodata", summary.by_status[v1::LOCATE_STATUS_NODATA])
                .Add("tests_per_update", per_update)
                .Add("reconnects", stats.reconnects)
                .Add("resent_updates", stats.resent_updates)
                .Add("duplicates_dropped", stats.duplicates_dropped)
                .Add("seconds", seconds)
                .Add("updates_per_second",
                     seconds > 0 ? static_cast<double>(stats.answered) / seconds : 0.0);
            std::printf("%s\n", o.Render().c_str());
        } else {
            Table t({"measure", "value"});
            t.Add({"sent", std::to_string(stats.sent_updates)});
            t.Add({"answered", std::to_string(stats.answered)});
            t.Add({"ok", std::to_string(summary.by_status[v1::LOCATE_STATUS_OK])});
            t.Add({"outside", std::to_string(summary.by_status[v1::LOCATE_STATUS_OUTSIDE])});
            t.Add({"blocked", std::to_string(summary.by_status[v1::LOCATE_STATUS_BLOCKED])});
            t.Add({"invalid_position",
                   std::to_string(summary.by_status[v1::LOCATE_STATUS_INVALID_POSITION])});
            t.Add({"nodata", std::to_string(summary.by_status[v1::LOCATE_STATUS_NODATA])});
            t.Add({"tests_per_update", Fixed(per_update, 3)});
            t.Add({"reconnects", std::to_string(stats.reconnects)});
            t.Add({"resent_updates", std::to_string(stats.resent_updates)});
            t.Add({"duplicates_dropped", std::to_string(stats.duplicates_dropped)});
            t.Add({"seconds", Fixed(seconds, 3)});
            t.Add({"updates_per_second",
                   Fixed(seconds > 0 ? static_cast<double>(stats.answered) / seconds : 0.0, 0)});
            t.Print(stdout);
        }
    }
    std::fflush(stdout);
    {
        std::lock_guard lock(error_mu);
        if (error) throw terrain::client::ClientError("Follow", *error);
    }
    if (!flushed) {
        std::fprintf(stderr, "tf-client: follow: %llu of %llu updates unanswered after %g s\n",
                     static_cast<unsigned long long>(stats.sent_updates - stats.answered),
                     static_cast<unsigned long long>(stats.sent_updates), global.timeout_seconds);
        return kFailed;
    }
    return kOk;
}

}  // namespace tf_client
