// Builds against the installed terrain_client package: a TerrainClient and a Follower to a server
// that is not there, each failing as documented.
#include <terrain/client/follower.h>
#include <terrain/client/terrain_client.h>

#include <chrono>
#include <cstdio>

int main() {
    using namespace std::chrono_literals;
    const terrain::client::TerrainClient client("127.0.0.1:1");
    try {
        (void)client.Health("", {.timeout = 2s});
        std::puts("terrain_consumer: a server answered on port 1");
        return 1;
    } catch (const terrain::client::ClientError& e) {
        if (!e.transient()) {
            std::printf("terrain_consumer: unexpected %s\n", e.what());
            return 1;
        }
    }
    terrain::client::FollowerOptions options;
    options.give_up_after = 200ms;
    terrain::client::Follower follower(
        client.channel(), [](const terrain::v1::EntityResult&) {}, options);
    const terrain::client::EntityUpdate update{1, 0.0, 0.0};
    follower.Send({&update, 1});
    if (follower.Flush(std::chrono::steady_clock::now() + 5s)) {
        std::puts("terrain_consumer: answered without a server");
        return 1;
    }
    std::puts("terrain_consumer: ok");
    return 0;
}
