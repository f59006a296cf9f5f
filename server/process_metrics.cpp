#include "process_metrics.h"

#include <sys/resource.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>

namespace terrain::server {
namespace {

// The fields of /proc/self/stat after the command name (which may hold spaces and parentheses,
// so the split is at the last ')'): fields[0] is the state, field 3 of proc(5).
std::vector<std::string> StatFields() {
    std::ifstream in("/proc/self/stat");
    const std::string line{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    const size_t close = line.rfind(')');
    if (close == std::string::npos) return {};
    std::istringstream rest(line.substr(close + 1));
    return {std::istream_iterator<std::string>(rest), std::istream_iterator<std::string>()};
}

std::optional<double> Field(const std::vector<std::string>& fields, size_t proc5_number) {
    const size_t i = proc5_number - 3;  // proc(5) numbers fields from 1; state is field 3
    if (i >= fields.size()) return std::nullopt;
    try {
        return std::stod(fields[i]);
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

// The machine's boot time (seconds since the epoch), from /proc/stat's btime.
std::optional<double> BootTime() {
    std::ifstream in("/proc/stat");
    std::string key;
    double value = 0;
    while (in >> key) {
        if (key == "btime" && in >> value) return value;
        in.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
    }
    return std::nullopt;
}

}  // namespace

ProcessSample SampleProcess() {
    ProcessSample sample;
    const std::vector<std::string> fields = StatFields();
    const long ticks = sysconf(_SC_CLK_TCK);
    const long page = sysconf(_SC_PAGESIZE);
    const std::optional<double> utime = Field(fields, 14), stime = Field(fields, 15);
    if (utime && stime && ticks > 0) {
        sample.cpu_seconds = (*utime + *stime) / static_cast<double>(ticks);
    }
    sample.threads = Field(fields, 20);
    if (const std::optional<double> start = Field(fields, 22); start && ticks > 0) {
        if (const std::optional<double> boot = BootTime()) {
            sample.start_time_seconds = *boot + *start / static_cast<double>(ticks);
        }
    }
    sample.virtual_bytes = Field(fields, 23);
    if (const std::optional<double> rss = Field(fields, 24); rss && page > 0) {
        sample.resident_bytes = *rss * static_cast<double>(page);
    }
    std::error_code error;
    double open = 0;
    for (auto it = std::filesystem::directory_iterator("/proc/self/fd", error);
         !error && it != std::filesystem::directory_iterator(); it.increment(error)) {
        ++open;
    }
    if (!error) sample.open_fds = open - 1;  // less the directory iterator's own descriptor
    rlimit limit{};
    if (getrlimit(RLIMIT_NOFILE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY) {
        sample.max_fds = static_cast<double>(limit.rlim_cur);
    }
    return sample;
}

std::vector<prometheus::MetricFamily> ProcessMetrics::Collect() const {
    const ProcessSample s = SampleProcess();
    std::vector<prometheus::MetricFamily> out;
    auto add = [&out](const char* name, prometheus::MetricType type, const char* help,
                      const std::optional<double>& value) {
        if (!value) return;
        prometheus::MetricFamily& family = out.emplace_back();
        family.name = name;
        family.help = help;
        family.type = type;
        prometheus::ClientMetric& m = family.metric.emplace_back();
        (type == prometheus::MetricType::Counter ? m.counter.value : m.gauge.value) = *value;
    };
    using prometheus::MetricType;
    add("process_cpu_seconds_total", MetricType::Counter,
        "Total user and system CPU time spent in seconds.", s.cpu_seconds);
    add("process_resident_memory_bytes", MetricType::Gauge, "Resident memory size in bytes.",
        s.resident_bytes);
    add("process_virtual_memory_bytes", MetricType::Gauge, "Virtual memory size in bytes.",
        s.virtual_bytes);
    add("process_start_time_seconds", MetricType::Gauge,
        "Start time of the process since unix epoch in seconds.", s.start_time_seconds);
    add("process_threads", MetricType::Gauge, "Number of OS threads in the process.", s.threads);
    add("process_open_fds", MetricType::Gauge, "Number of open file descriptors.", s.open_fds);
    add("process_max_fds", MetricType::Gauge, "Maximum number of open file descriptors.",
        s.max_fds);
    return out;
}

}  // namespace terrain::server
