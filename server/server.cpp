#include "server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <pthread.h>
#include <spdlog/spdlog.h>

#include <csignal>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>
#include <utility>

#include "cpu_pinning.h"
#include "follow_reactor.h"

namespace terrain::server {
namespace {

constexpr std::chrono::seconds kShutdownDeadline{5};
constexpr const char* kServiceName = "terrain.v1.TerrainService";

}  // namespace

RunningServer::~RunningServer() { Shutdown(std::chrono::milliseconds(0)); }

void RunningServer::Shutdown(std::chrono::milliseconds deadline) {
    if (server) {
        if (grpc::HealthCheckServiceInterface* health = server->GetHealthCheckService()) {
            health->SetServingStatus(false);  // load balancers stop sending before we stop taking
        }
        server->Shutdown(std::chrono::system_clock::now() + deadline);
        server->Wait();
        server.reset();
    }
    metrics.reset();  // joins its thread
}

std::unique_ptr<RunningServer> BuildServer(const ServerConfig& config,
                                           std::shared_ptr<const ServedTerrain> served) {
    // Both are process-wide switches that take effect for builders created afterwards.
    grpc::EnableDefaultHealthCheckService(true);
    if (config.reflection) grpc::reflection::InitProtoReflectionServerBuilderPlugin();

    auto running = std::make_unique<RunningServer>();
    running->service = std::make_unique<TerrainServiceImpl>(std::move(served), config);
    grpc::ServerBuilder builder;
    builder.AddListeningPort(config.listen_address, grpc::InsecureServerCredentials(),
                             &running->port);
    builder.RegisterService(running->service.get());
    builder.SetMaxReceiveMessageSize(static_cast<int>(config.max_message_bytes));
    running->server = builder.BuildAndStart();
    if (!running->server || running->port == 0) {
        throw std::runtime_error("cannot listen on " + config.listen_address);
    }
    if (!MetricsDisabled(config.metrics_listen)) {
        running->metrics =
            std::make_unique<MetricsEndpoint>(config.metrics_listen, running->service->metrics());
        running->metrics_port = running->metrics->port();
    }
    running->server->GetHealthCheckService()->SetServingStatus(kServiceName, true);
    return running;
}

int RunServer(const ServerConfig& config) {
    // Block the stop signals in this thread before gRPC starts any: its threads inherit the
    // mask, so the signals wait for sigwait below instead of hitting a handler mid-call.
    sigset_t stop_signals;
    sigemptyset(&stop_signals);
    sigaddset(&stop_signals, SIGTERM);
    sigaddset(&stop_signals, SIGINT);
    pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

    spdlog::info("config: {}", Describe(config));
    std::unique_ptr<RunningServer> running;
    try {
        if (config.cpus > 0) spdlog::info("pinned to CPUs {}", PinProcessToCpus(config.cpus));
        running = BuildServer(config, LoadServedTerrain(config));
    } catch (const std::exception& e) {
        spdlog::critical("{}", e.what());
        return 1;
    }
    spdlog::info(
        "serving {} on port {}; metrics {}; session memory {} B per entity", kServiceName,
        running->port,
        running->metrics ? "on port " + std::to_string(running->metrics_port) : std::string("off"),
        FollowReactor::kSessionBytes);

    int signal = 0;
    sigwait(&stop_signals, &signal);
    spdlog::info("{} received: draining for up to {} s", strsignal(signal),
                 kShutdownDeadline.count());
    running->Shutdown(kShutdownDeadline);
    spdlog::info("stopped");
    return 0;
}

}  // namespace terrain::server
