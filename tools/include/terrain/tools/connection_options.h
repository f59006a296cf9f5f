// The options every client command takes to reach tf-server: the address, TLS (CA, client
// certificate, server name) and a bearer token, each also an environment variable.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "terrain/client/channel.h"

namespace terrain::tools {

struct ConnectionFlags {
    bool tls = false;
    std::string ca_file, cert_file, key_file, server_name;
    std::string token_file;  // a file whose first line is the token
    bool insecure = false;
};

// Adds --tls, --tls-ca, --tls-cert, --tls-key, --tls-server-name, --token-file (TERRAIN_TOKEN
// holds a token directly) and --insecure, in the group "Connection".
void AddConnectionOptions(CLI::App& app, ConnectionFlags& flags);

// The channel security the flags ask for; the token from --token-file, else TERRAIN_TOKEN.
// Throws std::runtime_error when the token file cannot be read or holds no token.
[[nodiscard]] client::ChannelSecurity ChannelSecurityFrom(const ConnectionFlags& flags);

}  // namespace terrain::tools
