// The accept guard: tf-server's own accept4, which gRPC's listener calls (this binary's symbol
// comes before libc's). gRPC 1.51 closes a listening socket for good when accept fails with
// EMFILE, and it has no connection cap; the guard gives both:
// - a connection accepted on a descriptor numbered at or above the cap is closed at once (Linux
//   hands out the lowest free number, so a number >= cap means cap descriptors are open);
// - EMFILE and ENFILE become EAGAIN, so gRPC waits for the next connection instead of giving up.
#pragma once

#include <cstdint>

namespace terrain::server {

// Descriptors at or above `cap` are refused at accept; 0 turns the guard off (the default).
void SetAcceptCap(uint32_t cap);
// Connections closed at accept for the cap, and accepts that found the descriptor table full.
[[nodiscard]] uint64_t AcceptRefusals();
[[nodiscard]] uint64_t AcceptExhaustions();

// Raises the soft descriptor limit to the hard one; returns the new soft limit.
uint32_t RaiseDescriptorLimit();

}  // namespace terrain::server
