// The OpenTopoData-compatible elevation API as plain functions of the request (no HTTP state), so
// the HTTP endpoint, the tests and the fuzz target share them. docs/http-api.md has the contract
// and what differs from OpenTopoData.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "catalogue.h"
#include "server_config.h"
#include "terrain/types.h"

namespace terrain::server {

// An endpoint's parameters as the client gave them (the query string or the POST body).
struct ElevationRequest {
    std::string datasets;       // the path's part after /v1/: "srtm90m" or "srtm30m,srtm90m"
    std::string locations;      // "lat,lng|lat,lng|..." or "enc:" and a Google polyline
    std::string interpolation;  // "" (the triangle surface), triangle, nearest, bilinear, cubic
    std::optional<std::string>
        nodata_value;  // what no data answers: null (default), nan, an integer
};

// What the endpoint sends back: an HTTP status and an OpenTopoData-style JSON body.
struct ElevationAnswer {
    int http_status = 200;
    std::string body;
    size_t points = 0;  // locations answered (0 on an error)
};

// The most locations one request may hold (OpenTopoData's default is 100).
inline constexpr size_t kDefaultMaxLocations = 100;

// Lat/lng pairs (as x = longitude, y = latitude) from "lat,lng|..." or "enc:POLYLINE", or the
// error message OpenTopoData would give.
struct ParsedLocations {
    std::vector<Vec2> points;
    std::string error;
};
[[nodiscard]] ParsedLocations ParseLocations(std::string_view text, size_t max_locations);

[[nodiscard]] ElevationAnswer AnswerElevation(const Catalogue& catalogue,
                                              const ServerConfig& config,
                                              const ElevationRequest& request);

// {"status": "INVALID_REQUEST", "error": message} with `http_status`.
[[nodiscard]] ElevationAnswer ElevationError(int http_status, const std::string& message,
                                             const char* status = "INVALID_REQUEST");

}  // namespace terrain::server
