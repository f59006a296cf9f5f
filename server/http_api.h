// The OpenTopoData-compatible HTTP API on its own port, served by cpp-httplib (Debian's
// libcpp-httplib, linked against OpenSSL 3; Debian 12's civetweb loads OpenSSL 1.1 symbols at run
// time and crashes on a TLS request): GET and POST /v1/<datasets>, GET /health. A fixed pool of
// workers with a bounded queue of 16 (a full queue makes the listener serve the connection itself,
// which holds new ones in the kernel's backlog), read and write timeouts, a cap on POST bodies
// and on keep-alive; the same TLS (and client certificates) and tokens as gRPC; each request's
// locations charged to the client's updates-per-second budget.
#pragma once

#include <memory>
#include <string>
#include <thread>

#include "auth.h"
#include "catalogue.h"
#include "client_accounts.h"
#include "server_config.h"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace terrain::server {

class HttpApi {
  public:
    // Listens on config.http.listen. Throws std::runtime_error when it cannot (naming the
    // address) or the TLS files do not load. Everything passed outlives the API (`config`
    // too: the service's own copy).
    HttpApi(const ServerConfig& config, const LiveCatalogue& catalogue,
            const Authenticator& authenticator, ClientAccounts& accounts);
    ~HttpApi();  // stops: waits for the requests being served
    HttpApi(const HttpApi&) = delete;
    HttpApi& operator=(const HttpApi&) = delete;

    [[nodiscard]] int port() const { return port_; }

  private:
    void Elevation(const httplib::Request& request, httplib::Response& response);

    const ServerConfig& config_;
    const LiveCatalogue& catalogue_;
    const Authenticator& authenticator_;
    ClientAccounts& accounts_;
    std::unique_ptr<httplib::Server> server_;
    std::thread listener_;
    int port_ = 0;
};

}  // namespace terrain::server
