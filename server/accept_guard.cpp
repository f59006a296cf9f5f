#include "accept_guard.h"

#include <dlfcn.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>

namespace terrain::server {
namespace {

std::atomic<uint32_t> g_cap{0};
std::atomic<uint64_t> g_refused{0};
std::atomic<uint64_t> g_exhausted{0};

}  // namespace

void SetAcceptCap(uint32_t cap) { g_cap.store(cap); }
uint64_t AcceptRefusals() { return g_refused.load(); }
uint64_t AcceptExhaustions() { return g_exhausted.load(); }

uint32_t RaiseDescriptorLimit() {
    rlimit limit{};
    if (getrlimit(RLIMIT_NOFILE, &limit) != 0) return 1024;
    if (limit.rlim_cur < limit.rlim_max) {
        rlimit raised = limit;
        raised.rlim_cur = limit.rlim_max;
        if (setrlimit(RLIMIT_NOFILE, &raised) == 0) limit = raised;
    }
    return limit.rlim_cur > UINT32_MAX ? UINT32_MAX : static_cast<uint32_t>(limit.rlim_cur);
}

}  // namespace terrain::server

extern "C" int accept4(int sockfd, sockaddr* addr, socklen_t* addrlen, int flags) {
    using Accept4 = int (*)(int, sockaddr*, socklen_t*, int);
    static const auto real = reinterpret_cast<Accept4>(dlsym(RTLD_NEXT, "accept4"));
    const socklen_t room = addrlen != nullptr ? *addrlen : 0;
    for (;;) {
        if (addrlen != nullptr) *addrlen = room;
        const int fd = real(sockfd, addr, addrlen, flags);
        if (fd < 0) {
            if (errno == EMFILE || errno == ENFILE) {
                terrain::server::g_exhausted.fetch_add(1, std::memory_order_relaxed);
                errno = EAGAIN;
            }
            return fd;
        }
        const uint32_t cap = terrain::server::g_cap.load(std::memory_order_relaxed);
        if (cap == 0 || static_cast<uint32_t>(fd) < cap) return fd;
        close(fd);  // over the cap: the peer sees the connection closed and retries later
        terrain::server::g_refused.fetch_add(1, std::memory_order_relaxed);
    }
}
