#include "health_service.h"

#include <utility>

#include "polled_call.h"

namespace terrain::server {
namespace {

using grpc::health::v1::HealthCheckRequest;
using grpc::health::v1::HealthCheckResponse;

// The interface the server holds (and deletes); the service itself outlives the server.
class HealthInterface final : public grpc::HealthCheckServiceInterface {
  public:
    explicit HealthInterface(HealthService& service) : service_(service) {}
    void SetServingStatus(const std::string& name, bool serving) override {
        service_.SetServingStatus(name, serving);
    }
    void SetServingStatus(bool serving) override { service_.SetServingStatus(serving); }
    void Shutdown() override { service_.Shutdown(); }

  private:
    HealthService& service_;
};

class PolledHealthCheck final : public PolledCall {
  public:
    static void Await(HealthService& service, grpc::ServerCompletionQueue* queue, LiveCalls& live) {
        auto* call = new PolledHealthCheck(service, queue, live);
        call->Arm();
        service.RequestCheck(&call->context_, &call->request_, &call->responder_, queue, queue,
                             &call->accepted_);
    }

  private:
    PolledHealthCheck(HealthService& service, grpc::ServerCompletionQueue* queue, LiveCalls& live)
        : PolledCall(live), service_(service), queue_(queue) {}

    void Accepted(bool ok) {
        if (!ok) {
            NeverAccepted();
            return;
        }
        Await(service_, queue_, live_);
        const std::optional<HealthService::ServingStatus> status =
            service_.StatusOf(request_.service());
        if (status) response_.set_status(*status);
        OperationStarted();
        FinishUnary(responder_, response_,
                    status ? grpc::Status::OK
                           : grpc::Status(grpc::StatusCode::NOT_FOUND, "unknown service"),
                    &finished_);
    }
    void FinishDone(bool /*ok*/) { OperationEnded(); }

    HealthService& service_;
    grpc::ServerCompletionQueue* const queue_;
    HealthCheckRequest request_;
    HealthCheckResponse response_;
    grpc::ServerAsyncResponseWriter<HealthCheckResponse> responder_{&context_};
    Step<PolledHealthCheck> accepted_{this, &PolledHealthCheck::Accepted};
    Step<PolledHealthCheck> finished_{this, &PolledHealthCheck::FinishDone};
};

// One Watch stream: one write in flight at most, and the newest status waiting behind it, so a
// peer that does not read holds one message whatever the changes.
class PolledHealthWatch final : public PolledCall, public HealthWatch {
  public:
    static void Await(HealthService& service, grpc::ServerCompletionQueue* queue, LiveCalls& live) {
        auto* call = new PolledHealthWatch(service, queue, live);
        call->Arm();
        service.RequestWatch(&call->context_, &call->request_, &call->writer_, queue, queue,
                             &call->accepted_);
    }

    void Update(HealthService::ServingStatus status) override {
        std::lock_guard lock(mu_);
        if (writing_) {
            waiting_ = status;
            return;
        }
        StartWrite(status);
    }

  private:
    PolledHealthWatch(HealthService& service, grpc::ServerCompletionQueue* queue, LiveCalls& live)
        : PolledCall(live), service_(service), queue_(queue) {}

    void Accepted(bool ok) {
        if (!ok) {
            NeverAccepted();
            return;
        }
        Await(service_, queue_, live_);
        if (!service_.Add(this, request_.service())) {
            OperationStarted();
            writer_.Finish({grpc::StatusCode::RESOURCE_EXHAUSTED,
                            "grpc.health.v1.Health/Watch: too many watchers; use Check"},
                           &finished_);
            return;
        }
        watching_ = true;
    }
    void WriteDone(bool ok) {
        {
            std::lock_guard lock(mu_);
            writing_ = false;
            if (ok && waiting_) {
                StartWrite(*waiting_);
                waiting_.reset();
            }
        }
        OperationEnded();
    }
    void FinishDone(bool /*ok*/) { OperationEnded(); }
    void Ended(bool /*cancelled*/) override {
        // No update may start a write after this (a Watch ends only by being cancelled).
        if (watching_) service_.Remove(this);
    }

    void StartWrite(HealthService::ServingStatus status) {  // mu_ held
        writing_ = true;
        OperationStarted();
        out_.set_status(status);
        writer_.Write(out_, &written_);
    }

    HealthService& service_;
    grpc::ServerCompletionQueue* const queue_;
    HealthCheckRequest request_;
    grpc::ServerAsyncWriter<HealthCheckResponse> writer_{&context_};
    std::mutex mu_;
    bool writing_ = false;
    std::optional<HealthService::ServingStatus> waiting_;
    HealthCheckResponse out_;
    bool watching_ = false;  // added to the service (set on the accepting thread, before Ended)
    Step<PolledHealthWatch> accepted_{this, &PolledHealthWatch::Accepted};
    Step<PolledHealthWatch> written_{this, &PolledHealthWatch::WriteDone};
    Step<PolledHealthWatch> finished_{this, &PolledHealthWatch::FinishDone};
};

}  // namespace

HealthService::HealthService(uint32_t max_watchers) : max_watchers_(max_watchers) {
    statuses_[""] = HealthCheckResponse::SERVING;
}

std::unique_ptr<grpc::HealthCheckServiceInterface> HealthService::Interface() {
    return std::make_unique<HealthInterface>(*this);
}

void HealthService::SetServingStatus(const std::string& service, bool serving) {
    std::lock_guard lock(mu_);
    if (shut_down_) return;
    Set(service, serving ? HealthCheckResponse::SERVING : HealthCheckResponse::NOT_SERVING);
}

void HealthService::SetServingStatus(bool serving) {
    std::lock_guard lock(mu_);
    if (shut_down_) return;
    for (auto& [name, status] : statuses_) {
        Set(name, serving ? HealthCheckResponse::SERVING : HealthCheckResponse::NOT_SERVING);
    }
}

void HealthService::Shutdown() {
    std::lock_guard lock(mu_);
    if (shut_down_) return;
    for (auto& [name, status] : statuses_) Set(name, HealthCheckResponse::NOT_SERVING);
    shut_down_ = true;
}

void HealthService::Set(const std::string& service, ServingStatus status) {
    ServingStatus& current = statuses_[service];
    if (current == status) return;
    current = status;
    for (const auto& [watch, name] : watchers_) {
        if (name == service) watch->Update(status);
    }
}

void HealthService::ServeOn(CallPollers& pollers) {
    pollers.Add([this](grpc::ServerCompletionQueue* queue, LiveCalls& live) {
        PolledHealthCheck::Await(*this, queue, live);
    });
    pollers.Add([this](grpc::ServerCompletionQueue* queue, LiveCalls& live) {
        PolledHealthWatch::Await(*this, queue, live);
    });
}

size_t HealthService::watchers() const {
    std::lock_guard lock(mu_);
    return watchers_.size();
}

std::optional<HealthService::ServingStatus> HealthService::StatusOf(
    const std::string& service) const {
    std::lock_guard lock(mu_);
    const auto found = statuses_.find(service);
    if (found == statuses_.end()) return std::nullopt;
    return found->second;
}

bool HealthService::Add(HealthWatch* watch, const std::string& service) {
    std::lock_guard lock(mu_);
    if (watchers_.size() >= max_watchers_) return false;
    watchers_.emplace(watch, service);
    const auto found = statuses_.find(service);
    watch->Update(found == statuses_.end() ? HealthCheckResponse::SERVICE_UNKNOWN : found->second);
    return true;
}

void HealthService::Remove(HealthWatch* watch) {
    std::lock_guard lock(mu_);
    watchers_.erase(watch);
}

}  // namespace terrain::server
