// How tf-server meets the network: its credentials (plaintext, TLS, mTLS) and gRPC's channel
// arguments for keepalive, idle and age limits, handshake timeouts and port reuse.
#pragma once

#include <grpcpp/security/server_credentials.h>
#include <grpcpp/server_builder.h>

#include <memory>
#include <string>

#include "server_config.h"

namespace terrain::server {

// Plaintext, or TLS from tls's files, checked first (readable, PEM, the key matching the
// certificate, the certificate valid now) so that a mistake is named at start and not found at
// the first handshake. Throws std::runtime_error naming the file.
[[nodiscard]] std::shared_ptr<grpc::ServerCredentials> MakeServerCredentials(const TlsConfig& tls);

// Sets config.connections' limits as channel arguments, turns SO_REUSEPORT off (a second server
// on a busy port must fail, not share it) and sets the message size limit.
void ApplyTransportLimits(grpc::ServerBuilder& builder, const ServerConfig& config);

// The file's bytes. Throws std::runtime_error naming the file and `what` it should be.
[[nodiscard]] std::string ReadCredentialFile(const std::string& path, const char* what);

}  // namespace terrain::server
