#include "polled_terrain_calls.h"

#include <memory>
#include <optional>
#include <utility>

#include "follow_call.h"

namespace terrain::server {
namespace {

// One Follow stream: its FollowCall, once admitted, does the work; this moves its bytes.
class PolledFollowCall final : public PolledCall, private FollowIo {
  public:
    // Requests the next stream on `queue`.
    static void Await(TerrainServiceImpl& service, grpc::ServerCompletionQueue* queue,
                      LiveCalls& live) {
        auto* call = new PolledFollowCall(service, queue, live);
        call->Arm();
        service.RequestFollow(&call->context_, &call->stream_, queue, &call->accepted_);
    }

  private:
    PolledFollowCall(TerrainServiceImpl& service, grpc::ServerCompletionQueue* queue,
                     LiveCalls& live)
        : PolledCall(live), service_(service), queue_(queue) {}

    void Accepted(bool ok) {
        if (!ok) {
            NeverAccepted();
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

    void StartRead(grpc::ByteBuffer* into) override {
        OperationStarted();
        stream_.Read(into, &read_);
    }
    void StartWrite(const grpc::ByteBuffer* bytes) override {
        OperationStarted();
        stream_.Write(*bytes, &written_);
    }
    void Finish(const grpc::Status& status) override {  // also from the housekeeper's thread
        OperationStarted();
        stream_.Finish(status, &finished_);
    }

    void Ended(bool cancelled) override {
        if (call_ && cancelled) call_->Cancelled();
    }
    void Released() override {
        if (call_) call_->Done();
    }

    TerrainServiceImpl& service_;
    grpc::ServerCompletionQueue* const queue_;
    grpc::ServerAsyncReaderWriter<grpc::ByteBuffer, grpc::ByteBuffer> stream_{&context_};
    std::optional<FollowCall> call_;  // once the stream is admitted
    Step<PolledFollowCall> accepted_{this, &PolledFollowCall::Accepted};
    Step<PolledFollowCall> read_{this, &PolledFollowCall::ReadDone};
    Step<PolledFollowCall> written_{this, &PolledFollowCall::WriteDone};
    Step<PolledFollowCall> finished_{this, &PolledFollowCall::FinishDone};
};

// One unary call of TerrainService, answered on the thread that accepted it.
class PolledUnaryCall final : public PolledCall, public UnaryCall {
  public:
    static void Await(TerrainServiceImpl& service, Rpc rpc, grpc::ServerCompletionQueue* queue,
                      LiveCalls& live) {
        auto* call = new PolledUnaryCall(service, rpc, queue, live);
        call->Arm();
        service.RequestUnary(rpc, &call->context_, &call->request_, &call->responder_, queue,
                             &call->accepted_);
    }

  private:
    PolledUnaryCall(TerrainServiceImpl& service, Rpc rpc, grpc::ServerCompletionQueue* queue,
                    LiveCalls& live)
        : PolledCall(live),
          UnaryCall(rpc, service.housekeeper(), *service.metrics(),
                    std::chrono::seconds(service.config().write_timeout_seconds)),
          service_(service),
          queue_(queue) {}

    void Accepted(bool ok) {
        if (!ok) {
            NeverAccepted();
            return;
        }
        Await(service_, rpc(), queue_, live_);
        Begin();
        service_.AnswerUnary(context_, *this, &request_, &response_);
    }
    void FinishDone(bool /*ok*/) { OperationEnded(); }

    void Send(const grpc::Status& status) override {
        OperationStarted();
        FinishUnary(responder_, response_, status, &finished_);
    }
    void Cancel() override { context_.TryCancel(); }  // from the housekeeper's thread
    void Released() override { Release(); }

    TerrainServiceImpl& service_;
    grpc::ServerCompletionQueue* const queue_;
    grpc::ByteBuffer request_;
    grpc::ByteBuffer response_;
    grpc::ServerAsyncResponseWriter<grpc::ByteBuffer> responder_{&context_};
    Step<PolledUnaryCall> accepted_{this, &PolledUnaryCall::Accepted};
    Step<PolledUnaryCall> finished_{this, &PolledUnaryCall::FinishDone};
};

// One call of TerrainAdmin: its answer may come later from another thread (a reload's, the edit
// feed's), and the call stays alive until it has.
template <typename Request, typename Response>
class PolledAdminCall final : public PolledCall {
  public:
    using Serve = void (AdminServiceImpl::*)(grpc::ServerContextBase&, const Request&, Response*,
                                             AdminServiceImpl::Answer);

    static void Await(AdminServiceImpl& admin, Rpc rpc, Serve serve,
                      grpc::ServerCompletionQueue* queue, LiveCalls& live) {
        auto* call = new PolledAdminCall(admin, rpc, serve, queue, live);
        call->Arm();
        admin.RequestCall(rpc, &call->context_, &call->request_, &call->responder_, queue,
                          &call->accepted_);
    }

  private:
    PolledAdminCall(AdminServiceImpl& admin, Rpc rpc, Serve serve,
                    grpc::ServerCompletionQueue* queue, LiveCalls& live)
        : PolledCall(live), admin_(admin), rpc_(rpc), serve_(serve), queue_(queue) {}

    void Accepted(bool ok) {
        if (!ok) {
            NeverAccepted();
            return;
        }
        Await(admin_, rpc_, serve_, queue_, live_);
        OperationStarted();  // the answer to come
        (admin_.*serve_)(context_, request_, &response_, [this](const grpc::Status& status) {
            OperationStarted();
            FinishUnary(responder_, response_, status, &finished_);
            OperationEnded();  // the answer came
        });
    }
    void FinishDone(bool /*ok*/) { OperationEnded(); }

    AdminServiceImpl& admin_;
    const Rpc rpc_;
    const Serve serve_;
    grpc::ServerCompletionQueue* const queue_;
    Request request_;
    Response response_;
    grpc::ServerAsyncResponseWriter<Response> responder_{&context_};
    Step<PolledAdminCall> accepted_{this, &PolledAdminCall::Accepted};
    Step<PolledAdminCall> finished_{this, &PolledAdminCall::FinishDone};
};

using PolledReload = PolledAdminCall<v1::ReloadRequest, v1::ReloadResponse>;
using PolledEdit = PolledAdminCall<v1::EditTerrainRequest, v1::EditTerrainResponse>;

}  // namespace

void ServeOnPollers(CallPollers& pollers, TerrainServiceImpl& service, AdminServiceImpl& admin) {
    service.ServeOnQueues();
    admin.ServeOnQueues();
    pollers.Add([&service](grpc::ServerCompletionQueue* queue, LiveCalls& live) {
        PolledFollowCall::Await(service, queue, live);
    });
    for (const Rpc rpc : {Rpc::kGetTerrainInfo, Rpc::kQueryHeights, Rpc::kSamplePath}) {
        pollers.Add([&service, rpc](grpc::ServerCompletionQueue* queue, LiveCalls& live) {
            PolledUnaryCall::Await(service, rpc, queue, live);
        });
    }
    pollers.Add([&admin](grpc::ServerCompletionQueue* queue, LiveCalls& live) {
        PolledReload::Await(admin, Rpc::kReload, &AdminServiceImpl::AnswerReload, queue, live);
    });
    pollers.Add([&admin](grpc::ServerCompletionQueue* queue, LiveCalls& live) {
        PolledEdit::Await(admin, Rpc::kEditTerrain, &AdminServiceImpl::AnswerEdit, queue, live);
    });
}

}  // namespace terrain::server
