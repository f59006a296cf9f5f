#include "terrain/tools/connection_options.h"

#include <cstdlib>
#include <fstream>
#include <stdexcept>

namespace terrain::tools {
namespace {

std::string Trimmed(std::string s) {
    const char* space = " \t\r\n";
    s.erase(0, s.find_first_not_of(space));
    s.erase(s.find_last_not_of(space) + 1);
    return s;
}

}  // namespace

void AddConnectionOptions(CLI::App& app, ConnectionFlags& flags) {
    constexpr const char* kGroup = "Connection";
    app.add_flag("--tls", flags.tls, "TLS to the server (trusting the system's CAs)")
        ->envname("TERRAIN_TLS")
        ->group(kGroup);
    app.add_option("--tls-ca", flags.ca_file, "PEM CA certificates to trust (implies --tls)")
        ->envname("TERRAIN_TLS_CA")
        ->group(kGroup);
    // Not TERRAIN_TLS_CERT and TERRAIN_TLS_KEY: those are tf-server's own certificate, and a
    // client command (the image's health check) may run beside it with the same environment.
    app.add_option("--tls-cert", flags.cert_file, "PEM client certificate, for mTLS")
        ->envname("TERRAIN_CLIENT_CERT")
        ->group(kGroup);
    app.add_option("--tls-key", flags.key_file, "PEM private key of --tls-cert")
        ->envname("TERRAIN_CLIENT_KEY")
        ->group(kGroup);
    app.add_option("--tls-server-name", flags.server_name,
                   "Name the server's certificate must carry (default: the host)")
        ->envname("TERRAIN_TLS_SERVER_NAME")
        ->group(kGroup);
    app.add_option("--token-file", flags.token_file,
                   "File holding a bearer token (TERRAIN_TOKEN may hold the token itself)")
        ->envname("TERRAIN_TOKEN_FILE")
        ->group(kGroup);
    app.add_flag("--insecure", flags.insecure,
                 "Allow a token over plaintext to a server that is not on loopback")
        ->envname("TERRAIN_INSECURE")
        ->group(kGroup);
}

client::ChannelSecurity ChannelSecurityFrom(const ConnectionFlags& flags) {
    client::ChannelSecurity s;
    s.tls = flags.tls;
    s.ca_file = flags.ca_file;
    s.cert_file = flags.cert_file;
    s.key_file = flags.key_file;
    s.server_name = flags.server_name;
    s.insecure = flags.insecure;
    if (!flags.token_file.empty()) {
        std::ifstream file(flags.token_file);
        std::string line;
        if (!file || !std::getline(file, line) || Trimmed(line).empty()) {
            throw std::runtime_error("cannot read a token from " + flags.token_file);
        }
        s.token = Trimmed(line);
    } else if (const char* token = std::getenv("TERRAIN_TOKEN"); token != nullptr) {
        s.token = Trimmed(token);
    }
    return s;
}

}  // namespace terrain::tools
