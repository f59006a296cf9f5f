// tf-async-floor: what a single-update Follow message costs gRPC 1.51 at the least on this
// machine. A null Follow service (every update answered OK, height 0, as `--locator null`) on
// the asynchronous completion-queue API alone: no callback service, no health or reflection
// service, no sync server threads; each thread polls its own queue and handles every
// completion it finds there. tf-server cannot get below this for a message, whatever its own
// threading, so it measures how far gRPC's other threads (the callback API's "nexting" threads,
// which also poll every socket) put tf-server from the floor (docs/wire-formats.md).
//
// --health and --reflection add what tf-server also serves (gRPC's default health service, on
// the callback API in 1.51; server reflection, on the sync API), to show what each one's threads
// cost a message.
//
// It answers GetTerrainInfo with the bytes of a real server's answer (--info-from HOST:PORT at
// the start), so tf-load walks the same terrain's bounds; every other method is UNIMPLEMENTED.
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/generic/async_generic_service.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/codegen/proto_utils.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "terrain/v1/terrain.grpc.pb.h"

namespace {

using namespace terrain;

constexpr const char* kFollow = "/terrain.v1.TerrainService/Follow";
constexpr const char* kInfo = "/terrain.v1.TerrainService/GetTerrainInfo";

template <typename Message>
grpc::ByteBuffer Serialize(const Message& message) {
    grpc::ByteBuffer bytes;
    bool own = false;
    (void)grpc::SerializationTraits<Message>::Serialize(message, &bytes, &own);
    return bytes;
}

// One call from its request to its finish, one operation in flight at a time: read a message,
// answer it, read the next.
class Call {
  public:
    static void Await(grpc::AsyncGenericService& service, grpc::ServerCompletionQueue* queue,
                      const grpc::ByteBuffer& info) {
        auto* call = new Call(service, queue, info);
        service.RequestCall(&call->context_, &call->stream_, queue, queue, call);
    }

    void Proceed(bool ok) {
        switch (step_) {
            case Step::kAccept:
                if (!ok) {  // shutting down
                    delete this;
                    return;
                }
                Await(service_, queue_, info_);
                if (context_.method() != kFollow && context_.method() != kInfo) {
                    Finish(grpc::Status(grpc::StatusCode::UNIMPLEMENTED, context_.method()));
                    return;
                }
                Read();
                return;
            case Step::kRead:
                if (!ok) {
                    Finish(grpc::Status::OK);
                    return;
                }
                if (context_.method() == kInfo) {
                    step_ = Step::kFinish;
                    stream_.WriteAndFinish(info_, {}, grpc::Status::OK, this);
                    return;
                }
                Answer();
                return;
            case Step::kWrite:
                if (!ok) {
                    Finish(grpc::Status(grpc::StatusCode::CANCELLED, "write failed"));
                    return;
                }
                Read();
                return;
            case Step::kFinish:
                delete this;
                return;
        }
    }

  private:
    enum class Step { kAccept, kRead, kWrite, kFinish };

    Call(grpc::AsyncGenericService& service, grpc::ServerCompletionQueue* queue,
         const grpc::ByteBuffer& info)
        : service_(service), queue_(queue), info_(info) {}

    void Read() {
        step_ = Step::kRead;
        stream_.Read(&in_, this);
    }
    void Finish(const grpc::Status& status) {
        step_ = Step::kFinish;
        stream_.Finish(status, this);
    }
    void Answer() {
        if (!grpc::SerializationTraits<v1::FollowRequest>::Deserialize(&in_, &request_).ok()) {
            Finish(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "not a FollowRequest"));
            return;
        }
        response_.Clear();
        for (const v1::EntityUpdate& update : request_.updates()) {
            v1::EntityResult& result = *response_.add_results();
            result.set_entity_id(update.entity_id());
            result.set_sequence(update.sequence());
            result.set_status(v1::LOCATE_STATUS_OK);
            result.mutable_position()->set_x(update.x());
            result.mutable_position()->set_y(update.y());
        }
        out_ = Serialize(response_);
        step_ = Step::kWrite;
        stream_.Write(out_, this);
    }

    grpc::AsyncGenericService& service_;
    grpc::ServerCompletionQueue* const queue_;
    const grpc::ByteBuffer& info_;
    grpc::GenericServerContext context_;
    grpc::GenericServerAsyncReaderWriter stream_{&context_};
    Step step_ = Step::kAccept;
    grpc::ByteBuffer in_, out_;
    v1::FollowRequest request_;
    v1::FollowResponse response_;
};

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{
        "A null Follow service on gRPC's completion-queue API alone: the floor of a "
        "message's server CPU"};
    std::string listen = "127.0.0.1:0", info_from, port_file;
    unsigned threads = 1;
    app.add_option("--listen", listen, "host:port to serve on")->capture_default_str();
    app.add_option("--info-from", info_from, "a tf-server whose GetTerrainInfo answer to repeat")
        ->required();
    app.add_option("--port-file", port_file, "write the bound port here once listening");
    app.add_option("--threads", threads, "completion queues, each polled by its own thread")
        ->check(CLI::Range(1u, 64u))
        ->capture_default_str();
    bool health = false, reflection = false;
    app.add_flag("--health", health, "also serve gRPC's default health service (callback API)");
    app.add_flag("--reflection", reflection, "also serve server reflection (sync API)");
    CLI11_PARSE(app, argc, argv);

    v1::GetTerrainInfoResponse info;
    {
        auto stub = v1::TerrainService::NewStub(
            grpc::CreateChannel(info_from, grpc::InsecureChannelCredentials()));
        grpc::ClientContext context;
        context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
        if (const grpc::Status status = stub->GetTerrainInfo(&context, {}, &info); !status.ok()) {
            std::fprintf(stderr, "tf-async-floor: GetTerrainInfo from %s failed: %s\n",
                         info_from.c_str(), status.error_message().c_str());
            return 1;
        }
    }
    info.set_locator("null");
    const grpc::ByteBuffer info_bytes = Serialize(info);

    grpc::EnableDefaultHealthCheckService(health);
    if (reflection) grpc::reflection::InitProtoReflectionServerBuilderPlugin();
    grpc::AsyncGenericService service;
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort(listen, grpc::InsecureServerCredentials(), &port);
    builder.RegisterAsyncGenericService(&service);
    std::vector<std::unique_ptr<grpc::ServerCompletionQueue>> queues;
    for (unsigned i = 0; i < threads; ++i) queues.push_back(builder.AddCompletionQueue());
    const std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
    if (!server || port == 0) {
        std::fprintf(stderr, "tf-async-floor: cannot listen on %s\n", listen.c_str());
        return 1;
    }
    for (const auto& queue : queues) Call::Await(service, queue.get(), info_bytes);
    if (!port_file.empty()) std::ofstream(port_file) << port << "\n";
    std::fprintf(stderr, "tf-async-floor: serving on port %d with %u polled queues%s%s\n", port,
                 threads, health ? ", health" : "", reflection ? ", reflection" : "");
    std::vector<std::thread> pollers;
    for (const auto& queue : queues) {
        pollers.emplace_back([queue = queue.get()] {
            void* tag = nullptr;
            bool ok = false;
            while (queue->Next(&tag, &ok)) static_cast<Call*>(tag)->Proceed(ok);
        });
    }
    for (std::thread& poller : pollers) poller.join();  // serves until killed
    return 0;
}
