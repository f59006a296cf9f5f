// MakeChannel: a channel to tf-server with the settings its clients want.
#pragma once

#include <grpcpp/channel.h>

#include <chrono>
#include <memory>
#include <string>

namespace terrain::client {

struct ChannelOptions {
    // gRPC's own reconnect backoff after a lost connection (its defaults start at 1 s and grow
    // to 120 s, far slower than a restarted server comes back).
    std::chrono::milliseconds min_reconnect_backoff{100};
    std::chrono::milliseconds max_reconnect_backoff{2000};
    // Largest message received: SamplePath answers run to megabytes. [Limit: <= 2^31 - 1]
    int max_receive_message_bytes = 256 << 20;
};

// An insecure channel to `target` ("host:port", or any gRPC target URI). Never fails: the
// connection is made on first use, and a bad target shows up as UNAVAILABLE then.
[[nodiscard]] std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                                         const ChannelOptions& options = {});

}  // namespace terrain::client
