// Who is calling, and may they: bearer tokens from a file, client certificates (mTLS), or the
// peer's address. docs/security.md describes the tokens file.
//
// Tokens file: one token a line, `NAME TOKEN [SCOPE,...]`; blank lines and lines starting with
// '#' are skipped. NAME names the client in logs, metrics and limits; TOKEN is at least 16
// printable characters; SCOPE is one of query (QueryHeights, SamplePath), follow, admin or *
// (all). Without scopes a token may call everything but admin; every valid token may call
// GetTerrainInfo. A call sends `authorization: Bearer TOKEN`.
#pragma once

#include <grpcpp/server_context.h>
#include <grpcpp/support/status.h>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace terrain::server {

enum class Scope : uint8_t {
    kInfo = 1,    // GetTerrainInfo: every valid token has it
    kQuery = 2,   // QueryHeights, SamplePath
    kFollow = 4,  // Follow
    kAdmin = 8,   // administration (reload, edits)
};

struct TokenEntry {
    std::string name;
    std::string token;
    uint8_t scopes = 0;  // Scope bits
};

// The tokens of `path`. Throws std::runtime_error naming the file and line of any fault: a
// malformed line, a short token, an unknown scope, a name or token given twice, no token at all.
[[nodiscard]] std::vector<TokenEntry> ReadTokensFile(const std::string& path);

// The caller of one RPC.
struct Caller {
    std::string identity;  // "token:NAME", "cert:SUBJECT" or "peer:ADDRESS" (no port)
};

class Authenticator {
  public:
    // No tokens: every caller is let in, named by certificate or address.
    explicit Authenticator(std::vector<TokenEntry> tokens = {});

    [[nodiscard]] bool requires_tokens() const { return !tokens_.empty(); }

    // Who calls in `context`, and whether they may use `needed`: OK and `caller` filled, or
    // UNAUTHENTICATED (no or unknown token) or PERMISSION_DENIED (the token lacks the scope),
    // each with a message.
    [[nodiscard]] grpc::Status Authenticate(const grpc::ServerContextBase& context, Scope needed,
                                            Caller& caller) const;
    // The same outside gRPC (the HTTP API): `authorization` is the header's value, when sent;
    // `fallback` names the caller when the server has no tokens ("cert:..." or "peer:...").
    [[nodiscard]] grpc::Status Authenticate(std::optional<std::string_view> authorization,
                                            const std::string& fallback, Scope needed,
                                            Caller& caller) const;

  private:
    std::vector<TokenEntry> tokens_;
};

// "ipv4:10.1.2.3:5678" -> "ipv4:10.1.2.3", "ipv6:[::1]:5678" -> "ipv6:[::1]": a client's
// connections share an address, not a port.
[[nodiscard]] std::string PeerAddress(const std::string& peer);

}  // namespace terrain::server
