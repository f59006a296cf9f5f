#include "terrain/client/channel.h"

#include <grpcpp/create_channel.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/security/credentials.h>
#include <grpcpp/support/channel_arguments.h>
#include <grpcpp/support/client_interceptor.h>

#include <chrono>
#include <fstream>
#include <future>
#include <mutex>
#include <sstream>
#include <vector>

#include "terrain/client/client_error.h"

namespace terrain::client {
namespace detail {
// Never destroyed (KeepTheCallbackQueue below); a global with external linkage, so that it is
// kept and leak checkers see the channel as reachable.
extern std::shared_ptr<grpc::Channel>* kept_callback_channel;
std::shared_ptr<grpc::Channel>* kept_callback_channel = nullptr;
}  // namespace detail
namespace {

int Milliseconds(std::chrono::milliseconds ms) { return static_cast<int>(ms.count()); }

ClientError BadOption(const std::string& message) {
    return ClientError("MakeChannel", grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, message));
}

std::string ReadFile(const std::string& path, const char* what) {
    std::ifstream file(path, std::ios::binary);
    std::stringstream bytes;
    bytes << file.rdbuf();
    if (!file || bytes.str().empty()) {
        throw BadOption("cannot read the " + std::string(what) + " " + path);
    }
    return bytes.str();
}

// gRPC 1.51 serves the callback API of every channel from one process-wide queue where its I/O
// manager does not poll in the background (Linux). Channels hold references to that queue; when
// the last one goes, gRPC shuts the queue down and joins its threads, and makes a new one for the
// next channel. That teardown races with the queue's own threads: a double free in
// grpc_cq_internal_unref, which ASan caught in tf-load after its streams reconnected through
// nginx (couchbase-cxx-client hit the same). So one channel that has made a callback call is
// kept for the life of the process, and the queue is never torn down.
void KeepTheCallbackQueue() {
    static std::once_flag once;
    std::call_once(once, [] {
        grpc::ChannelArguments idle;  // the queue's reference lives with the channel object,
        idle.SetInt(GRPC_ARG_CLIENT_IDLE_TIMEOUT_MS, 1000);  // so it need not keep connecting
        auto* channel = new std::shared_ptr<grpc::Channel>(grpc::CreateCustomChannel(
            "ipv4:127.0.0.1:1", grpc::InsecureChannelCredentials(), idle));
        grpc::GenericStub stub(*channel);
        grpc::ClientContext context;
        context.set_deadline(std::chrono::system_clock::now());  // the call need only exist
        grpc::Slice empty("");
        grpc::ByteBuffer request(&empty, 1), response;  // an empty message (a default is none)
        std::promise<void> done;
        stub.UnaryCall(&context, "/terrain.v1.TerrainService/GetTerrainInfo", grpc::StubOptions(),
                       &request, &response, [&done](const grpc::Status&) { done.set_value(); });
        done.get_future().wait();
        detail::kept_callback_channel = channel;
    });
}

// Adds the bearer token to every call's metadata. An interceptor rather than call credentials:
// gRPC sends call credentials over TLS only, and a token on loopback plaintext is allowed.
class TokenInterceptor final : public grpc::experimental::Interceptor {
  public:
    explicit TokenInterceptor(const std::string& header) : header_(header) {}
    void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
        if (methods->QueryInterceptionHookPoint(
                grpc::experimental::InterceptionHookPoints::PRE_SEND_INITIAL_METADATA)) {
            methods->GetSendInitialMetadata()->insert({"authorization", header_});
        }
        methods->Proceed();
    }

  private:
    const std::string& header_;
};

class TokenInterceptorFactory final : public grpc::experimental::ClientInterceptorFactoryInterface {
  public:
    explicit TokenInterceptorFactory(std::string token) : header_("Bearer " + std::move(token)) {}
    grpc::experimental::Interceptor* CreateClientInterceptor(
        grpc::experimental::ClientRpcInfo* /*info*/) override {
        return new TokenInterceptor(header_);  // gRPC owns it, for one call
    }

  private:
    const std::string header_;  // outlives every call: the channel owns the factory
};

}  // namespace

bool IsLoopbackTarget(const std::string& target) {
    if (target.starts_with("unix:") || target.starts_with("unix-abstract:")) return true;
    std::string host = target;
    if (const size_t scheme = host.find(":///"); scheme != std::string::npos) {
        host = host.substr(scheme + 4);
    }
    if (host.starts_with("ipv4:") || host.starts_with("ipv6:")) host = host.substr(5);
    if (host.starts_with("[")) {
        host = host.substr(1, host.find(']') - 1);
    } else if (const size_t colon = host.rfind(':'); colon != std::string::npos) {
        host = host.substr(0, colon);
    }
    return host == "localhost" || host == "::1" || host.starts_with("127.");
}

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                           const ChannelOptions& options) {
    KeepTheCallbackQueue();
    grpc::ChannelArguments args;
    args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, Milliseconds(options.min_reconnect_backoff));
    // Despite its name, gRPC reads this as the connect timeout (subchannel.cc), not a backoff.
    args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, Milliseconds(options.connect_timeout));
    args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, Milliseconds(options.max_reconnect_backoff));
    args.SetMaxReceiveMessageSize(options.max_receive_message_bytes);
    if (options.own_connection) args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
    if (options.keepalive.count() > 0) {
        args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, Milliseconds(options.keepalive));
        args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, Milliseconds(options.keepalive_timeout));
    }

    const ChannelSecurity& s = options.security;
    std::shared_ptr<grpc::ChannelCredentials> credentials;
    if (s.uses_tls()) {
        if (s.cert_file.empty() != s.key_file.empty()) {
            throw BadOption("a client certificate needs its key, and a key its certificate");
        }
        grpc::SslCredentialsOptions ssl;
        if (!s.ca_file.empty()) ssl.pem_root_certs = ReadFile(s.ca_file, "CA certificates");
        if (!s.cert_file.empty()) {
            ssl.pem_cert_chain = ReadFile(s.cert_file, "client certificate");
            ssl.pem_private_key = ReadFile(s.key_file, "client key");
        }
        credentials = grpc::SslCredentials(ssl);
        if (!s.server_name.empty()) args.SetSslTargetNameOverride(s.server_name);
    } else {
        if (!s.token.empty() && !s.insecure && !IsLoopbackTarget(target)) {
            throw BadOption("a token would go to " + target +
                            " in plaintext: use TLS, or allow it explicitly (insecure)");
        }
        credentials = grpc::InsecureChannelCredentials();
    }
    if (s.token.empty()) return grpc::CreateCustomChannel(target, credentials, args);
    std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> factories;
    factories.push_back(std::make_unique<TokenInterceptorFactory>(s.token));
    return grpc::experimental::CreateCustomChannelWithInterceptors(target, credentials, args,
                                                                   std::move(factories));
}

}  // namespace terrain::client
