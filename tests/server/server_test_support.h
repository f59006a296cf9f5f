// What the server tests share: small terrains, in-process servers on loopback ports, channels
// (plaintext or TLS, with a token), raw HTTP and socket helpers, and proto builders.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include "server.h"
#include "terrain/client/channel.h"
#include "terrain/v1/terrain.grpc.pb.h"

namespace terrain::server::testkit {

// A 20 x 20-cell grid of 10 m hills at the origin, served with `locator`.
[[nodiscard]] std::unique_ptr<ServedTerrain> MakeSmallTerrain(const std::string& locator = "nas");
[[nodiscard]] std::shared_ptr<const ServedTerrain> SmallTerrain(const std::string& locator = "nas");

// BuildServer(config) on 127.0.0.1:0 over SmallTerrain(locator).
[[nodiscard]] std::unique_ptr<RunningServer> Start(ServerConfig config,
                                                   const std::string& locator = "nas");

// A channel (its own connection) to 127.0.0.1:port with `security`.
[[nodiscard]] std::shared_ptr<grpc::Channel> ChannelTo(
    int port, const client::ChannelSecurity& security = {});
[[nodiscard]] std::unique_ptr<v1::TerrainService::Stub> StubFor(
    int port, const client::ChannelSecurity& security = {});

[[nodiscard]] v1::EntityUpdate Update(uint64_t id, uint64_t sequence, double x, double y);

// The whole HTTP response to GET `path` on 127.0.0.1:port ("" when it cannot connect).
[[nodiscard]] std::string HttpGet(int port, const std::string& path);
// The whole HTTP response to the raw `request` (it should ask Connection: close).
[[nodiscard]] std::string HttpExchange(int port, const std::string& request);
// The value of the sample `series` (name with its labels) in a scrape; NaN when absent.
[[nodiscard]] double Sample(const std::string& scrape, const std::string& series);
// Scrapes until `done` holds for the scrape, at most `limit`; returns the last scrape.
[[nodiscard]] std::string ScrapeUntil(int port, const std::function<bool(const std::string&)>& done,
                                      std::chrono::milliseconds limit = std::chrono::seconds(2));

// Waits until `done` holds, at most `limit`; returns whether it did.
[[nodiscard]] bool Eventually(const std::function<bool()>& done,
                              std::chrono::milliseconds limit = std::chrono::seconds(5));

// The folder of test certificates made by scripts/make-test-certs (once per process, in a
// temporary folder): ca.crt, server.{crt,key}, client.{crt,key}, stranger.{crt,key}.
[[nodiscard]] const std::string& TestCertificates();

// Writes `text` to a new temporary file; returns its path.
[[nodiscard]] std::string TempFile(const std::string& name, const std::string& text);

// A fresh folder in the temp dir, named by `prefix`, the running test (or `name`) and the
// process, removed with everything in it at the end.
struct TempFolder {
    std::string path;
    explicit TempFolder(const std::string& prefix, const std::string& name = "");
    ~TempFolder();
    TempFolder(const TempFolder&) = delete;
    TempFolder& operator=(const TempFolder&) = delete;
};

}  // namespace terrain::server::testkit
