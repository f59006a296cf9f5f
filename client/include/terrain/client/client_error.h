// ClientError: how every terrain::client call reports a failed RPC (the library throws it and
// nothing else for server and network errors).
#pragma once

#include <grpcpp/support/status.h>

#include <stdexcept>
#include <string>

namespace terrain::client {

// The canonical name of a gRPC status code ("UNAVAILABLE", "INVALID_ARGUMENT", ...).
[[nodiscard]] const char* StatusCodeName(grpc::StatusCode code);

class ClientError : public std::runtime_error {
  public:
    // `rpc` names the call that failed ("GetTerrainInfo"); what() is
    // "<rpc>: <CODE>: <message>".
    ClientError(std::string rpc, const grpc::Status& status);

    [[nodiscard]] grpc::StatusCode code() const { return code_; }
    // The status message alone, as the server or gRPC gave it.
    [[nodiscard]] const std::string& status_message() const { return message_; }
    [[nodiscard]] const std::string& rpc() const { return rpc_; }
    // Whether the server or the network failed (UNAVAILABLE, DEADLINE_EXCEEDED): retrying later
    // may succeed. Otherwise the request itself was refused.
    [[nodiscard]] bool transient() const;

  private:
    grpc::StatusCode code_;
    std::string message_;
    std::string rpc_;
};

}  // namespace terrain::client
