#include "server.h"

#include <grpcpp/ext/health_check_service_server_builder_option.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <pthread.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <condition_variable>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include "accept_guard.h"
#include "auth.h"
#include "cpu_pinning.h"
#include "follow_stream.h"
#include "info_metrics.h"
#include "polled_terrain_calls.h"
#include "process_metrics.h"
#include "terrain/text_safety.h"
#include "transport.h"

namespace terrain::server {
namespace {

constexpr std::chrono::seconds kShutdownDeadline{5};
constexpr const char* kServiceName = "terrain.v1.TerrainService";

// The signals tf-server handles on its own thread (blocked everywhere else, so that gRPC's
// threads, which inherit the mask, never take one mid-call).
sigset_t HandledSignals() {
    sigset_t set;
    sigemptyset(&set);
    for (const int s : {SIGTERM, SIGINT, SIGQUIT, SIGHUP, SIGUSR1, SIGUSR2}) sigaddset(&set, s);
    return set;
}

// What the signal thread asks of the main thread.
class StopRequest {
  public:
    void Request(bool drain) {
        std::lock_guard lock(mu_);
        if (requested_) return;
        requested_ = true;
        drain_ = drain;
        cv_.notify_all();
    }
    // Waits for a request; returns whether to drain.
    bool Wait() {
        std::unique_lock lock(mu_);
        cv_.wait(lock, [this] { return requested_; });
        return drain_;
    }

  private:
    std::mutex mu_;
    std::condition_variable cv_;
    bool requested_ = false;
    bool drain_ = true;
};

void LogState(const RunningServer* running, uint32_t descriptor_cap) {
    if (running == nullptr) {
        spdlog::info("SIGUSR1: still loading the terrain");
        return;
    }
    const Metrics& m = *running->service->metrics();
    spdlog::info(
        "SIGUSR1: streams={} sessions={} clients={} pending_answer_bytes={} unary_calls={} "
        "descriptor_cap={} connections_refused_at_accept={} accepts_without_descriptors={}",
        m.OpenStreams(), m.Sessions(), running->service->accounts().size(),
        running->service->accounts().total_pending_bytes(),
        running->service->accounts().total_unary_calls(), descriptor_cap, AcceptRefusals(),
        AcceptExhaustions());
}

// Writes the port beside the file and renames it in place, so a reader never sees half of it.
bool WritePortFile(const std::string& path, int port) {
    const std::string partial = path + ".partial";
    {
        std::ofstream file(partial, std::ios::trunc);
        file << port << "\n";
        if (!file.flush()) return false;
    }
    return std::rename(partial.c_str(), path.c_str()) == 0;
}

}  // namespace

RunningServer::~RunningServer() { Shutdown(std::chrono::milliseconds(0)); }

void RunningServer::Shutdown(std::chrono::milliseconds deadline) {
    if (feed) feed->Stop();
    if (server) {
        if (grpc::HealthCheckServiceInterface* checks = server->GetHealthCheckService()) {
            checks->SetServingStatus(false);  // load balancers stop sending before we stop taking
        }
        server->Shutdown(std::chrono::system_clock::now() + deadline);
        server->Wait();
    }
    if (pollers) pollers->Stop();
    server.reset();
    metrics.reset();  // stops its threads
    http.reset();
}

std::unique_ptr<RunningServer> BuildServer(const ServerConfig& config,
                                           std::shared_ptr<const ServedTerrain> served) {
    return BuildServer(config, SingleDatasetCatalogue(std::move(served)));
}

std::unique_ptr<RunningServer> BuildServer(const ServerConfig& config,
                                           std::shared_ptr<const Catalogue> catalogue) {
    // Both are process-wide switches that take effect for builders created afterwards; with
    // polled queues the builder gets our own health service instead.
    grpc::EnableDefaultHealthCheckService(true);
    if (config.reflection) grpc::reflection::InitProtoReflectionServerBuilderPlugin();

    Authenticator authenticator;
    if (!config.tokens_file.empty()) {
        authenticator = Authenticator(ReadTokensFile(config.tokens_file));
    }
    const std::shared_ptr<grpc::ServerCredentials> credentials = MakeServerCredentials(config.tls);

    auto running = std::make_unique<RunningServer>();
    running->service = std::make_unique<TerrainServiceImpl>(std::move(catalogue), config,
                                                            std::move(authenticator));
    running->reloader = std::make_unique<Reloader>(config, running->service->catalogue());
    if (!config.edit_feed.empty()) {
        // Caught up before serving: a replica starts at the feed's version, not its log's.
        running->feed = std::make_unique<EditFeed>(running->service->catalogue(), config.edit_feed);
        running->feed->Start();
    }
    running->admin = std::make_unique<AdminServiceImpl>(
        running->service->authenticator(), *running->reloader, running->service->catalogue(),
        running->service->metrics(), running->feed.get());
    grpc::ServerBuilder builder;
    builder.AddListeningPort(config.listen_address, credentials, &running->port);
    builder.RegisterService(running->service.get());
    builder.RegisterService(running->admin.get());
    ApplyTransportLimits(builder, config);
    if (config.poll_threads > 0) {
        running->pollers = std::make_unique<CallPollers>(builder, config.poll_threads);
        ServeOnPollers(*running->pollers, *running->service, *running->admin);
        running->health = std::make_unique<HealthService>(config.max_streams);
        builder.RegisterService(running->health.get());
        builder.SetOption(std::make_unique<grpc::HealthCheckServiceServerBuilderOption>(
            running->health->Interface()));
        running->health->ServeOn(*running->pollers);
    }
    running->server = builder.BuildAndStart();
    if (running->server && running->pollers) running->pollers->Start();
    if (!running->server || running->port == 0) {
        throw std::runtime_error("cannot listen on " + config.listen_address +
                                 " (is another server on that port?)");
    }
    if (!MetricsDisabled(config.metrics_listen)) {
        running->metrics = std::make_unique<MetricsEndpoint>(
            config.metrics_listen,
            std::vector<std::shared_ptr<prometheus::Collectable>>{
                running->service->metrics(), std::make_shared<ProcessMetrics>(),
                std::make_shared<InfoMetrics>(running->service->catalogue())});
        running->metrics_port = running->metrics->port();
    }
    if (!MetricsDisabled(config.http.listen)) {
        // The service's copy of the config: `config` may be the caller's temporary.
        running->http = std::make_unique<HttpApi>(
            running->service->config(), running->service->catalogue(),
            running->service->authenticator(), running->service->accounts());
        running->http_port = running->http->port();
    }
    running->server->GetHealthCheckService()->SetServingStatus(kServiceName, true);
    return running;
}

int RunServer(const ServerConfig& config) {
    const sigset_t handled = HandledSignals();
    pthread_sigmask(SIG_BLOCK, &handled, nullptr);

    // The descriptor table must never fill: gRPC 1.51's listener stops for good on EMFILE.
    const uint32_t descriptors = RaiseDescriptorLimit();
    const uint32_t cap =
        config.connections.max_descriptors != 0
            ? std::min(config.connections.max_descriptors, descriptors)
            : (descriptors > 2 * kReservedDescriptors ? descriptors - kReservedDescriptors
                                                      : descriptors * 3 / 4);
    SetAcceptCap(cap);

    spdlog::info("config: {}", Describe(config));
    StopRequest stop;
    std::atomic<RunningServer*> serving{nullptr};
    std::atomic<bool> quitting{false};  // the start failed: the signal thread is to return
    std::thread signals([&] {
        for (;;) {
            int signal = 0;
            if (sigwait(&handled, &signal) != 0) continue;
            if (quitting.load()) return;
            if (signal == SIGHUP) {
                RunningServer* running = serving.load();
                if (running == nullptr) {
                    spdlog::warn("SIGHUP received while loading the datasets: ignored");
                } else if (!running->reloader->Start(
                               [](const grpc::Status&, const v1::ReloadResponse&) {})) {
                    spdlog::warn("SIGHUP received while a reload runs: ignored");
                } else {
                    spdlog::info("SIGHUP received: reloading the datasets");
                }
            } else if (signal == SIGUSR1) {
                LogState(serving.load(), cap);
            } else if (signal == SIGUSR2) {
                spdlog::info("SIGUSR2 received: ignored");
            } else if (serving.load() == nullptr) {
                // Still loading: nothing is served yet, so there is nothing to drain.
                spdlog::warn("{} received while loading the terrain: exiting", strsignal(signal));
                spdlog::default_logger()->flush();
                std::_Exit(1);  // the loader holds the main thread; nothing needs to be kept
            } else {
                const bool drain = signal != SIGQUIT;
                spdlog::info("{} received: {}", strsignal(signal),
                             drain
                                 ? fmt::format("draining for up to {} s", kShutdownDeadline.count())
                                 : std::string("stopping at once"));
                stop.Request(drain);
                return;
            }
        }
    });

    std::unique_ptr<RunningServer> running;
    try {
        if (config.cpus > 0) spdlog::info("pinned to CPUs {}", PinProcessToCpus(config.cpus));
        running = BuildServer(config, LoadCatalogue(config));
    } catch (const std::exception& e) {
        spdlog::critical("{}", e.what());
        quitting.store(true);
        pthread_kill(signals.native_handle(), SIGUSR2);
        signals.join();
        return 1;
    }
    spdlog::info(
        "serving {} on port {}; transport {}; metrics {}; HTTP API {}; session memory {} B per "
        "entity; "
        "descriptors {} (connections refused at {})",
        kServiceName, running->port,
        !config.tls.enabled()               ? "plaintext"
        : config.tls.client_ca_file.empty() ? "TLS"
                                            : "mTLS",
        running->metrics ? "on port " + std::to_string(running->metrics_port) : std::string("off"),
        running->http ? "on port " + std::to_string(running->http_port) : std::string("off"),
        FollowStream::kSessionBytes, descriptors, cap);
    if (!config.port_file.empty() && !WritePortFile(config.port_file, running->port)) {
        spdlog::critical("cannot write the port file {}", EscapeForMessage(config.port_file));
        running->Shutdown(std::chrono::milliseconds(0));
        quitting.store(true);
        pthread_kill(signals.native_handle(), SIGUSR2);
        signals.join();
        return 1;
    }
    serving.store(running.get());

    const bool drain = stop.Wait();
    signals.join();
    serving.store(nullptr);
    running->Shutdown(drain ? std::chrono::milliseconds(kShutdownDeadline)
                            : std::chrono::milliseconds(0));
    spdlog::info("stopped");
    return 0;
}

}  // namespace terrain::server
