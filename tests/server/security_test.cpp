// Transport security and identity: TLS, mTLS, bearer tokens and their scopes, who a client is
// (token name, else certificate subject, else address), and the start-up checks that name a
// bad certificate, key or tokens file.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "auth.h"
#include "server_test_support.h"
#include "terrain/client/client_error.h"

namespace terrain::server {
namespace {

using testkit::ChannelTo;
using testkit::Start;
using testkit::StubFor;
using testkit::TempFile;
using testkit::TestCertificates;

std::string Cert(const std::string& name) { return TestCertificates() + "/" + name; }

ServerConfig TlsConfig(bool mutual) {
    ServerConfig config;
    config.tls.cert_file = Cert("server.crt");
    config.tls.key_file = Cert("server.key");
    if (mutual) config.tls.client_ca_file = Cert("ca.crt");
    return config;
}

client::ChannelSecurity TlsClient(const std::string& client_name = "") {
    client::ChannelSecurity security;
    security.ca_file = Cert("ca.crt");
    if (!client_name.empty()) {
        security.cert_file = Cert(client_name + ".crt");
        security.key_file = Cert(client_name + ".key");
    }
    return security;
}

grpc::Status Info(int port, const client::ChannelSecurity& security,
                  v1::GetTerrainInfoResponse* out = nullptr) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
    v1::GetTerrainInfoResponse info;
    const grpc::Status status = StubFor(port, security)->GetTerrainInfo(&context, {}, &info);
    if (out != nullptr) *out = info;
    return status;
}

// Opens a Follow stream, sends one update and returns how the server answered: OK with a
// result, or the status that ended the stream.
grpc::Status OneFollow(const std::shared_ptr<grpc::Channel>& channel) {
    auto stub = v1::TerrainService::NewStub(channel);
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
    auto stream = stub->Follow(&context);
    v1::FollowRequest request;
    *request.add_updates() = testkit::Update(1, 1, 55, 55);
    v1::FollowResponse response;
    if (stream->Write(request) && stream->Read(&response)) {
        stream->WritesDone();
        return stream->Finish();
    }
    return stream->Finish();
}

TEST(SecurityTest, ATlsServerAnswersTlsClientsAndNotPlaintextOnes) {
    auto running = Start(TlsConfig(false));
    v1::GetTerrainInfoResponse info;
    const grpc::Status tls = Info(running->port, TlsClient(), &info);
    ASSERT_TRUE(tls.ok()) << tls.error_code() << " " << tls.error_message();
    EXPECT_GT(info.triangle_count(), 0u);
    const grpc::Status plaintext = Info(running->port, {});
    EXPECT_EQ(plaintext.error_code(), grpc::StatusCode::UNAVAILABLE);
    // A client that does not trust the server's CA refuses it.
    client::ChannelSecurity system_roots;
    system_roots.tls = true;
    EXPECT_EQ(Info(running->port, system_roots).error_code(), grpc::StatusCode::UNAVAILABLE);
}

TEST(SecurityTest, MutualTlsNeedsAClientCertificateFromItsCa) {
    auto running = Start(TlsConfig(true));
    EXPECT_TRUE(Info(running->port, TlsClient("client")).ok());
    EXPECT_EQ(Info(running->port, TlsClient()).error_code(), grpc::StatusCode::UNAVAILABLE);
    EXPECT_EQ(Info(running->port, TlsClient("stranger")).error_code(),
              grpc::StatusCode::UNAVAILABLE);
}

TEST(SecurityTest, AClientIsNamedByItsCertificateSubject) {
    ServerConfig config = TlsConfig(true);
    config.limits.max_client_streams = 1;
    auto running = Start(config);
    const auto channel = ChannelTo(running->port, TlsClient("client"));
    auto stub = v1::TerrainService::NewStub(channel);
    grpc::ClientContext first;
    auto open = stub->Follow(&first);  // holds the client's only stream
    v1::FollowRequest request;
    *request.add_updates() = testkit::Update(1, 1, 55, 55);
    v1::FollowResponse response;
    ASSERT_TRUE(open->Write(request) && open->Read(&response));
    const grpc::Status second = OneFollow(channel);
    EXPECT_EQ(second.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_NE(second.error_message().find("client 'cert:"), std::string::npos)
        << second.error_message();
    EXPECT_NE(second.error_message().find("CN=terrain-client"), std::string::npos)
        << second.error_message();
    EXPECT_NE(second.error_message().find("max_client_streams = 1"), std::string::npos);
    first.TryCancel();
}

class TokenTest : public ::testing::Test {
  protected:
    void SetUp() override {
        tokens_ = TempFile("tokens",
                           "# name token scopes\n"
                           "alice alice-token-0123456789\n"
                           "\n"
                           "quentin quentin-token-0123456789 query\n");
        ServerConfig config;
        config.tokens_file = tokens_;
        config.limits.max_client_streams = 1;
        running_ = Start(config);
    }
    void TearDown() override { std::filesystem::remove(tokens_); }

    static client::ChannelSecurity Token(const std::string& token) {
        client::ChannelSecurity security;
        security.token = token;
        return security;
    }

    std::string tokens_;
    std::unique_ptr<RunningServer> running_;
};

TEST_F(TokenTest, ACallWithoutATokenIsUnauthenticated) {
    const grpc::Status status = Info(running_->port, {});
    EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_NE(status.error_message().find("authorization: Bearer"), std::string::npos);
    EXPECT_EQ(OneFollow(ChannelTo(running_->port)).error_code(), grpc::StatusCode::UNAUTHENTICATED);
}

TEST_F(TokenTest, AnUnknownTokenIsUnauthenticated) {
    const grpc::Status status = Info(running_->port, Token("alice-token-0123456788"));
    EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_NE(status.error_message().find("not valid"), std::string::npos);
}

TEST_F(TokenTest, ATokenWithoutTheScopeIsPermissionDenied) {
    const auto quentin = Token("quentin-token-0123456789");
    EXPECT_TRUE(Info(running_->port, quentin).ok());  // every token may ask what is served
    grpc::ClientContext context;
    v1::QueryHeightsRequest request;
    request.add_points()->set_x(55);
    v1::QueryHeightsResponse response;
    EXPECT_TRUE(StubFor(running_->port, quentin)->QueryHeights(&context, request, &response).ok());
    const grpc::Status follow = OneFollow(ChannelTo(running_->port, quentin));
    EXPECT_EQ(follow.error_code(), grpc::StatusCode::PERMISSION_DENIED);
    EXPECT_NE(follow.error_message().find("'quentin'"), std::string::npos);
    EXPECT_NE(follow.error_message().find("'follow' scope"), std::string::npos);
    EXPECT_TRUE(OneFollow(ChannelTo(running_->port, Token("alice-token-0123456789"))).ok());
}

TEST_F(TokenTest, TheTokenNamesTheClientForItsLimits) {
    const auto alice = ChannelTo(running_->port, Token("alice-token-0123456789"));
    auto stub = v1::TerrainService::NewStub(alice);
    grpc::ClientContext first;
    auto open = stub->Follow(&first);
    v1::FollowRequest request;
    *request.add_updates() = testkit::Update(1, 1, 55, 55);
    v1::FollowResponse response;
    ASSERT_TRUE(open->Write(request) && open->Read(&response));
    const grpc::Status second = OneFollow(alice);
    EXPECT_EQ(second.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_NE(second.error_message().find("client 'token:alice'"), std::string::npos)
        << second.error_message();
    // Another client's streams are its own.
    EXPECT_TRUE(
        OneFollow(ChannelTo(running_->port, Token("quentin-token-0123456789"))).error_code() ==
        grpc::StatusCode::PERMISSION_DENIED);
    first.TryCancel();
}

TEST(TokensFileTest, EveryFaultNamesTheFileAndLine) {
    const auto fails_with = [](const std::string& text, const std::string& expected) {
        const std::string path = TempFile("tokens", text);
        try {
            (void)ReadTokensFile(path);
            ADD_FAILURE() << "accepted: " << text;
        } catch (const std::runtime_error& e) {
            EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
        }
        std::filesystem::remove(path);
    };
    fails_with("alice short\n", ":1: the token of 'alice' has 5 characters; at least 16");
    fails_with("alice 0123456789abcdef0 fly\n", ":1: unknown scope 'fly'");
    fails_with("a 0123456789abcdef0\na 0123456789abcdef1\n", ":2: the name 'a' is given twice");
    fails_with("a 0123456789abcdef0\nb 0123456789abcdef0\n", ":2: this token is given twice");
    fails_with("alice\n", ":1: expected NAME TOKEN");
    fails_with("a 0123456789abcdef0 query x\n", ":1: more than NAME TOKEN");
    fails_with("# only a comment\n\n", "holds no token");
    EXPECT_THROW((void)ReadTokensFile("/nonexistent/tokens"), std::runtime_error);
}

TEST(TokensFileTest, ScopesAreParsed) {
    const std::string path = TempFile(
        "tokens", "a 0123456789abcdef0\nb 0123456789abcdef1 follow,query\nc 0123456789abcdef2 *\n");
    const std::vector<TokenEntry> tokens = ReadTokensFile(path);
    ASSERT_EQ(tokens.size(), 3u);
    const auto has = [](const TokenEntry& t, Scope s) {
        return (t.scopes & static_cast<uint8_t>(s)) != 0;
    };
    EXPECT_TRUE(has(tokens[0], Scope::kFollow) && has(tokens[0], Scope::kQuery));
    EXPECT_FALSE(has(tokens[0], Scope::kAdmin));
    EXPECT_TRUE(has(tokens[1], Scope::kInfo) && !has(tokens[1], Scope::kAdmin));
    EXPECT_TRUE(has(tokens[2], Scope::kAdmin));
    std::filesystem::remove(path);
}

TEST(SecurityConfigTest, PlaintextBeyondLoopbackNeedsInsecure) {
    ServerConfig config;
    config.listen_address = "0.0.0.0:50051";
    std::vector<std::string> problems = Validate(config);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_NE(problems[0].find("reaches beyond this machine in plaintext"), std::string::npos);
    config.insecure = true;
    EXPECT_TRUE(Validate(config).empty());
    config.insecure = false;
    config.tls.cert_file = "server.crt";
    config.tls.key_file = "server.key";
    EXPECT_TRUE(Validate(config).empty());
    config.tls.key_file.clear();
    EXPECT_FALSE(Validate(config).empty());  // both or neither
}

TEST(SecurityConfigTest, LoopbackAddressesAreRecognised) {
    for (const char* loopback :
         {"127.0.0.1:50051", "127.1.2.3:1", "localhost:50051", "[::1]:50051", "unix:/tmp/s"}) {
        EXPECT_TRUE(IsLoopbackAddress(loopback)) << loopback;
    }
    for (const char* remote :
         {"0.0.0.0:50051", "[::]:50051", "10.0.0.1:50051", "myhost:50051", ":50051"}) {
        EXPECT_FALSE(IsLoopbackAddress(remote)) << remote;
    }
}

TEST(SecurityConfigTest, BadTlsFilesAreNamedAtStart) {
    const auto fails_with = [](ServerConfig config, const std::string& expected) {
        try {
            (void)Start(std::move(config));
            ADD_FAILURE() << "started with " << expected;
        } catch (const std::runtime_error& e) {
            EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
        }
    };
    ServerConfig missing = TlsConfig(false);
    missing.tls.cert_file = "/nonexistent/server.crt";
    fails_with(missing, "/nonexistent/server.crt: cannot read the TLS certificate");
    ServerConfig not_pem = TlsConfig(false);
    not_pem.tls.cert_file = TempFile("cert", "not a certificate\n");
    fails_with(not_pem, "not a PEM certificate");
    ServerConfig mismatch = TlsConfig(false);
    mismatch.tls.key_file = Cert("client.key");
    fails_with(mismatch, "the private key does not match the certificate");
    ServerConfig bad_ca = TlsConfig(true);
    bad_ca.tls.client_ca_file = TempFile("ca", "junk\n");
    fails_with(bad_ca, "not a PEM certificate");
}

TEST(SecurityConfigTest, TheClientRefusesToSendATokenInPlaintextBeyondLoopback) {
    client::ChannelOptions options;
    options.security.token = "0123456789abcdef0";
    EXPECT_THROW((void)client::MakeChannel("10.1.2.3:50051", options), client::ClientError);
    EXPECT_NO_THROW((void)client::MakeChannel("127.0.0.1:50051", options));
    options.security.insecure = true;
    EXPECT_NO_THROW((void)client::MakeChannel("10.1.2.3:50051", options));
}

}  // namespace
}  // namespace terrain::server
