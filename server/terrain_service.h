// TerrainServiceImpl: terrain.v1.TerrainService, on gRPC's callback API or, once ServeOnQueues
// was called, on our own polled completion queues (call_pollers.h). Every method is raw (byte
// buffers in and out): the service parses requests itself, so a message that does not parse is
// INVALID_ARGUMENT with a message, and serializes answers itself, so it knows the bytes it holds
// for a peer before it sends them. Unary calls are UnaryCalls; each Follow stream gets its own
// FollowCall, driven by a FollowReactor on the callback API or a PolledFollowCall on a queue.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>

#include "auth.h"
#include "catalogue.h"
#include "client_accounts.h"
#include "housekeeper.h"
#include "metrics.h"
#include "served_terrain.h"
#include "server_config.h"
#include "terrain/v1/terrain.grpc.pb.h"
#include "unary_call.h"

namespace terrain::server {

using RawTerrainService = v1::TerrainService::WithRawCallbackMethod_GetTerrainInfo<
    v1::TerrainService::WithRawCallbackMethod_QueryHeights<
        v1::TerrainService::WithRawCallbackMethod_Follow<
            v1::TerrainService::WithRawCallbackMethod_SamplePath<v1::TerrainService::Service>>>>;

class TerrainServiceImpl final : public RawTerrainService {
  public:
    TerrainServiceImpl(std::shared_ptr<const Catalogue> catalogue, ServerConfig config,
                       Authenticator authenticator);
    ~TerrainServiceImpl() override;

    // The service's counters, for the metrics endpoint (and tests).
    [[nodiscard]] const std::shared_ptr<Metrics>& metrics() const { return metrics_; }
    [[nodiscard]] const ClientAccounts& accounts() const { return accounts_; }
    [[nodiscard]] ClientAccounts& accounts() { return accounts_; }
    // The datasets served; a reload swaps them.
    [[nodiscard]] LiveCatalogue& catalogue() { return catalogue_; }
    [[nodiscard]] const ServerConfig& config() const { return config_; }
    [[nodiscard]] const Authenticator& authenticator() const { return authenticator_; }
    [[nodiscard]] Housekeeper& housekeeper() { return housekeeper_; }

    // Every method on completion queues: each becomes an async one, requested by RequestFollow
    // and RequestUnary (polled_terrain_calls.h). Call before the server is built.
    void ServeOnQueues();
    void RequestFollow(grpc::ServerContext* context,
                       grpc::ServerAsyncReaderWriter<grpc::ByteBuffer, grpc::ByteBuffer>* stream,
                       grpc::ServerCompletionQueue* queue, void* tag);
    void RequestUnary(Rpc rpc, grpc::ServerContext* context, grpc::ByteBuffer* request,
                      grpc::ServerAsyncResponseWriter<grpc::ByteBuffer>* responder,
                      grpc::ServerCompletionQueue* queue, void* tag);
    // Answers one unary call of `call.rpc()` (begun): authenticate, take a call slot, parse,
    // answer into `response`, hold the answer's bytes until the peer has them, Respond.
    void AnswerUnary(grpc::ServerContextBase& context, UnaryCall& call,
                     const grpc::ByteBuffer* request, grpc::ByteBuffer* response);
    // Admits a new Follow stream: authenticated, within the server's and the client's stream
    // limits. On OK `account` is the client's and the stream is counted (FollowCall::Done
    // uncounts it); otherwise the status is the refusal to finish the stream with, counted too.
    [[nodiscard]] grpc::Status AdmitFollow(grpc::ServerContextBase& context,
                                           std::shared_ptr<ClientAccount>& account);

    grpc::ServerUnaryReactor* GetTerrainInfo(grpc::CallbackServerContext* context,
                                             const grpc::ByteBuffer* request,
                                             grpc::ByteBuffer* response) override;
    grpc::ServerUnaryReactor* QueryHeights(grpc::CallbackServerContext* context,
                                           const grpc::ByteBuffer* request,
                                           grpc::ByteBuffer* response) override;
    grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* Follow(
        grpc::CallbackServerContext* context) override;
    grpc::ServerUnaryReactor* SamplePath(grpc::CallbackServerContext* context,
                                         const grpc::ByteBuffer* request,
                                         grpc::ByteBuffer* response) override;

  private:
    // AnswerUnary for one method: `answer` fills the response (or returns why not).
    template <typename Request, typename Response, typename Answer>
    void Unary(grpc::ServerContextBase& context, UnaryCall& call, Scope scope,
               const grpc::ByteBuffer* request, grpc::ByteBuffer* response, Answer answer);
    // A unary call on the callback API.
    grpc::ServerUnaryReactor* CallbackUnary(grpc::CallbackServerContext* context, Rpc rpc,
                                            const grpc::ByteBuffer* request,
                                            grpc::ByteBuffer* response);

    LiveCatalogue catalogue_;
    const ServerConfig config_;
    const Authenticator authenticator_;
    const std::shared_ptr<Metrics> metrics_;
    ClientAccounts accounts_;
    MemoryTrimmer trimmer_;  // used by the housekeeper's thread only
    // Last: its thread visits streams and calls, so it starts last and stops first.
    Housekeeper housekeeper_;
};

}  // namespace terrain::server
