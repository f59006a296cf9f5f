#include "client_test_support.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>

#include "terrain/locators.h"
#include "test_meshes.h"

namespace terrain::client::testing {
namespace {

struct Shared {
    std::shared_ptr<const server::ServedTerrain> served;
    std::unique_ptr<Locator> oracle;
};

const Shared& Get() {
    static const Shared* shared = [] {
        auto* s = new Shared;
        const MeshInput input = terrain::testing::GridInput(40, 30, 10.0, 500000.0, 4000000.0,
                                                            terrain::testing::Hills, /*seed=*/7);
        s->served =
            server::MakeServedTerrain(Terrain::Make(terrain::testing::MustBuild(input)), "nas");
        s->oracle = MakeLocator("brute", s->served->terrain);
        return s;
    }();
    return *shared;
}

sockaddr_in LoopbackAddress(int port) {
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    address.sin_port = htons(static_cast<uint16_t>(port));
    return address;
}

}  // namespace

std::shared_ptr<const server::ServedTerrain> SharedTerrain() { return Get().served; }

const Locator& Oracle() { return *Get().oracle; }

Bounds Inner(double margin) {
    const Bounds b = Get().served->terrain.mesh.bounds();
    return {b.min_x + margin, b.min_y + margin, b.max_x - margin, b.max_y - margin};
}

std::unique_ptr<server::RunningServer> StartServer(int port) { return StartServer({}, port); }

std::unique_ptr<server::RunningServer> StartServer(server::ServerConfig config, int port) {
    config.listen_address = Target(port);
    config.max_batch_updates = kMaxBatch;
    config.max_entities_per_stream = kMaxEntities;
    return server::BuildServer(config, SharedTerrain());
}

int FreePort() {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address = LoopbackAddress(0);
    socklen_t length = sizeof address;
    int port = 0;
    if (bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0 &&
        getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0) {
        port = ntohs(address.sin_port);
    }
    close(fd);
    return port;
}

std::string Target(int port) { return "127.0.0.1:" + std::to_string(port); }

SlowLink::SlowLink(int target_port, std::chrono::milliseconds delay)
    : target_port_(target_port), delay_(delay) {
    listener_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address = LoopbackAddress(0);
    socklen_t length = sizeof address;
    if (listener_ < 0 ||
        bind(listener_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 ||
        listen(listener_, 16) != 0 ||
        getsockname(listener_, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
        ADD_FAILURE() << "SlowLink: cannot listen on a loopback port";
        return;
    }
    port_ = ntohs(address.sin_port);
    acceptor_ = std::thread([this] { Accept(); });
}

SlowLink::~SlowLink() {
    stopping_ = true;
    if (acceptor_.joinable()) acceptor_.join();
    {
        std::lock_guard lock(mu_);
        for (const int fd : sockets_) shutdown(fd, SHUT_RDWR);
    }
    for (std::thread& t : threads_) t.join();
    for (const int fd : sockets_) close(fd);
    if (listener_ >= 0) close(listener_);
}

void SlowLink::Accept() {
    while (!stopping_) {
        pollfd ready{listener_, POLLIN, 0};
        if (poll(&ready, 1, 50) <= 0) continue;
        const int client = accept(listener_, nullptr, nullptr);
        if (client < 0) continue;
        const int server = socket(AF_INET, SOCK_STREAM, 0);
        sockaddr_in address = LoopbackAddress(target_port_);
        if (connect(server, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
            close(client);
            close(server);
            continue;
        }
        std::lock_guard lock(mu_);
        sockets_.push_back(client);
        sockets_.push_back(server);
        threads_.emplace_back([this, client, server] { Pipe(client, server); });
        threads_.emplace_back([this, client, server] { Pipe(server, client); });
    }
}

void SlowLink::Pipe(int from, int to) {
    char buffer[1 << 16];
    for (;;) {
        const ssize_t n = read(from, buffer, sizeof buffer);
        if (n <= 0) break;
        std::this_thread::sleep_for(delay_);
        for (ssize_t sent = 0; sent < n;) {
            const ssize_t k = send(to, buffer + sent, static_cast<size_t>(n - sent), MSG_NOSIGNAL);
            if (k <= 0) {
                shutdown(from, SHUT_RDWR);
                return;
            }
            sent += k;
        }
    }
    shutdown(to, SHUT_WR);
}

Follower::ResultCallback Collector::Callback() {
    return [this](const v1::EntityResult& result) {
        std::lock_guard lock(mu_);
        results_[result.entity_id()].push_back(result);
    };
}

std::map<uint64_t, std::vector<v1::EntityResult>> Collector::Results() const {
    std::lock_guard lock(mu_);
    return results_;
}

int ExpectWalkAnswered(const std::vector<v1::EntityResult>& results, const std::vector<Vec2>& walk,
                       const std::string& label) {
    int failures = 0;
    EXPECT_EQ(results.size(), walk.size()) << label;
    failures += results.size() != walk.size();
    for (size_t i = 0; i < results.size() && i < walk.size(); ++i) {
        const v1::EntityResult& r = results[i];
        const LocateResult expected = Oracle().Locate(walk[i]);
        const bool ok = r.sequence() == i + 1 && r.position().x() == walk[i].x &&
                        r.position().y() == walk[i].y && r.status() == v1::LOCATE_STATUS_OK &&
                        expected.status == LocateStatus::kOk &&
                        r.triangle().triangle() == expected.triangle &&
                        r.triangle().pack_id() == SharedTerrain()->pack_id &&
                        std::abs(r.height() - expected.height) <= 1e-9;
        EXPECT_TRUE(ok) << label << " update " << i << ": sequence " << r.sequence() << " status "
                        << r.status() << " triangle " << r.triangle().triangle() << " (oracle "
                        << expected.triangle << ") height " << r.height() << " (oracle "
                        << expected.height << ")";
        failures += !ok;
        if (failures > 5) break;
    }
    return failures;
}

}  // namespace terrain::client::testing
