// CPU pinning for --cpus: the one thread knob that holds with gRPC's callback API, whose thread
// pools gRPC 1.51 sizes by itself (ResourceQuota::SetMaxThreads caps only the sync API).
#pragma once

#include <cstdint>
#include <string>

namespace terrain::server {

// Pins every thread of this process, and so every thread it starts later, to the first `count`
// CPUs it may run on now. Returns the CPUs as a list ("0-1", "3"); throws std::runtime_error
// when fewer than `count` CPUs are available or the kernel refuses.
std::string PinProcessToCpus(uint32_t count);

}  // namespace terrain::server
