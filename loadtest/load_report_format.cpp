#include "load_report_format.h"

#include <spdlog/fmt/fmt.h>

#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <nlohmann/json.hpp>

#include "terrain/v1/terrain.pb.h"

namespace terrain::load {
namespace {

double Micros(std::chrono::nanoseconds t) { return static_cast<double>(t.count()) * 1e-3; }

double TestsPerUpdate(const LoadReport& r) {
    uint64_t answers = 0;
    for (size_t s = v1::LOCATE_STATUS_OK; s < kLocateStatuses; ++s) {
        answers += r.by_status[s];  // all but UNSPECIFIED
    }
    return answers == 0 ? 0.0 : static_cast<double>(r.tests) / static_cast<double>(answers);
}

// Rounded for a small file: the JSON is read by scripts and plotted, not re-measured.
double Rounded(double v, double unit) { return std::round(v / unit) * unit; }

nlohmann::json ReportJson(const LoadReport& r) {
    nlohmann::json cdf = nlohmann::json::array();
    const auto points = r.latency.Cdf();
    // At most about 200 points: enough for a plot, small in the JSON.
    const size_t stride = points.size() / 200 + 1;
    for (size_t i = 0; i < points.size(); ++i) {
        if (i % stride != 0 && i + 1 != points.size()) continue;
        cdf.push_back({Rounded(Micros(points[i].first), 1e-3), Rounded(points[i].second, 1e-6)});
    }
    nlohmann::json answers = nlohmann::json::array(), max_latency = nlohmann::json::array();
    for (const TimelineBin& bin : r.timeline) {
        answers.push_back(bin.answers);
        max_latency.push_back(std::round(static_cast<double>(bin.max_latency_ns) * 1e-3));
    }
    char pack_id[17];
    std::snprintf(pack_id, sizeof pack_id, "%016" PRIx64, r.pack_id);
    return {
        {"target", r.target},
        {"locator", r.locator},
        {"pack_id", pack_id},
        {"offered_per_s", Rounded(r.offered_per_s, 0.1)},
        {"seconds", Rounded(r.seconds, 1e-3)},
        {"sent", r.sent},
        {"answered", r.answered},
        {"answered_in_window", r.answered_in_window},
        {"throughput_per_s", Rounded(r.throughput_per_s, 0.1)},
        {"latency_us",
         {{"count", r.latency.count()},
          {"p50", Rounded(Micros(r.latency.Quantile(0.5)), 0.1)},
          {"p90", Rounded(Micros(r.latency.Quantile(0.9)), 0.1)},
          {"p99", Rounded(Micros(r.latency.Quantile(0.99)), 0.1)},
          {"p999", Rounded(Micros(r.latency.Quantile(0.999)), 0.1)},
          {"max", Rounded(Micros(r.latency.max()), 0.1)}}},
        {"latency_cdf_us", cdf},
        {"lost", r.lost},
        {"duplicates", r.duplicates},
        {"out_of_order", r.out_of_order},
        {"unknown_entities", r.unknown_entities},
        {"errors", r.errors},
        {"error_messages", r.error_messages},
        {"statuses",
         {{"ok", r.by_status[v1::LOCATE_STATUS_OK]},
          {"outside", r.by_status[v1::LOCATE_STATUS_OUTSIDE]},
          {"blocked", r.by_status[v1::LOCATE_STATUS_BLOCKED]},
          {"invalid_position", r.by_status[v1::LOCATE_STATUS_INVALID_POSITION]},
          {"nodata", r.by_status[v1::LOCATE_STATUS_NODATA]}}},
        {"tests_per_update", Rounded(TestsPerUpdate(r), 1e-3)},
        {"checked", r.checked},
        {"mismatches", r.mismatches},
        {"mismatch_examples", r.mismatch_examples},
        {"version_regressions", r.version_regressions},
        {"reconnects", r.reconnects},
        {"resent", r.resent},
        {"dropped_duplicates", r.dropped_duplicates},
        {"streams_reopened", r.streams_reopened},
        {"entities_replaced", r.entities_replaced},
        {"stalls", r.stalls},
        {"client_cpu_s", Rounded(r.client_cpu_s, 1e-3)},
        {"run_s", Rounded(r.run_s, 1e-3)},
        {"timeline",
         {{"origin_unix_s", Rounded(r.origin_unix_s, 1e-3)},
          {"bin_s", kTimelineBinSeconds},
          {"answers", answers},
          {"max_latency_us", max_latency}}},
        {"edits",
         {{"count", r.edits},
          {"answer_p50_ms", Rounded(Micros(r.edit_answer.Quantile(0.5)) / 1e3, 1e-3)},
          {"answer_max_ms", Rounded(Micros(r.edit_answer.max()) / 1e3, 1e-3)},
          {"visible_p50_ms", Rounded(Micros(r.edit_visible.Quantile(0.5)) / 1e3, 1e-3)},
          {"visible_max_ms", Rounded(Micros(r.edit_visible.max()) / 1e3, 1e-3)},
          {"never_seen", r.edits_never_seen},
          {"retries", r.edit_retries}}},
        {"correct", r.Correct()},
    };
}

void TableRow(std::string& out, const char* what, const LoadReport& r) {
    fmt::format_to(std::back_inserter(out),
                   "{:<8} {:>12.0f} {:>12.0f} {:>9.1f} {:>9.1f} {:>9.1f} {:>10.1f} {:>6} {:>6} "
                   "{:>6} {:>6} {:>8}/{:<6} {:>7.2f}\n",
                   what, r.offered_per_s, r.throughput_per_s, Micros(r.latency.Quantile(0.5)),
                   Micros(r.latency.Quantile(0.99)), Micros(r.latency.Quantile(0.999)),
                   Micros(r.latency.max()), r.errors, r.lost, r.duplicates, r.out_of_order,
                   r.checked - r.mismatches, r.checked, TestsPerUpdate(r));
}

}  // namespace

std::string FormatTable(const std::string& label, const LoadSpec& spec, const LoadReport& service,
                        const std::optional<LoadReport>& ceiling) {
    std::string out = fmt::format(
        "{}: {} {} over {} streams, {} Hz, {} updates per message as {}, {} loop, {:.1f} s "
        "measured after {:.1f} s warm-up\n",
        label, spec.entities,
        spec.contacts.empty() ? std::string("entities")
                              : fmt::format("bodies on {} contacts", spec.contacts.size()),
        spec.streams, spec.rate_hz,
        spec.batch == 0 ? std::string("a tick") : std::to_string(spec.batch),
        spec.columns ? "columns" : "rows", spec.closed_loop ? "closed" : "open", service.seconds,
        spec.warmup_s);
    out += fmt::format(
        "{:<8} {:>12} {:>12} {:>9} {:>9} {:>9} {:>10} {:>6} {:>6} {:>6} {:>6} {:>15} {:>7}\n", "",
        "offered/s", "answered/s", "p50 us", "p99 us", "p99.9 us", "max us", "errors", "lost",
        "dup", "order", "heights ok", "tests");
    if (ceiling) TableRow(out, "ceiling", *ceiling);
    TableRow(out, "service", service);
    if (ceiling && ceiling->throughput_per_s > 0) {
        out += fmt::format("service / ceiling throughput: {:.3f}\n",
                           service.throughput_per_s / ceiling->throughput_per_s);
    }
    if (service.reconnects + service.resent + service.dropped_duplicates + service.stalls > 0) {
        out += fmt::format(
            "reconnects {}, updates resent {}, duplicate answers dropped {}, stalled streams {}\n",
            service.reconnects, service.resent, service.dropped_duplicates, service.stalls);
    }
    if (service.edits > 0) {
        out += fmt::format(
            "edits: {}, answered in p50 {:.2f} ms (max {:.2f}), visible on every stream p50 "
            "{:.2f} ms (max {:.2f}) after the answer, {} not seen by every stream\n",
            service.edits, Micros(service.edit_answer.Quantile(0.5)) / 1e3,
            Micros(service.edit_answer.max()) / 1e3,
            Micros(service.edit_visible.Quantile(0.5)) / 1e3,
            Micros(service.edit_visible.max()) / 1e3, service.edits_never_seen);
    }
    if (service.streams_reopened + service.entities_replaced > 0) {
        out += fmt::format("churn: streams reopened {}, entities replaced {}\n",
                           service.streams_reopened, service.entities_replaced);
    }
    for (const std::string& m : service.mismatch_examples) out += "mismatch: " + m + "\n";
    for (const std::string& m : service.error_messages) out += "error: " + m + "\n";
    return out;
}

std::string FormatJson(const std::string& label, const LoadSpec& spec, const LoadReport& service,
                       const std::optional<LoadReport>& ceiling) {
    nlohmann::json out = {
        {"label", label},
        {"spec",
         {{"entities", spec.entities},
          {"streams", spec.streams},
          {"rate_hz", spec.rate_hz},
          {"speed", spec.speed},
          {"batch", spec.batch},
          {"wire", spec.columns ? "columns" : "rows"},
          {"duration_s", spec.duration_s},
          {"warmup_s", spec.warmup_s},
          {"mode", spec.closed_loop ? "closed" : "open"},
          {"max_updates", spec.max_updates},
          {"stream_lifetime_s", spec.stream_lifetime_s},
          {"entity_churn_per_s", spec.entity_churn_per_s},
          {"body_contacts", spec.contacts.size()}}},
        {"service", ReportJson(service)},
    };
    if (ceiling) {
        out["ceiling"] = ReportJson(*ceiling);
        out["throughput_ratio"] = ceiling->throughput_per_s > 0
                                      ? service.throughput_per_s / ceiling->throughput_per_s
                                      : 0.0;
    }
    return out.dump() + "\n";
}

}  // namespace terrain::load
