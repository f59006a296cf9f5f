// Errors on the wire: a message that does not parse, text that is not UTF-8, and limit
// messages that say what the client did in words.
#include <grpcpp/generic/generic_stub.h>
#include <gtest/gtest.h>

#include <chrono>
#include <future>
#include <memory>
#include <string>

#include "server_test_support.h"
#include "terrain/text_safety.h"

namespace terrain::server {
namespace {

using namespace std::chrono_literals;
using testkit::ChannelTo;
using testkit::Start;
using testkit::StubFor;

grpc::ByteBuffer Bytes(const std::string& bytes) {
    grpc::Slice slice(bytes);
    return grpc::ByteBuffer(&slice, 1);
}

// A wire-format field with wire type 7, which does not exist: no proto parses it.
const std::string kGarbage("\x0f\xff\xff\xff\x01", 5);

TEST(ProtocolTest, AFollowMessageThatDoesNotParseEndsTheStreamWithInvalidArgument) {
    auto running = Start({});
    grpc::GenericStub generic(ChannelTo(running->port));
    grpc::CompletionQueue cq;
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 10s);
    auto call = generic.PrepareCall(&context, "/terrain.v1.TerrainService/Follow", &cq);
    void* tag = nullptr;
    bool ok = false;
    auto step = [&](intptr_t expected) {
        return cq.Next(&tag, &ok) && reinterpret_cast<intptr_t>(tag) == expected && ok;
    };
    call->StartCall(reinterpret_cast<void*>(1));
    ASSERT_TRUE(step(1));
    // First a good message, answered; then garbage.
    v1::FollowRequest good;
    *good.add_updates() = testkit::Update(1, 1, 55, 55);
    call->Write(Bytes(good.SerializeAsString()), reinterpret_cast<void*>(2));
    ASSERT_TRUE(step(2));
    grpc::ByteBuffer answer;
    call->Read(&answer, reinterpret_cast<void*>(3));
    ASSERT_TRUE(step(3));
    call->Write(Bytes(kGarbage), reinterpret_cast<void*>(4));
    ASSERT_TRUE(step(4));
    call->Read(&answer, reinterpret_cast<void*>(5));
    ASSERT_TRUE(cq.Next(&tag, &ok));
    EXPECT_FALSE(ok);  // no answer to the garbage: the stream ends
    grpc::Status status;
    call->Finish(&status, reinterpret_cast<void*>(6));
    ASSERT_TRUE(step(6));
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(status.error_message().find("does not parse as terrain.v1.FollowRequest"),
              std::string::npos)
        << status.error_message();
    cq.Shutdown();
    while (cq.Next(&tag, &ok)) {
    }
}

TEST(ProtocolTest, AUnaryRequestThatDoesNotParseIsInvalidArgument) {
    auto running = Start({});
    grpc::GenericStub generic(ChannelTo(running->port));
    for (const char* method :
         {"/terrain.v1.TerrainService/QueryHeights", "/terrain.v1.TerrainService/SamplePath",
          "/terrain.v1.TerrainService/GetTerrainInfo"}) {
        grpc::ClientContext context;
        grpc::ByteBuffer request = Bytes(kGarbage), response;
        std::promise<grpc::Status> done;
        generic.UnaryCall(&context, method, grpc::StubOptions(), &request, &response,
                          [&](grpc::Status s) { done.set_value(std::move(s)); });
        const grpc::Status status = done.get_future().get();
        EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << method;
        EXPECT_NE(status.error_message().find("does not parse"), std::string::npos) << method;
    }
    // Each call's slot goes back in its OnDone, just after the client has the answer.
    EXPECT_TRUE(
        testkit::Eventually([&] { return running->service->accounts().total_unary_calls() == 0; }));
}

TEST(ProtocolTest, MetadataThatIsNotUtf8IsServedEscaped) {
    std::shared_ptr<ServedTerrain> served = testkit::MakeSmallTerrain();
    served->metadata.source_name = "h\xE4me.asc";             // Latin-1
    served->metadata.crs.name = "bad \x1B[2J name \xC0\xAF";  // an escape and an overlong form
    ServerConfig config;
    config.listen_address = "127.0.0.1:0";
    auto running = BuildServer(config, served);
    grpc::ClientContext context;
    v1::GetTerrainInfoResponse info;
    const grpc::Status status = StubFor(running->port)->GetTerrainInfo(&context, {}, &info);
    ASSERT_TRUE(status.ok()) << status.error_message();  // parsed: valid UTF-8 on the wire
    EXPECT_EQ(info.source_name(), "h\\xE4me.asc");
    EXPECT_TRUE(IsValidUtf8(info.crs_name()));
    EXPECT_EQ(info.crs_name().find('\x1B'), std::string::npos);
}

TEST(ProtocolTest, APathTooLongForItsSpacingSaysSoInWords) {
    auto running = Start({});
    v1::SamplePathRequest path;
    path.add_vertices()->set_x(0);
    path.add_vertices()->set_x(100);
    path.set_spacing(1e-300);
    grpc::ClientContext context;
    v1::SamplePathResponse response;
    const grpc::Status status = StubFor(running->port)->SamplePath(&context, path, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(status.error_message().find("the path is 100 plan units long; at spacing 1e-300"),
              std::string::npos)
        << status.error_message();
    EXPECT_LT(status.error_message().size(), 250u) << status.error_message();
}

}  // namespace
}  // namespace terrain::server
