#include "auth.h"

#include <spdlog/fmt/fmt.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "terrain/text_safety.h"

namespace terrain::server {
namespace {

constexpr size_t kMinTokenLength = 16;
constexpr uint8_t kDefaultScopes = static_cast<uint8_t>(Scope::kInfo) |
                                   static_cast<uint8_t>(Scope::kQuery) |
                                   static_cast<uint8_t>(Scope::kFollow);

// Compares without an early exit, so the time taken does not tell how much of a guess was right.
bool ConstantTimeEquals(std::string_view a, std::string_view b) {
    if (a.size() != b.size()) return false;
    unsigned char diff = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        diff |= static_cast<unsigned char>(a[i] ^ b[i]);
    }
    return diff == 0;
}

uint8_t ParseScopes(const std::string& list, const std::string& where) {
    uint8_t scopes = 0;
    std::stringstream items(list);
    std::string item;
    while (std::getline(items, item, ',')) {
        if (item == "query") {
            scopes |= static_cast<uint8_t>(Scope::kQuery);
        } else if (item == "follow") {
            scopes |= static_cast<uint8_t>(Scope::kFollow);
        } else if (item == "admin") {
            scopes |= static_cast<uint8_t>(Scope::kAdmin);
        } else if (item == "*") {
            scopes |= 0x0F;
        } else {
            throw std::runtime_error(where + ": unknown scope '" + EscapeForMessage(item) +
                                     "' (query, follow, admin or *)");
        }
    }
    return static_cast<uint8_t>(scopes | static_cast<uint8_t>(Scope::kInfo));
}

const char* ScopeName(Scope scope) {
    switch (scope) {
        case Scope::kInfo:
            return "info";
        case Scope::kQuery:
            return "query";
        case Scope::kFollow:
            return "follow";
        case Scope::kAdmin:
            return "admin";
    }
    return "?";
}

std::string FirstProperty(const grpc::AuthContext& auth, const char* name) {
    const std::vector<grpc::string_ref> values = auth.FindPropertyValues(name);
    if (values.empty()) return {};
    return {values.front().data(), values.front().size()};
}

}  // namespace

std::vector<TokenEntry> ReadTokensFile(const std::string& path) {
    std::ifstream file(path);
    if (!file) throw std::runtime_error(path + ": cannot read the tokens file");
    std::vector<TokenEntry> tokens;
    std::string line;
    for (int number = 1; std::getline(file, line); ++number) {
        const std::string where = fmt::format("{}:{}", path, number);
        std::istringstream fields(line);
        std::string name, token, scopes, extra;
        if (!(fields >> name) || name.starts_with('#')) continue;
        if (!(fields >> token)) {
            throw std::runtime_error(where + ": expected NAME TOKEN [SCOPE,...]");
        }
        fields >> scopes;
        if (fields >> extra) {
            throw std::runtime_error(where + ": more than NAME TOKEN [SCOPE,...] on the line");
        }
        if (token.size() < kMinTokenLength) {
            throw std::runtime_error(
                fmt::format("{}: the token of '{}' has {} characters; at least {} are needed",
                            where, EscapeForMessage(name), token.size(), kMinTokenLength));
        }
        for (const char c : token) {
            if (c < 0x21 || c > 0x7E) {
                throw std::runtime_error(where + ": a token is printable ASCII without spaces");
            }
        }
        for (const TokenEntry& other : tokens) {
            if (other.name == name) {
                throw std::runtime_error(where + ": the name '" + EscapeForMessage(name) +
                                         "' is given twice");
            }
            if (other.token == token) {
                throw std::runtime_error(where + ": this token is given twice");
            }
        }
        tokens.push_back(
            {name, token, scopes.empty() ? kDefaultScopes : ParseScopes(scopes, where)});
    }
    if (tokens.empty()) throw std::runtime_error(path + ": the tokens file holds no token");
    return tokens;
}

std::string PeerAddress(const std::string& peer) {
    if (peer.starts_with("ipv4:") || peer.starts_with("ipv6:")) {
        const size_t colon = peer.rfind(':');
        if (colon > 5) return peer.substr(0, colon);
    }
    return peer;  // unix: and others name the endpoint already
}

Authenticator::Authenticator(std::vector<TokenEntry> tokens) : tokens_(std::move(tokens)) {}

grpc::Status Authenticator::Authenticate(const grpc::ServerContextBase& context, Scope needed,
                                         Caller& caller) const {
    std::optional<std::string_view> authorization;
    const auto& metadata = context.client_metadata();
    if (const auto found = metadata.find("authorization"); found != metadata.end()) {
        authorization = std::string_view(found->second.data(), found->second.size());
    }
    std::string fallback;
    if (tokens_.empty()) {
        if (const std::shared_ptr<const grpc::AuthContext> auth = context.auth_context();
            auth && auth->IsPeerAuthenticated()) {
            std::string subject = FirstProperty(*auth, "x509_subject");
            if (subject.empty()) subject = FirstProperty(*auth, "x509_common_name");
            if (!subject.empty()) fallback = "cert:" + subject;
        }
        if (fallback.empty()) fallback = "peer:" + PeerAddress(context.peer());
    }
    return Authenticate(authorization, fallback, needed, caller);
}

grpc::Status Authenticator::Authenticate(std::optional<std::string_view> authorization,
                                         const std::string& fallback, Scope needed,
                                         Caller& caller) const {
    if (tokens_.empty()) {
        caller.identity = fallback;
        return grpc::Status::OK;
    }
    if (!authorization) {
        return {grpc::StatusCode::UNAUTHENTICATED,
                "terrain service: this server needs a token: send the metadata "
                "'authorization: Bearer TOKEN'"};
    }
    constexpr std::string_view kBearer = "Bearer ";
    const std::string_view token = authorization->starts_with(kBearer)
                                       ? authorization->substr(kBearer.size())
                                       : std::string_view{};
    const TokenEntry* match = nullptr;
    for (const TokenEntry& entry : tokens_) {  // every entry, so the time says nothing
        if (ConstantTimeEquals(entry.token, token)) match = &entry;
    }
    if (match == nullptr) {
        return {grpc::StatusCode::UNAUTHENTICATED,
                "terrain service: the token is not valid (expected 'authorization: Bearer "
                "TOKEN' with a token of the server's tokens file)"};
    }
    if ((match->scopes & static_cast<uint8_t>(needed)) == 0) {
        return {grpc::StatusCode::PERMISSION_DENIED,
                fmt::format("terrain service: the token of '{}' does not grant the '{}' scope "
                            "this call needs",
                            EscapeForMessage(match->name), ScopeName(needed))};
    }
    caller.identity = "token:" + match->name;
    return grpc::Status::OK;
}

}  // namespace terrain::server
