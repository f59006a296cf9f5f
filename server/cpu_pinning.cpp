#include "cpu_pinning.h"

#include <sched.h>
#include <sys/types.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace terrain::server {

std::string PinProcessToCpus(uint32_t count) {
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    if (sched_getaffinity(0, sizeof allowed, &allowed) != 0) {
        throw std::runtime_error(std::string("--cpus: cannot read the CPU affinity: ") +
                                 std::strerror(errno));
    }
    const int available = CPU_COUNT(&allowed);
    if (static_cast<int>(count) > available) {
        throw std::runtime_error("--cpus " + std::to_string(count) + ": only " +
                                 std::to_string(available) + " CPUs are available");
    }
    cpu_set_t chosen;
    CPU_ZERO(&chosen);
    std::string list;
    for (size_t cpu = 0, taken = 0; cpu < CPU_SETSIZE && taken < count; ++cpu) {
        if (!CPU_ISSET(cpu, &allowed)) continue;
        CPU_SET(cpu, &chosen);
        list += (list.empty() ? "" : ",") + std::to_string(cpu);
        ++taken;
    }
    // sched_setaffinity applies to one thread; threads started afterwards inherit it, so every
    // thread alive now (spdlog's, gRPC's, if any) is pinned too.
    for (const auto& task : std::filesystem::directory_iterator("/proc/self/task")) {
        const auto tid = static_cast<pid_t>(std::stol(task.path().filename().string()));
        if (sched_setaffinity(tid, sizeof chosen, &chosen) != 0 && errno != ESRCH) {
            throw std::runtime_error(std::string("--cpus: cannot pin thread: ") +
                                     std::strerror(errno));
        }
    }
    return list;
}

}  // namespace terrain::server
