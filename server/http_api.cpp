#include "http_api.h"

#include <httplib.h>
#include <openssl/ssl.h>
#include <openssl/x509.h>
#include <spdlog/spdlog.h>

#include <charconv>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "elevation_api.h"
#include "terrain/text_safety.h"

namespace terrain::server {
namespace {

constexpr size_t kQueuedConnections = 16;

// httplib's ThreadPool queues without bound: a flood of connections would hold a descriptor
// each. Here a full queue runs the job on the listener's thread instead, so the listener stops
// accepting until a worker is free and the kernel's backlog holds the rest.
class BoundedPool final : public httplib::TaskQueue {
  public:
    explicit BoundedPool(size_t workers) {
        for (size_t i = 0; i < workers; ++i) threads_.emplace_back([this] { Work(); });
    }
    ~BoundedPool() override { shutdown(); }

    void enqueue(std::function<void()> job) override {
        {
            std::unique_lock lock(mutex_);
            if (jobs_.size() < kQueuedConnections && !stopping_) {
                jobs_.push_back(std::move(job));
                ready_.notify_one();
                return;
            }
        }
        job();  // backpressure: the listener serves it
    }

    void shutdown() override {
        {
            std::lock_guard lock(mutex_);
            if (stopping_) return;
            stopping_ = true;
            ready_.notify_all();
        }
        for (std::thread& t : threads_) t.join();
    }

  private:
    void Work() {
        for (;;) {
            std::function<void()> job;
            {
                std::unique_lock lock(mutex_);
                ready_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
                if (jobs_.empty()) return;  // stopping, and nothing left to serve
                job = std::move(jobs_.front());
                jobs_.pop_front();
            }
            job();
        }
    }

    std::mutex mutex_;
    std::condition_variable ready_;
    std::deque<std::function<void()>> jobs_;
    std::vector<std::thread> threads_;
    bool stopping_ = false;
};

void SendJson(httplib::Response& response, const ElevationAnswer& answer) {
    response.status = answer.http_status;
    response.set_header("Cache-Control", "no-store");
    response.set_content(answer.body, "application/json");
}

// The client certificate's subject, when the peer sent one (mTLS).
std::string CertificateSubject(const httplib::Request& request) {
    if (request.ssl == nullptr) return "";
    X509* certificate = SSL_get1_peer_certificate(request.ssl);
    if (certificate == nullptr) return "";
    char subject[512];
    X509_NAME_oneline(X509_get_subject_name(certificate), subject, sizeof subject);
    X509_free(certificate);
    return subject;
}

std::pair<std::string, int> HostPort(const std::string& address) {
    const size_t colon = address.rfind(':');
    if (colon == std::string::npos || colon == 0) {
        throw std::runtime_error("--http-listen '" + EscapeForMessage(address) +
                                 "' is not host:port (or off)");
    }
    std::string host = address.substr(0, colon);
    if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
        host = host.substr(1, host.size() - 2);
    }
    int port = -1;
    const std::string digits = address.substr(colon + 1);
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), port);
    if (error != std::errc() || end != digits.data() + digits.size() || port < 0 || port > 65535) {
        throw std::runtime_error("--http-listen '" + EscapeForMessage(address) +
                                 "': the port is not a number in [0, 65535]");
    }
    return {host, port};
}

}  // namespace

HttpApi::HttpApi(const ServerConfig& config, const LiveCatalogue& catalogue,
                 const Authenticator& authenticator, ClientAccounts& accounts)
    : config_(config), catalogue_(catalogue), authenticator_(authenticator), accounts_(accounts) {
    const HttpConfig& http = config.http;
    const auto [host, port] = HostPort(http.listen);
    if (config.tls.enabled()) {
        auto tls = std::make_unique<httplib::SSLServer>(
            config.tls.cert_file.c_str(), config.tls.key_file.c_str(),
            config.tls.client_ca_file.empty() ? nullptr : config.tls.client_ca_file.c_str());
        if (!tls->is_valid()) {
            throw std::runtime_error(
                "HTTP API: the TLS certificate, key or client CA does not "
                "load (--tls-cert, --tls-key, --tls-client-ca)");
        }
        server_ = std::move(tls);
    } else {
        server_ = std::make_unique<httplib::Server>();
    }
    const size_t workers = std::max(1u, http.threads);
    server_->new_task_queue = [workers] { return new BoundedPool(workers); };
    const auto timeout = std::chrono::milliseconds(http.request_timeout_ms);
    server_->set_read_timeout(std::chrono::duration_cast<std::chrono::seconds>(timeout).count(),
                              static_cast<time_t>((timeout.count() % 1000) * 1000));
    server_->set_write_timeout(std::chrono::duration_cast<std::chrono::seconds>(timeout).count(),
                               static_cast<time_t>((timeout.count() % 1000) * 1000));
    // An idle connection holds a worker this long (httplib waits this long for a first request
    // too, whatever the read timeout).
    server_->set_keep_alive_timeout(std::clamp<time_t>(http.request_timeout_ms / 1000, 1, 5));
    server_->set_keep_alive_max_count(100);
    server_->set_payload_max_length(http.max_body_bytes);
    // httplib writes headers and body apart: without TCP_NODELAY, Nagle and the peer's delayed
    // ACK hold each answer 40 ms.
    server_->set_tcp_nodelay(true);
    server_->Get("/health", [](const httplib::Request&, httplib::Response& response) {
        response.set_content(R"({"status": "OK"})", "application/json");
    });
    auto elevation = [this](const httplib::Request& request, httplib::Response& response) {
        try {
            Elevation(request, response);
        } catch (const std::exception& error) {
            spdlog::error("http: {}", error.what());
            SendJson(response, ElevationError(500, "Server error.", "SERVER_ERROR"));
        }
    };
    server_->Get(R"(/v1/([^/]*))", elevation);
    server_->Post(R"(/v1/([^/]*))", elevation);
    auto wrong_method = [](const httplib::Request&, httplib::Response& response) {
        response.set_header("Allow", "GET, POST");
        SendJson(response, ElevationError(405, "Use GET or POST."));
    };
    server_->Put(R"(/v1/.*)", wrong_method);
    server_->Delete(R"(/v1/.*)", wrong_method);
    server_->Patch(R"(/v1/.*)", wrong_method);
    server_->set_error_handler([](const httplib::Request&, httplib::Response& response) {
        if (!response.body.empty()) return;  // a handler's own answer
        const std::string message = response.status == 413 ? "The request body is too large."
                                    : response.status == 404
                                        ? "Not found: the API is GET or POST /v1/<dataset> and "
                                          "GET /health."
                                        : "Bad request.";
        SendJson(response, ElevationError(response.status, message));
    });
    port_ = port == 0 ? server_->bind_to_any_port(host)
                      : (server_->bind_to_port(host, port) ? port : -1);
    if (port_ <= 0) {
        throw std::runtime_error("cannot serve the HTTP API on " + EscapeForMessage(http.listen) +
                                 " (is another server on that port?)");
    }
    listener_ = std::thread([this] { server_->listen_after_bind(); });
}

HttpApi::~HttpApi() {
    server_->stop();
    if (listener_.joinable()) listener_.join();
}

void HttpApi::Elevation(const httplib::Request& request, httplib::Response& response) {
    // Who calls: the bearer token, else the client certificate's subject, else the address.
    const std::string subject = CertificateSubject(request);
    const std::string fallback =
        !subject.empty() ? "cert:" + subject : "peer:ipv4:" + request.remote_addr;
    const bool has_token = request.has_header("Authorization");
    const std::string header = has_token ? request.get_header_value("Authorization") : "";
    Caller caller;
    const grpc::Status auth = authenticator_.Authenticate(
        has_token ? std::optional<std::string_view>(header) : std::nullopt, fallback, Scope::kQuery,
        caller);
    if (!auth.ok()) {
        const int status = auth.error_code() == grpc::StatusCode::PERMISSION_DENIED ? 403 : 401;
        if (status == 401) response.set_header("WWW-Authenticate", "Bearer");
        SendJson(response, ElevationError(status, auth.error_message()));
        return;
    }

    ElevationRequest parameters;
    parameters.datasets = request.matches[1];
    auto text = [](const std::optional<std::string>& value) { return value.value_or(""); };
    auto param = [&](const char* key) -> std::optional<std::string> {
        if (!request.has_param(key)) return std::nullopt;
        return request.get_param_value(key);
    };
    const std::string type = request.get_header_value("Content-Type");
    if (request.method == "POST" && std::string_view(type).starts_with("application/json")) {
        const nlohmann::json body = nlohmann::json::parse(request.body, nullptr, false);
        if (!body.is_object()) {
            SendJson(response, ElevationError(400, "The body is not a JSON object."));
            return;
        }
        auto field = [&](const char* key) -> std::optional<std::string> {
            const auto it = body.find(key);
            if (it == body.end() || it->is_null()) return std::nullopt;
            if (it->is_string()) return it->get<std::string>();
            return it->dump();  // a number, for nodata_value
        };
        parameters.locations = text(field("locations"));
        parameters.interpolation = text(field("interpolation"));
        parameters.nodata_value = field("nodata_value");
    } else {
        // GET's query string, or a POST's urlencoded form (httplib parses both into params).
        parameters.locations = text(param("locations"));
        parameters.interpolation = text(param("interpolation"));
        parameters.nodata_value = param("nodata_value");
    }

    const std::shared_ptr<const Catalogue> catalogue = catalogue_.Get();
    ElevationAnswer answer = AnswerElevation(*catalogue, config_, parameters);
    if (answer.points > 0) {
        const std::shared_ptr<ClientAccount> account = accounts_.Get(caller.identity);
        if (const std::optional<Refusal> refusal = account->TryUpdates(answer.points)) {
            const auto seconds = std::max<int64_t>(1, (refusal->retry_after.count() + 999) / 1000);
            response.set_header("Retry-After", std::to_string(seconds));
            SendJson(response,
                     ElevationError(429,
                                    "Over the limit of " + std::to_string(refusal->value) +
                                        " locations per second for this client.",
                                    "OVER_QUERY_LIMIT"));
            return;
        }
    }
    SendJson(response, answer);
}

}  // namespace terrain::server
