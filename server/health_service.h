// HealthService: grpc.health.v1.Health (Check and Watch) on our own polled completion queues,
// where gRPC 1.51's default health service is a callback service whose two polling threads would
// double the cost of every Follow message (call_pollers.h). It is the server's
// HealthCheckServiceInterface too, so GetHealthCheckService()->SetServingStatus reaches it.
// As gRPC's default service: the whole server ("") is SERVING from the start, Check of an unknown
// name is NOT_FOUND, Watch of one answers SERVICE_UNKNOWN and waits for it to be set, and
// Shutdown makes every name NOT_SERVING for good.
#pragma once

#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>

#include "call_pollers.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace terrain::server {

class HealthWatch;

class HealthService final : public grpc::health::v1::Health::AsyncService {
  public:
    using ServingStatus = grpc::health::v1::HealthCheckResponse::ServingStatus;

    // At most `max_watchers` Watch streams at once; more are RESOURCE_EXHAUSTED.
    explicit HealthService(uint32_t max_watchers);

    void SetServingStatus(const std::string& service, bool serving);
    void SetServingStatus(bool serving);  // every name set so far
    void Shutdown();
    // What the server's GetHealthCheckService() returns: forwards to this, which outlives it.
    [[nodiscard]] std::unique_ptr<grpc::HealthCheckServiceInterface> Interface();

    // Check and Watch on every queue of `pollers` (before the server is built; this outlives
    // the pollers).
    void ServeOn(CallPollers& pollers);

    [[nodiscard]] size_t watchers() const;
    // A name's status; nullopt when it was never set.
    [[nodiscard]] std::optional<ServingStatus> StatusOf(const std::string& service) const;
    // Adds a watcher, which gets the name's status now and at every change until Remove; false
    // (nothing added) at max_watchers.
    [[nodiscard]] bool Add(HealthWatch* watch, const std::string& service);
    void Remove(HealthWatch* watch);

  private:
    void Set(const std::string& service, ServingStatus status);  // mu_ held

    const uint32_t max_watchers_;
    mutable std::mutex mu_;
    std::map<std::string, ServingStatus> statuses_;
    std::map<HealthWatch*, std::string> watchers_;
    bool shut_down_ = false;
};

// What a Watch stream does for HealthService: takes a new status to send (under the service's
// lock; it starts a write or keeps the status for when the write in flight is done).
class HealthWatch {
  public:
    virtual void Update(HealthService::ServingStatus status) = 0;

  protected:
    ~HealthWatch() = default;
};

}  // namespace terrain::server
