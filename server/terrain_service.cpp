#include "terrain_service.h"

#include <spdlog/spdlog.h>

#include <utility>

#include "follow_reactor.h"
#include "follow_stream.h"
#include "handlers.h"
#include "status_mapping.h"
#include "unary_call.h"

namespace terrain::server {
namespace {

constexpr std::chrono::milliseconds kSweepPeriod{1000};

constexpr Rpc kServiceRpcs[] = {Rpc::kGetTerrainInfo, Rpc::kQueryHeights, Rpc::kSamplePath,
                                Rpc::kFollow};

// A Follow stream refused at its start: finished at once with `status`, reads nothing.
class RefusedStream final : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
  public:
    explicit RefusedStream(const grpc::Status& status) { Finish(status); }
    void OnDone() override { delete this; }
};

}  // namespace

TerrainServiceImpl::TerrainServiceImpl(std::shared_ptr<const Catalogue> catalogue,
                                       ServerConfig config, Authenticator authenticator)
    : catalogue_(std::move(catalogue)),
      config_(std::move(config)),
      authenticator_(std::move(authenticator)),
      metrics_(std::make_shared<Metrics>(FollowStream::kSessionBytes)),
      accounts_(config_, *metrics_, FollowStream::kSessionBytes),
      housekeeper_(kSweepPeriod, [this] {
          accounts_.ForgetIdle(ClientAccounts::Clock::now());
          trimmer_.Observe(metrics_->Sessions(),
                           static_cast<int64_t>(accounts_.total_pending_bytes()),
                           static_cast<int64_t>(metrics_->OpenStreams()) +
                               static_cast<int64_t>(accounts_.total_unary_calls()));
      }) {}

TerrainServiceImpl::~TerrainServiceImpl() { housekeeper_.Stop(); }

template <typename Request, typename Response, typename Answer>
void TerrainServiceImpl::Unary(grpc::ServerContextBase& context, UnaryCall& call, Scope scope,
                               const grpc::ByteBuffer* request_bytes,
                               grpc::ByteBuffer* response_bytes, Answer answer) {
    const Rpc rpc = call.rpc();
    Caller caller;
    if (const grpc::Status status = authenticator_.Authenticate(context, scope, caller);
        !status.ok()) {
        metrics_->CountAuthFailure(status.error_code() == grpc::StatusCode::PERMISSION_DENIED);
        call.Respond(status);
        return;
    }
    std::shared_ptr<ClientAccount> account = accounts_.Get(caller.identity);
    if (const std::optional<Refusal> refusal = account->TryStartUnary()) {
        AddRetryHint(context, *refusal);
        call.Respond(Refused(*refusal, caller.identity));
        return;
    }
    call.HoldSlot(account);
    Request request;
    grpc::ByteBuffer copy(*request_bytes);  // Deserialize consumes its buffer
    if (!grpc::SerializationTraits<Request>::Deserialize(&copy, &request).ok()) {
        metrics_->CountUnparsable();
        call.Respond(
            Unparsable(Request::descriptor()->full_name().c_str(), request_bytes->Length()));
        return;
    }
    Response response;
    std::optional<Refusal> refusal;
    grpc::Status status = answer(request, response, *account, refusal);
    if (refusal) AddRetryHint(context, *refusal);
    if (!status.ok()) {
        call.Respond(status);
        return;
    }
    const size_t bytes = response.ByteSizeLong();
    if (bytes > config_.limits.max_answer_bytes) {
        metrics_->CountRefusal(Limit::kAnswerBytes);
        call.Respond(AnswerTooLarge(NameOf(rpc).method, bytes, config_.limits.max_answer_bytes));
        return;
    }
    if (refusal = account->TryHoldAnswer(bytes); refusal) {
        AddRetryHint(context, *refusal);
        call.Respond(Refused(*refusal, caller.identity));
        return;
    }
    call.HoldAnswer(bytes);
    bool own_buffer = false;
    status = grpc::SerializationTraits<Response>::Serialize(response, response_bytes, &own_buffer);
    if (!status.ok()) {
        call.Respond({grpc::StatusCode::INTERNAL, "terrain service: cannot serialize the answer"});
        return;
    }
    metrics_->AddResults(rpc, CountResults(response));
    call.Respond(grpc::Status::OK);
}

void TerrainServiceImpl::AnswerUnary(grpc::ServerContextBase& context, UnaryCall& call,
                                     const grpc::ByteBuffer* request, grpc::ByteBuffer* response) {
    switch (call.rpc()) {
        case Rpc::kGetTerrainInfo:
            Unary<v1::GetTerrainInfoRequest, v1::GetTerrainInfoResponse>(
                context, call, Scope::kInfo, request, response,
                [this](const v1::GetTerrainInfoRequest& in, v1::GetTerrainInfoResponse& out,
                       ClientAccount&, std::optional<Refusal>&) {
                    return AnswerGetTerrainInfo(*catalogue_.Get(), config_, in, out);
                });
            return;
        case Rpc::kQueryHeights:
            Unary<v1::QueryHeightsRequest, v1::QueryHeightsResponse>(
                context, call, Scope::kQuery, request, response,
                [this](const v1::QueryHeightsRequest& in, v1::QueryHeightsResponse& out,
                       ClientAccount& account, std::optional<Refusal>& refusal) {
                    const auto points = static_cast<uint64_t>(in.points_size());
                    if (points > 0 && points <= config_.max_batch_updates) {
                        refusal = account.TryUpdates(points);
                        if (refusal) return Refused(*refusal, account.identity());
                    }
                    grpc::Status status = AnswerQueryHeights(*catalogue_.Get(), config_, in, out);
                    if (status.ok()) metrics_->AddQueryPoints(points);
                    return status;
                });
            return;
        case Rpc::kSamplePath:
            Unary<v1::SamplePathRequest, v1::SamplePathResponse>(
                context, call, Scope::kQuery, request, response,
                [this](const v1::SamplePathRequest& in, v1::SamplePathResponse& out, ClientAccount&,
                       std::optional<Refusal>&) {
                    return AnswerSamplePath(*catalogue_.Get(), config_, in, out);
                });
            return;
        default:
            call.Respond({grpc::StatusCode::INTERNAL, "terrain service: not a unary method"});
    }
}

grpc::ServerUnaryReactor* TerrainServiceImpl::CallbackUnary(grpc::CallbackServerContext* context,
                                                            Rpc rpc,
                                                            const grpc::ByteBuffer* request,
                                                            grpc::ByteBuffer* response) {
    // Deletes itself once done.
    auto* call = new CallbackUnaryCall(context, rpc, housekeeper_, *metrics_,
                                       std::chrono::seconds(config_.write_timeout_seconds));
    AnswerUnary(*context, *call, request, response);
    return call;
}

grpc::ServerUnaryReactor* TerrainServiceImpl::GetTerrainInfo(grpc::CallbackServerContext* context,
                                                             const grpc::ByteBuffer* request,
                                                             grpc::ByteBuffer* response) {
    return CallbackUnary(context, Rpc::kGetTerrainInfo, request, response);
}

grpc::ServerUnaryReactor* TerrainServiceImpl::QueryHeights(grpc::CallbackServerContext* context,
                                                           const grpc::ByteBuffer* request,
                                                           grpc::ByteBuffer* response) {
    return CallbackUnary(context, Rpc::kQueryHeights, request, response);
}

grpc::ServerUnaryReactor* TerrainServiceImpl::SamplePath(grpc::CallbackServerContext* context,
                                                         const grpc::ByteBuffer* request,
                                                         grpc::ByteBuffer* response) {
    return CallbackUnary(context, Rpc::kSamplePath, request, response);
}

grpc::Status TerrainServiceImpl::AdmitFollow(grpc::ServerContextBase& context,
                                             std::shared_ptr<ClientAccount>& account) {
    metrics_->Started(Rpc::kFollow);
    const grpc::Status status = [&]() -> grpc::Status {
        Caller caller;
        if (grpc::Status refused = authenticator_.Authenticate(context, Scope::kFollow, caller);
            !refused.ok()) {
            metrics_->CountAuthFailure(refused.error_code() == grpc::StatusCode::PERMISSION_DENIED);
            return refused;
        }
        if (!metrics_->TryOpenStream(config_.max_streams)) {
            metrics_->CountRefusal(Limit::kStreams);
            context.AddTrailingMetadata(kRetryPushbackTrailer, "1000");
            return TooManyStreams(config_.max_streams);
        }
        std::shared_ptr<ClientAccount> client = accounts_.Get(caller.identity);
        if (const std::optional<Refusal> refusal = client->TryOpenStream()) {
            metrics_->CloseStream();
            AddRetryHint(context, *refusal);
            return Refused(*refusal, caller.identity);
        }
        account = std::move(client);
        return grpc::Status::OK;
    }();
    if (!status.ok()) metrics_->Handled(Rpc::kFollow, status.error_code());
    return status;
}

grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* TerrainServiceImpl::Follow(
    grpc::CallbackServerContext* context) {
    std::shared_ptr<ClientAccount> account;
    if (const grpc::Status status = AdmitFollow(*context, account); !status.ok()) {
        return new RefusedStream(status);
    }
    // Deletes itself in OnDone, uncounting its stream there.
    return new FollowReactor(context, catalogue_, config_, *metrics_, housekeeper_,
                             std::move(account));
}

void TerrainServiceImpl::ServeOnQueues() {
    // The generated WithRawCallbackMethod_* registered callback handlers; without a handler gRPC
    // registers a method for RequestAsync* instead (what the generated WithRawMethod_* do).
    // Chosen at run time, so one binary serves either way.
    for (const Rpc rpc : kServiceRpcs) {
        MarkMethodRawCallback(MethodIndex(rpc), nullptr);
        MarkMethodRaw(MethodIndex(rpc));
    }
}

void TerrainServiceImpl::RequestFollow(
    grpc::ServerContext* context,
    grpc::ServerAsyncReaderWriter<grpc::ByteBuffer, grpc::ByteBuffer>* stream,
    grpc::ServerCompletionQueue* queue, void* tag) {
    RequestAsyncBidiStreaming(MethodIndex(Rpc::kFollow), context, stream, queue, queue, tag);
}

void TerrainServiceImpl::RequestUnary(Rpc rpc, grpc::ServerContext* context,
                                      grpc::ByteBuffer* request,
                                      grpc::ServerAsyncResponseWriter<grpc::ByteBuffer>* responder,
                                      grpc::ServerCompletionQueue* queue, void* tag) {
    RequestAsyncUnary(MethodIndex(rpc), context, request, responder, queue, queue, tag);
}

}  // namespace terrain::server
