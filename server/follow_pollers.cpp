#include "follow_pollers.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <utility>

#include "follow_call.h"
#include "terrain_service.h"

namespace terrain::server {

// The calls alive on the pollers' queues, awaited ones included: a queue may only shut down once
// none is left, since a call still reacting (its read failed as the server cancelled it, the
// housekeeper ended it) may start one more operation, and an operation on a queue already shut
// down is a fatal assertion in gRPC.
class LiveCalls {
  public:
    void Add() {
        std::lock_guard lock(mu_);
        ++count_;
    }
    void Remove() {
        std::lock_guard lock(mu_);
        if (--count_ == 0) none_.notify_all();
    }
    // Once the server has shut down every call ends by itself, its steps failing.
    void WaitForNone() {
        std::unique_lock lock(mu_);
        while (!none_.wait_for(lock, std::chrono::seconds(5), [&] { return count_ == 0; })) {
            spdlog::warn("shutdown: {} Follow calls have not ended yet", count_);
        }
    }

  private:
    std::mutex mu_;
    std::condition_variable none_;
    int count_ = 0;
};

namespace {

// One Follow call on a polled queue, from its request to its last completion: created waiting
// for a stream, it deletes itself once gRPC reported the call done and no operation of it is in
// flight.
class PolledFollowCall final : private FollowIo {
  public:
    // Requests the next stream on `queue`.
    static void Await(TerrainServiceImpl& service, grpc::ServerCompletionQueue* queue,
                      LiveCalls& live) {
        auto* call = new PolledFollowCall(service, queue, live);
        call->context_.AsyncNotifyWhenDone(&call->done_tag_);
        service.RequestFollow(&call->context_, &call->stream_, queue, &call->accept_tag_);
    }

    // A completion queue's tag: which call, and which of its steps completed.
    struct Tag {
        PolledFollowCall* call;
        void (PolledFollowCall::*step)(bool ok);
        void Complete(bool ok) const { (call->*step)(ok); }
    };

  private:
    PolledFollowCall(TerrainServiceImpl& service, grpc::ServerCompletionQueue* queue,
                     LiveCalls& live)
        : service_(service), queue_(queue), live_(live) {
        live_.Add();
    }
    ~PolledFollowCall() { live_.Remove(); }
    PolledFollowCall(const PolledFollowCall&) = delete;
    PolledFollowCall& operator=(const PolledFollowCall&) = delete;

    void Accepted(bool ok) {
        if (!ok) {  // the server is shutting down: no stream came, and no done tag will
            delete this;
            return;
        }
        Await(service_, queue_, live_);  // the next stream, before this one's work
        std::shared_ptr<ClientAccount> account;
        if (const grpc::Status status = service_.AdmitFollow(context_, account); !status.ok()) {
            Finish(status);
            return;
        }
        call_.emplace(&context_, static_cast<FollowIo&>(*this), service_.catalogue(),
                      service_.config(), *service_.metrics(), service_.housekeeper(),
                      std::move(account));
        call_->Begin();
    }
    void ReadDone(bool ok) {
        call_->ReadDone(ok);
        OperationEnded();
    }
    void WriteDone(bool ok) {
        call_->WriteDone(ok);
        OperationEnded();
    }
    void FinishDone(bool /*ok*/) { OperationEnded(); }
    void CallDone(bool /*ok*/) {
        // Only now may IsCancelled be asked (gRPC's async API).
        if (call_ && context_.IsCancelled()) call_->Cancelled();
        bool last = false;
        {
            std::lock_guard lock(mu_);
            done_ = true;
            last = in_flight_ == 0;
        }
        if (last) Release();
    }

    void StartRead(grpc::ByteBuffer* into) override {
        OperationStarted();
        stream_.Read(into, &read_tag_);
    }
    void StartWrite(const grpc::ByteBuffer* bytes) override {
        OperationStarted();
        stream_.Write(*bytes, &write_tag_);
    }
    void Finish(const grpc::Status& status) override {  // also from the housekeeper's thread
        OperationStarted();
        stream_.Finish(status, &finish_tag_);
    }

    void OperationStarted() {
        std::lock_guard lock(mu_);
        ++in_flight_;
    }
    // After the step's reaction ran (it may have started the next operation).
    void OperationEnded() {
        bool last = false;
        {
            std::lock_guard lock(mu_);
            --in_flight_;
            last = done_ && in_flight_ == 0;
        }
        if (last) Release();
    }
    void Release() {
        if (call_) call_->Done();
        delete this;
    }

    TerrainServiceImpl& service_;
    grpc::ServerCompletionQueue* const queue_;
    LiveCalls& live_;
    grpc::ServerContext context_;
    grpc::ServerAsyncReaderWriter<grpc::ByteBuffer, grpc::ByteBuffer> stream_{&context_};
    std::optional<FollowCall> call_;  // once the stream is admitted
    std::mutex mu_;
    int in_flight_ = 0;  // operations started and not yet completed
    bool done_ = false;  // gRPC reported the call done
    Tag accept_tag_{this, &PolledFollowCall::Accepted};
    Tag read_tag_{this, &PolledFollowCall::ReadDone};
    Tag write_tag_{this, &PolledFollowCall::WriteDone};
    Tag finish_tag_{this, &PolledFollowCall::FinishDone};
    Tag done_tag_{this, &PolledFollowCall::CallDone};
};

void Poll(grpc::ServerCompletionQueue* queue) {
    void* tag = nullptr;
    bool ok = false;
    while (queue->Next(&tag, &ok)) static_cast<PolledFollowCall::Tag*>(tag)->Complete(ok);
}

}  // namespace

FollowPollers::FollowPollers(grpc::ServerBuilder& builder, TerrainServiceImpl& service,
                             uint32_t threads)
    : service_(service), live_(std::make_unique<LiveCalls>()) {
    service_.ServeFollowOnQueues();
    for (uint32_t i = 0; i < threads; ++i) queues_.push_back(builder.AddCompletionQueue());
}

FollowPollers::~FollowPollers() { Stop(); }

void FollowPollers::Start() {
    // Logged before the threads start, which log too: spdlog's registry is made on first use,
    // in a library TSan does not see synchronise.
    spdlog::info("follow streams on {} polled completion queues", queues_.size());
    // Armed here, before anyone can stop the server: a request on a queue already shut down
    // is a fatal assertion in gRPC, and a new thread may start late.
    for (const auto& queue : queues_) PolledFollowCall::Await(service_, queue.get(), *live_);
    for (const auto& queue : queues_) {
        threads_.emplace_back([queue = queue.get()] { Poll(queue); });
    }
}

void FollowPollers::Stop() {
    if (stopped_) return;
    stopped_ = true;
    if (!threads_.empty()) live_->WaitForNone();
    for (const auto& queue : queues_) queue->Shutdown();
    for (std::thread& thread : threads_) thread.join();
    // A queue never polled (Start not called) must still be drained before it is destroyed.
    if (threads_.empty()) {
        void* tag = nullptr;
        bool ok = false;
        for (const auto& queue : queues_) {
            while (queue->Next(&tag, &ok)) {
            }
        }
    }
}

}  // namespace terrain::server
