// MakeChannel: a channel to tf-server with the settings its clients want: reconnect backoff,
// message size, transport security (TLS, a client certificate for mTLS) and a bearer token.
#pragma once

#include <grpcpp/channel.h>

#include <chrono>
#include <memory>
#include <string>

namespace terrain::client {

// How the channel proves who it talks to, and who it is.
struct ChannelSecurity {
    bool tls = false;         // TLS; implied by any file below
    std::string ca_file{};    // PEM CA certificates to trust; empty: the system's roots
    std::string cert_file{};  // PEM client certificate (mTLS), with key_file
    std::string key_file{};   // its private key
    // The name the server's certificate must carry; empty: the target's host name.
    std::string server_name{};
    // Sent as "authorization: Bearer TOKEN" on every call; empty: none.
    std::string token{};
    // Allow the token over plaintext to a target that is not loopback (it can be read on the way).
    bool insecure = false;

    [[nodiscard]] bool uses_tls() const {
        return tls || !ca_file.empty() || !cert_file.empty() || !key_file.empty();
    }
};

struct ChannelOptions {
    // gRPC's own reconnect backoff after a lost connection (its defaults start at 1 s and grow
    // to 120 s, far slower than a restarted server comes back).
    std::chrono::milliseconds min_reconnect_backoff{100};
    std::chrono::milliseconds max_reconnect_backoff{2000};
    // How long one connection attempt (TCP, TLS, the server's HTTP/2 SETTINGS) may take: a few
    // round trips, so seconds over a slow link. gRPC's default; an unreachable server is still
    // reported at once (connection refused) and a silent one when the call's deadline ends.
    std::chrono::milliseconds connect_timeout{20'000};
    // Largest message received: SamplePath answers run to megabytes. [Limit: <= 2^31 - 1]
    int max_receive_message_bytes = 256 << 20;
    // A connection of its own, not shared with other channels to the same target (as separate
    // participants would have; a load generator wants that).
    bool own_connection = false;
    // Pings a connection this long without traffic, and drops it when a ping goes unanswered
    // for keepalive_timeout: a server that vanished (power, partition) is noticed. tf-server
    // accepts pings every 10 s at most (--min-client-ping-seconds). 0: no pings.
    std::chrono::milliseconds keepalive{30'000};
    std::chrono::milliseconds keepalive_timeout{10'000};
    ChannelSecurity security{};
};

// A channel to `target` ("host:port", or any gRPC target URI). Never fails for the network (the
// connection is made on first use, and a bad target shows up as UNAVAILABLE then); throws
// ClientError INVALID_ARGUMENT when a TLS file cannot be read, a certificate comes without its
// key, or a token would go over plaintext beyond loopback without `security.insecure`.
[[nodiscard]] std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                                         const ChannelOptions& options = {});

// Whether `target` ("host:port", "dns:///host:port", "unix:...") names this machine only.
[[nodiscard]] bool IsLoopbackTarget(const std::string& target);

}  // namespace terrain::client
