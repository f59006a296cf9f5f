#include "load_report_format.h"

#include <spdlog/fmt/fmt.h>

#include <chrono>
#include <iterator>

namespace terrain::load {
namespace {

double Micros(std::chrono::nanoseconds t) { return static_cast<double>(t.count()) * 1e-3; }

std::string JsonString(const std::string& text) {
    std::string out = "\"";
    for (const char c : text) {
        if (c == '"' || c == '\\') {
            out += '\\';
            out += c;
        } else if (static_cast<unsigned char>(c) < 0x20) {
            out += fmt::format("\\u{:04x}", static_cast<int>(c));
        } else {
            out += c;
        }
    }
    return out + "\"";
}

std::string JsonStrings(const std::vector<std::string>& items) {
    std::string out = "[";
    for (size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + JsonString(items[i]);
    return out + "]";
}

double TestsPerUpdate(const LoadReport& r) {
    const uint64_t answers = r.by_status[1] + r.by_status[2] + r.by_status[3] + r.by_status[4];
    return answers == 0 ? 0.0 : static_cast<double>(r.tests) / static_cast<double>(answers);
}

std::string ReportJson(const LoadReport& r) {
    std::string cdf = "[";
    const auto points = r.latency.Cdf();
    // At most about 200 points: enough for a plot, small in the JSON.
    const size_t stride = points.size() / 200 + 1;
    for (size_t i = 0; i < points.size(); ++i) {
        if (i % stride != 0 && i + 1 != points.size()) continue;
        cdf += fmt::format("{}[{:.3f}, {:.6f}]", cdf.size() > 1 ? ", " : "",
                           Micros(points[i].first), points[i].second);
    }
    cdf += "]";
    std::string answers = "[", max_latency = "[";
    for (size_t i = 0; i < r.timeline.size(); ++i) {
        answers += fmt::format("{}{}", i ? ", " : "", r.timeline[i].answers);
        max_latency += fmt::format("{}{:.0f}", i ? ", " : "",
                                   static_cast<double>(r.timeline[i].max_latency_ns) * 1e-3);
    }
    const std::string timeline = fmt::format(
        "{{\"origin_unix_s\": {:.3f}, \"bin_s\": {}, \"answers\": {}], \"max_latency_us\": {}]}}",
        r.origin_unix_s, kTimelineBinSeconds, answers, max_latency);
    return fmt::format(
        "{{\"target\": {}, \"locator\": {}, \"pack_id\": \"{:016x}\", \"offered_per_s\": {:.1f}, "
        "\"seconds\": {:.3f}, \"sent\": {}, \"answered\": {}, \"answered_in_window\": {}, "
        "\"throughput_per_s\": {:.1f}, \"latency_us\": {{\"count\": {}, \"p50\": {:.1f}, "
        "\"p90\": {:.1f}, \"p99\": {:.1f}, \"p999\": {:.1f}, \"max\": {:.1f}}}, "
        "\"latency_cdf_us\": {}, \"lost\": {}, \"duplicates\": {}, \"out_of_order\": {}, "
        "\"unknown_entities\": {}, \"errors\": {}, \"error_messages\": {}, \"statuses\": "
        "{{\"ok\": {}, \"outside\": {}, \"blocked\": {}, \"invalid_position\": {}}}, "
        "\"tests_per_update\": {:.3f}, \"checked\": {}, \"mismatches\": {}, "
        "\"mismatch_examples\": {}, \"reconnects\": {}, \"resent\": {}, "
        "\"dropped_duplicates\": {}, \"client_cpu_s\": {:.3f}, \"run_s\": {:.3f}, "
        "\"timeline\": {}, \"correct\": {}}}",
        JsonString(r.target), JsonString(r.locator), r.pack_id, r.offered_per_s, r.seconds, r.sent,
        r.answered, r.answered_in_window, r.throughput_per_s, r.latency.count(),
        Micros(r.latency.Quantile(0.5)), Micros(r.latency.Quantile(0.9)),
        Micros(r.latency.Quantile(0.99)), Micros(r.latency.Quantile(0.999)),
        Micros(r.latency.max()), cdf, r.lost, r.duplicates, r.out_of_order, r.unknown_entities,
        r.errors, JsonStrings(r.error_messages), r.by_status[1], r.by_status[2], r.by_status[3],
        r.by_status[4], TestsPerUpdate(r), r.checked, r.mismatches,
        JsonStrings(r.mismatch_examples), r.reconnects, r.resent, r.dropped_duplicates,
        r.client_cpu_s, r.run_s, timeline, r.Correct() ? "true" : "false");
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
        "{}: {} entities over {} streams, {} Hz, {} updates per message, {} loop, {:.1f} s "
        "measured after {:.1f} s warm-up\n",
        label, spec.entities, spec.streams, spec.rate_hz,
        spec.batch == 0 ? std::string("a tick") : std::to_string(spec.batch),
        spec.closed_loop ? "closed" : "open", service.seconds, spec.warmup_s);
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
    if (service.reconnects + service.resent + service.dropped_duplicates > 0) {
        out += fmt::format("reconnects {}, updates resent {}, duplicate answers dropped {}\n",
                           service.reconnects, service.resent, service.dropped_duplicates);
    }
    for (const std::string& m : service.mismatch_examples) out += "mismatch: " + m + "\n";
    for (const std::string& m : service.error_messages) out += "error: " + m + "\n";
    return out;
}

std::string FormatJson(const std::string& label, const LoadSpec& spec, const LoadReport& service,
                       const std::optional<LoadReport>& ceiling) {
    std::string out = fmt::format(
        "{{\"label\": {}, \"spec\": {{\"entities\": {}, \"streams\": {}, \"rate_hz\": {}, "
        "\"speed\": {}, \"batch\": {}, \"duration_s\": {}, \"warmup_s\": {}, \"mode\": \"{}\", "
        "\"max_updates\": {}}}, \"service\": {}",
        JsonString(label), spec.entities, spec.streams, spec.rate_hz, spec.speed, spec.batch,
        spec.duration_s, spec.warmup_s, spec.closed_loop ? "closed" : "open", spec.max_updates,
        ReportJson(service));
    if (ceiling) {
        out += ", \"ceiling\": " + ReportJson(*ceiling);
        out += fmt::format(", \"throughput_ratio\": {:.4f}",
                           ceiling->throughput_per_s > 0
                               ? service.throughput_per_s / ceiling->throughput_per_s
                               : 0.0);
    }
    return out + "}\n";
}

}  // namespace terrain::load
