#include "server_test_support.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <thread>

#include "test_meshes.h"

namespace terrain::server::testkit {

std::unique_ptr<ServedTerrain> MakeSmallTerrain(const std::string& locator) {
    const MeshInput input =
        terrain::testing::GridInput(20, 20, 10.0, 0.0, 0.0, terrain::testing::Hills, 3);
    return MakeServedTerrain(Terrain::Make(terrain::testing::MustBuild(input)), locator);
}

std::shared_ptr<const ServedTerrain> SmallTerrain(const std::string& locator) {
    return MakeSmallTerrain(locator);
}

std::unique_ptr<RunningServer> Start(ServerConfig config, const std::string& locator) {
    config.listen_address = "127.0.0.1:0";
    return BuildServer(config, SmallTerrain(locator));
}

std::shared_ptr<grpc::Channel> ChannelTo(int port, const client::ChannelSecurity& security) {
    client::ChannelOptions options;
    options.own_connection = true;
    options.security = security;
    return client::MakeChannel("127.0.0.1:" + std::to_string(port), options);
}

std::unique_ptr<v1::TerrainService::Stub> StubFor(int port,
                                                  const client::ChannelSecurity& security) {
    return v1::TerrainService::NewStub(ChannelTo(port, security));
}

v1::EntityUpdate Update(uint64_t id, uint64_t sequence, double x, double y) {
    v1::EntityUpdate u;
    u.set_entity_id(id);
    u.set_sequence(sequence);
    u.set_x(x);
    u.set_y(y);
    return u;
}

std::string HttpGet(int port, const std::string& path) {
    return HttpExchange(
        port, "GET " + path + " HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n");
}

std::string HttpExchange(int port, const std::string& request) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0) return "";
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    std::string response;
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0) {
        if (::send(fd, request.data(), request.size(), MSG_NOSIGNAL) ==
            static_cast<ssize_t>(request.size())) {
            char buffer[4096];
            ssize_t n = 0;
            while ((n = ::recv(fd, buffer, sizeof buffer, 0)) > 0) {
                response.append(buffer, static_cast<size_t>(n));
            }
        }
    }
    ::close(fd);
    return response;
}

double Sample(const std::string& scrape, const std::string& series) {
    const std::string key = "\n" + series + " ";
    const size_t at = scrape.find(key);
    if (at == std::string::npos) return std::numeric_limits<double>::quiet_NaN();
    return std::stod(scrape.substr(at + key.size()));
}

std::string ScrapeUntil(int port, const std::function<bool(const std::string&)>& done,
                        std::chrono::milliseconds limit) {
    std::string scrape;
    const auto until = std::chrono::steady_clock::now() + limit;
    do {
        scrape = HttpGet(port, "/metrics");
        if (done(scrape)) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    } while (std::chrono::steady_clock::now() < until);
    return scrape;
}

bool Eventually(const std::function<bool()>& done, std::chrono::milliseconds limit) {
    const auto until = std::chrono::steady_clock::now() + limit;
    while (!done()) {
        if (std::chrono::steady_clock::now() >= until) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return true;
}

const std::string& TestCertificates() {
    static const std::string dir = [] {
        std::string folder = (std::filesystem::temp_directory_path() /
                              ("terrain-test-certs-" + std::to_string(::getpid())))
                                 .string();
        const std::string command =
            std::string(TERRAIN_SOURCE_DIR) + "/scripts/make-test-certs " + folder + " >/dev/null";
        if (std::system(command.c_str()) != 0) {
            throw std::runtime_error("scripts/make-test-certs failed (is openssl installed?)");
        }
        return folder;
    }();
    return dir;
}

TempFolder::TempFolder(const std::string& prefix, const std::string& name) {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::string test =
        !name.empty() ? name
                      : std::string(info->test_suite_name()) + "_" + std::string(info->name());
    path = (std::filesystem::temp_directory_path() /
            (prefix + "_" + test + "_" + std::to_string(::getpid())))
               .string();
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
}

TempFolder::~TempFolder() {
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
}

std::string TempFile(const std::string& name, const std::string& text) {
    const std::string path =
        (std::filesystem::temp_directory_path() /
         (name + "-" + std::to_string(::getpid()) + "-" + std::to_string(std::rand())))
            .string();
    std::ofstream(path) << text;
    return path;
}

}  // namespace terrain::server::testkit
