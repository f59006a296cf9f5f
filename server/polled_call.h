// PolledCall: the life of one call on a completion queue that one of our own threads polls
// (call_pollers.h), whatever its method. Created waiting for a call, it deletes itself once gRPC
// reported the call done and none of its operations is in flight. Its derived classes say what
// the call does once accepted, and their operations' completions are Steps.
#pragma once

#include <grpcpp/grpcpp.h>

#include <condition_variable>
#include <mutex>

namespace terrain::server {

// What a completion queue's tag is: the step of a call that completed.
class CompletionTag {
  public:
    virtual void Complete(bool ok) = 0;

  protected:
    ~CompletionTag() = default;
};

// A step of `Call`: which call, and its reaction to the completion.
template <typename Call>
class Step final : public CompletionTag {
  public:
    Step(Call* call, void (Call::*react)(bool ok)) : call_(call), react_(react) {}
    void Complete(bool ok) override { (call_->*react_)(ok); }

  private:
    Call* const call_;
    void (Call::*const react_)(bool ok);
};

// Ends a unary call: `response` with an OK status, the status alone otherwise.
template <typename Response>
void FinishUnary(grpc::ServerAsyncResponseWriter<Response>& responder, const Response& response,
                 const grpc::Status& status, CompletionTag* tag) {
    if (status.ok()) {
        responder.Finish(response, status, tag);
    } else {
        responder.FinishWithError(status, tag);
    }
}

// Runs every completion of `queue` until it is shut down and drained.
void Poll(grpc::ServerCompletionQueue* queue);

// The calls alive on the pollers' queues, awaited ones included: a queue may only shut down once
// none is left, since a call still reacting (its read failed as the server cancelled it, the
// housekeeper ended it, a reload answers it) may start one more operation, and an operation on a
// queue already shut down is a fatal assertion in gRPC.
class LiveCalls {
  public:
    void Add();
    void Remove();
    // Once the server has shut down every call ends by itself, its steps failing.
    void WaitForNone();

  private:
    std::mutex mu_;
    std::condition_variable none_;
    int count_ = 0;
};

class PolledCall {
  public:
    PolledCall(const PolledCall&) = delete;
    PolledCall& operator=(const PolledCall&) = delete;

  protected:
    explicit PolledCall(LiveCalls& live);
    virtual ~PolledCall();

    // Asks for the done notification; call before requesting the call.
    void Arm() { context_.AsyncNotifyWhenDone(&done_step_); }
    // The request's completion without a call (the server is shutting down): no done
    // notification will come, so the call ends here.
    void NeverAccepted() { delete this; }
    // Brackets each operation (and anything else that must keep the call alive, such as an
    // answer that another thread gives later). Ended after the step's reaction ran: it may have
    // started the next operation.
    void OperationStarted();
    void OperationEnded();

    // gRPC reported the call done: answered, failed or (`cancelled`) cancelled. Operations may
    // still be in flight, and other reactions may run beside it.
    virtual void Ended(bool /*cancelled*/) {}
    // The call is over and nothing is in flight: release what it holds (it is deleted next).
    virtual void Released() {}

    grpc::ServerContext context_;
    LiveCalls& live_;

  private:
    void CallDone(bool ok);

    std::mutex mu_;
    int in_flight_ = 0;  // operations started and not yet completed
    bool done_ = false;  // gRPC reported the call done
    Step<PolledCall> done_step_{this, &PolledCall::CallDone};
};

}  // namespace terrain::server
