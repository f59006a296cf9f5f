// The OpenTopoData-compatible HTTP API: locations in both of OpenTopoData's forms, answers
// against GDAL's values on two real DEM packs (a projected and a geographic one) with dataset
// fallback, null where there is no ground, the interpolation modes served and refused, and the
// endpoint itself over HTTP: tokens, POST bodies (JSON and form), its limits, /health.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <ogr_spatialref.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "catalogue.h"
#include "elevation_api.h"
#include "gdal_grid.h"
#include "server.h"
#include "server_test_support.h"
#include "terrain/pack.h"
#include "terrain/prepare.h"

namespace terrain::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST(ParseLocationsTest, PairsAndGooglePolylines) {
    ParsedLocations parsed = ParseLocations("44.1,-72.9| -33.5 , 151.25", 100);
    ASSERT_TRUE(parsed.error.empty()) << parsed.error;
    ASSERT_EQ(parsed.points.size(), 2u);
    EXPECT_EQ(parsed.points[0].x, -72.9);  // x is the longitude
    EXPECT_EQ(parsed.points[0].y, 44.1);
    EXPECT_EQ(parsed.points[1].x, 151.25);
    // Google's own example: (38.5, -120.2), (40.7, -120.95), (43.252, -126.453).
    parsed = ParseLocations("enc:_p~iF~ps|U_ulLnnqC_mqNvxq`@", 100);
    ASSERT_TRUE(parsed.error.empty()) << parsed.error;
    ASSERT_EQ(parsed.points.size(), 3u);
    EXPECT_EQ(parsed.points[2].y, 43.252);
    EXPECT_EQ(parsed.points[2].x, -126.453);

    EXPECT_NE(ParseLocations("", 100).error.find("No locations"), std::string::npos);
    EXPECT_NE(ParseLocations("1,2|x,3", 100).error.find("'x,3' in position 2"), std::string::npos);
    EXPECT_NE(ParseLocations("1,2|3", 100).error.find("position 2"), std::string::npos);
    EXPECT_NE(ParseLocations("1,2|3,4|5,6", 2).error.find("the limit is 2"), std::string::npos);
    EXPECT_NE(ParseLocations("91,0", 100).error.find("latitude"), std::string::npos);
    EXPECT_NE(ParseLocations("0,nan", 100).error.find("position 1"), std::string::npos);
    EXPECT_NE(ParseLocations("enc:\x01", 100).error.find("polyline"), std::string::npos);
}

class ElevationTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        folder_ = (fs::temp_directory_path() / ("http_api_" + std::to_string(getpid()))).string();
        for (const auto& [name, dem] : {std::pair{"vermont", "dem/whiteboxR_DEM.tif"},
                                        std::pair{"texas", "dem/pysheds_dem.tif"}}) {
            PrepareOptions options;
            options.input = testing::SharedTerrain(dem);
            // Both layouts: texas's pack keeps the grid (and so answers bilinear too).
            options.layout = std::string(name) == "texas" ? PackLayout::kGrid : PackLayout::kMesh;
            PreparedTerrain prepared = PrepareTerrain(options);
            (void)WritePack(folder_ + "/" + name, prepared.terrain, prepared.metadata);
        }
        config_ = new ServerConfig;
        config_->catalogue_dir = folder_;
        catalogue_ = new std::shared_ptr<const Catalogue>(LoadCatalogue(*config_));
    }
    static void TearDownTestSuite() {
        delete catalogue_;
        delete config_;
        fs::remove_all(folder_);
    }
    static json Ask(const ElevationRequest& request, int expected_status = 200) {
        const ElevationAnswer answer = AnswerElevation(**catalogue_, *config_, request);
        EXPECT_EQ(answer.http_status, expected_status) << answer.body;
        return json::parse(answer.body);
    }
    static std::string folder_;
    static ServerConfig* config_;
    static std::shared_ptr<const Catalogue>* catalogue_;
};
std::string ElevationTest::folder_;
ServerConfig* ElevationTest::config_ = nullptr;
std::shared_ptr<const Catalogue>* ElevationTest::catalogue_ = nullptr;

TEST_F(ElevationTest, SamplesAnswerGdalsValuesAcrossAFallbackOfTwoDatasets) {
    const HeightGrid vermont =
        testing::ReadWithGdal(testing::SharedTerrain("dem/whiteboxR_DEM.tif"));
    const HeightGrid texas = testing::ReadWithGdal(testing::SharedTerrain("dem/pysheds_dem.tif"));
    const testing::GdalTransform to_lonlat("EPSG:26918", "EPSG:4326");
    std::string locations;
    std::vector<double> expected;
    for (uint32_t i = 0; i < 20; ++i) {
        const Vec2 v = to_lonlat(
            {vermont.x0 + (5 + 7 * i) * vermont.dx, vermont.y0 + (9 + 5 * i) * vermont.dy});
        const double x = v.x, y = v.y;
        char pair[80];
        std::snprintf(pair, sizeof pair, "%.12f,%.12f|", y, x);
        locations += pair;
        expected.push_back(vermont.at(5 + 7 * i, 9 + 5 * i));
        const double tx = texas.x0 + (3 + 11 * i) * texas.dx,
                     ty = texas.y0 + (4 + 13 * i) * texas.dy;
        std::snprintf(pair, sizeof pair, "%.12f,%.12f|", ty, tx);
        locations += pair;
        expected.push_back(texas.at(3 + 11 * i, 4 + 13 * i));
    }
    locations += "0,-30";  // the Atlantic: neither
    const json answer = Ask({"texas,vermont", locations, "", std::nullopt});
    ASSERT_EQ(answer["status"], "OK");
    const json& results = answer["results"];
    ASSERT_EQ(results.size(), expected.size() + 1);
    for (size_t i = 0; i < expected.size(); ++i) {
        EXPECT_EQ(results[i]["dataset"], i % 2 == 0 ? "vermont" : "texas") << i;
        EXPECT_NEAR(results[i]["elevation"].get<double>(), expected[i], 1e-4) << i;
    }
    EXPECT_TRUE(results.back()["elevation"].is_null());
    EXPECT_EQ(results.back()["dataset"], "texas");  // the first dataset's answer
    EXPECT_EQ(results.back()["location"]["lat"], 0.0);
    EXPECT_EQ(results.back()["location"]["lng"], -30.0);

    // nodata_value: an integer stands in for null; nearest answers the sample at a sample.
    const json filled = Ask({"texas", "0,-30", "", "-9999"});
    EXPECT_EQ(filled["results"][0]["elevation"], -9999);
    char pair[80];
    std::snprintf(pair, sizeof pair, "%.12f,%.12f", texas.y0 + 40.2 * texas.dy,
                  texas.x0 + 30.1 * texas.dx);  // nearest to sample (30, 40)
    const json nearest = Ask({"texas", pair, "nearest", std::nullopt});
    EXPECT_EQ(nearest["results"][0]["elevation"].get<double>(), texas.at(30, 40));
    // bilinear on the grid-layout pack: the four samples around the point, weighted as GDAL
    // weighs them (the point snaps to the lattice: within a millionth of a metre).
    const json interpolated = Ask({"texas", pair, "bilinear", std::nullopt});
    const double weighted = 0.8 * (0.9 * texas.at(30, 40) + 0.1 * texas.at(31, 40)) +
                            0.2 * (0.9 * texas.at(30, 41) + 0.1 * texas.at(31, 41));
    EXPECT_NEAR(interpolated["results"][0]["elevation"].get<double>(), weighted, 1e-4);
    const json triangle = Ask({"texas", pair, "", std::nullopt});
    EXPECT_NE(triangle["results"][0]["elevation"].get<double>(),
              interpolated["results"][0]["elevation"].get<double>());
}

TEST_F(ElevationTest, ModesAndDatasetsItCannotServeAreClearErrors) {
    // bilinear needs a grid-layout pack; vermont's keeps the mesh.
    json answer = Ask({"vermont", "44.1,-72.9", "bilinear", std::nullopt}, 400);
    EXPECT_EQ(answer["status"], "INVALID_REQUEST");
    EXPECT_NE(answer["error"].get<std::string>().find("'vermont' keeps the triangle mesh"),
              std::string::npos);
    answer = Ask({"texas", "32.8,-97.4", "cubic", std::nullopt}, 400);
    EXPECT_NE(answer["error"].get<std::string>().find("'cubic' is not served"), std::string::npos);
    answer = Ask({"texas", "32.8,-97.4", "spline", std::nullopt}, 400);
    EXPECT_NE(answer["error"].get<std::string>().find("Invalid interpolation"), std::string::npos);
    answer = Ask({"texas,mars", "32.8,-97.4", "", std::nullopt}, 400);
    EXPECT_NE(answer["error"].get<std::string>().find("Dataset 'mars' is not served"),
              std::string::npos);
    answer = Ask({"texas", "32.8,-97.4", "", "maybe"}, 400);
    EXPECT_NE(answer["error"].get<std::string>().find("nodata_value"), std::string::npos);
    std::string many;
    for (int i = 0; i <= 100; ++i) many += "32.8,-97.4|";
    many.pop_back();
    answer = Ask({"texas", many, "", std::nullopt}, 400);
    EXPECT_NE(answer["error"].get<std::string>().find("the limit is 100"), std::string::npos);
}

std::string Body(const std::string& response) {
    const size_t at = response.find("\r\n\r\n");
    return at == std::string::npos ? "" : response.substr(at + 4);
}

TEST(HttpApiTest, TheEndpointTakesTokensBodiesAndKeepsItsLimits) {
    const std::string tokens = testkit::TempFile(
        "tokens", "maps 0123456789abcdef0123 query\nfollower fedcba9876543210fedc follow\n");
    ServerConfig config;
    config.tokens_file = tokens;
    config.http.listen = "127.0.0.1:0";
    config.http.max_body_bytes = 4096;
    std::unique_ptr<RunningServer> running = testkit::Start(config);
    ASSERT_GT(running->http_port, 0);
    const int port = running->http_port;
    const std::string path = "/v1/default?locations=2,2|500,1";  // the small terrain's metres

    EXPECT_NE(testkit::HttpGet(port, "/health").find("{\"status\": \"OK\"}"), std::string::npos);
    const std::string anonymous = testkit::HttpGet(port, path);
    EXPECT_TRUE(anonymous.starts_with("HTTP/1.1 401")) << anonymous;
    auto get = [&](const std::string& token, const std::string& target) {
        return testkit::HttpExchange(port, "GET " + target +
                                               " HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " +
                                               token + "\r\nConnection: close\r\n\r\n");
    };
    EXPECT_TRUE(get("fedcba9876543210fedc", path).starts_with("HTTP/1.1 403"));
    // Latitude 500 is refused; the small terrain is in metres, with no CRS, so a real location
    // gets a clear 400 naming why.
    const std::string refused = get("0123456789abcdef0123", path);
    EXPECT_TRUE(refused.starts_with("HTTP/1.1 400")) << refused;
    const std::string no_crs = get("0123456789abcdef0123", "/v1/default?locations=1,2");
    EXPECT_TRUE(no_crs.starts_with("HTTP/1.1 400")) << no_crs;
    EXPECT_NE(Body(no_crs).find("CRS is unknown"), std::string::npos) << no_crs;

    auto post = [&](const std::string& type, const std::string& body) {
        return testkit::HttpExchange(
            port,
            "POST /v1/default HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer "
            "0123456789abcdef0123\r\nContent-Type: " +
                type + "\r\nContent-Length: " + std::to_string(body.size()) +
                "\r\nConnection: close\r\n\r\n" + body);
    };
    const std::string json_post = post("application/json", R"({"locations": "1,2|3"})");
    EXPECT_TRUE(json_post.starts_with("HTTP/1.1 400")) << json_post;
    EXPECT_NE(Body(json_post).find("position 2"), std::string::npos) << json_post;
    EXPECT_TRUE(post("application/json", "[1, 2]").starts_with("HTTP/1.1 400"));
    const std::string form = post("application/x-www-form-urlencoded", "locations=1%2C2%7C3");
    EXPECT_NE(Body(form).find("position 2"), std::string::npos) << form;
    const std::string big = post("application/json", std::string(5000, ' '));
    EXPECT_TRUE(big.starts_with("HTTP/1.1 413")) << big;
    const std::string put = testkit::HttpExchange(
        port,
        "PUT /v1/default HTTP/1.1\r\nHost: x\r\nContent-Length: 0\r\nConnection: "
        "close\r\n\r\n");
    EXPECT_TRUE(put.starts_with("HTTP/1.1 405")) << put;
    EXPECT_NE(put.find("Allow: GET, POST"), std::string::npos) << put;
    const std::string elsewhere = get("0123456789abcdef0123", "/v2/default");
    EXPECT_TRUE(elsewhere.starts_with("HTTP/1.1 404")) << elsewhere;
    EXPECT_NE(Body(elsewhere).find("GET or POST /v1/<dataset>"), std::string::npos) << elsewhere;
}

size_t OpenDescriptors() {
    size_t count = 0;
    for (const auto& entry : fs::directory_iterator("/proc/self/fd")) {
        (void)entry;
        ++count;
    }
    return count;
}

int ConnectTo(int port) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address), 0);
    return fd;
}

TEST(HttpApiTest, IdleConnectionsAreBoundedAndClosedAfterTheTimeout) {
    ServerConfig config;
    config.http.listen = "127.0.0.1:0";
    config.http.threads = 4;
    config.http.request_timeout_ms = 1000;
    std::unique_ptr<RunningServer> running = testkit::Start(config);
    const size_t before = OpenDescriptors();
    // 60 clients connect and send nothing: the server holds at most its workers, its queue of
    // 16 and the one its listener serves; the rest wait in the kernel's backlog.
    std::vector<int> clients;
    for (int i = 0; i < 60; ++i) clients.push_back(ConnectTo(running->http_port));
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const size_t held = OpenDescriptors() - before - clients.size();
    EXPECT_LE(held, 4u + 16u + 1u);
    // Each is closed once the read timeout passes without a request.
    char byte = 0;
    timeval wait{3, 0};
    ::setsockopt(clients.front(), SOL_SOCKET, SO_RCVTIMEO, &wait, sizeof wait);
    EXPECT_EQ(::recv(clients.front(), &byte, 1, 0), 0);  // closed by the server
    for (const int fd : clients) ::close(fd);
    // And the API still answers.
    EXPECT_TRUE(testkit::Eventually(
        [&] { return testkit::HttpGet(running->http_port, "/health").starts_with("HTTP/1.1 200"); },
        std::chrono::seconds(30)));
    std::printf("60 idle connections: the server held %zu descriptors for them\n", held);
}

TEST(HttpApiTest, AServerWithTlsServesTheApiOverTlsOnly) {
    ServerConfig config;
    const std::string& certs = testkit::TestCertificates();
    config.tls.cert_file = certs + "/server.crt";
    config.tls.key_file = certs + "/server.key";
    config.http.listen = "127.0.0.1:0";
    std::unique_ptr<RunningServer> running = testkit::Start(config);
    ASSERT_GT(running->http_port, 0);
    // Plain HTTP to the TLS port gets no HTTP answer (tests/python/test_security.py asks it over
    // TLS, with a client certificate and a token).
    EXPECT_FALSE(testkit::HttpGet(running->http_port, "/health").starts_with("HTTP/1.1 200"));
}

}  // namespace
}  // namespace terrain::server
