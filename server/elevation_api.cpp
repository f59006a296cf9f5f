#include "elevation_api.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "handlers.h"
#include "terrain/frame.h"
#include "terrain/grid_surface.h"
#include "terrain/surface.h"
#include "terrain/text_safety.h"

namespace terrain::server {
namespace {

using nlohmann::json;

std::optional<double> ParseNumber(std::string_view text) {
    while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
    while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
    double value = 0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
        return std::nullopt;
    }
    return value;
}

// Google's encoded polyline (https://developers.google.com/maps/documentation/utilities/
// polylinealgorithm): no Debian library decodes it, and it is 20 lines.
bool DecodePolyline(std::string_view text, std::vector<Vec2>& points, size_t max_locations) {
    int64_t lat = 0, lng = 0;
    size_t i = 0;
    auto next = [&](int64_t& value) {
        int64_t result = 0;
        int shift = 0;
        while (true) {
            if (i >= text.size() || shift > 30) return false;
            const int64_t b = static_cast<int64_t>(static_cast<unsigned char>(text[i++])) - 63;
            if (b < 0 || b > 63) return false;
            result |= (b & 0x1f) << shift;
            shift += 5;
            if (b < 0x20) break;
        }
        value += (result & 1) != 0 ? ~(result >> 1) : (result >> 1);
        return true;
    };
    while (i < text.size()) {
        if (!next(lat) || !next(lng)) return false;
        points.push_back({static_cast<double>(lng) / 1e5, static_cast<double>(lat) / 1e5});
        if (points.size() > max_locations) return true;  // the caller reports the count
    }
    return true;
}

// Nearest corner of triangle t to the source position p.
double NearestCornerHeight(const ServedTerrain& served, TriangleId t, Vec2 p) {
    const Terrain& terrain = served.terrain;
    const Terrain::Corners corners = terrain.CornersOf(t);
    double best = std::numeric_limits<double>::infinity(), height = std::nan("");
    for (int i = 0; i < 3; ++i) {
        const Vec2 w = terrain.frame().ToWorld(corners.xy[i].x, corners.xy[i].y);
        const double d = std::hypot(w.x - p.x, w.y - p.y);
        if (d < best) {
            best = d;
            height = corners.z[i];  // a vertex's height, as HeightAt gives it there
        }
    }
    return height;
}

}  // namespace

ElevationAnswer ElevationError(int http_status, const std::string& message, const char* status) {
    json body{{"status", status}, {"error", message}};
    return {http_status, body.dump(), 0};
}

ParsedLocations ParseLocations(std::string_view text, size_t max_locations) {
    ParsedLocations out;
    if (text.empty()) {
        out.error =
            "No locations provided. Add locations in a query string: "
            "?locations=lat1,lon1|lat2,lon2.";
        return out;
    }
    if (text.starts_with("enc:")) {
        if (!DecodePolyline(text.substr(4), out.points, max_locations)) {
            out.error = "Unable to parse the encoded polyline.";
            return out;
        }
    } else {
        size_t start = 0;
        while (start <= text.size()) {
            const size_t bar = std::min(text.find('|', start), text.size());
            const std::string_view pair = text.substr(start, bar - start);
            const size_t comma = pair.find(',');
            const std::optional<double> lat =
                comma == std::string_view::npos ? std::nullopt : ParseNumber(pair.substr(0, comma));
            const std::optional<double> lng = comma == std::string_view::npos
                                                  ? std::nullopt
                                                  : ParseNumber(pair.substr(comma + 1));
            if (!lat || !lng) {
                out.error = "Unable to parse location '" +
                            EscapeForMessage(std::string(pair.substr(0, 100))) + "' in position " +
                            std::to_string(out.points.size() + 1) + ".";
                return out;
            }
            out.points.push_back({*lng, *lat});
            if (out.points.size() > max_locations) break;
            start = bar + 1;
        }
    }
    if (out.points.size() > max_locations) {
        out.error = "Too many locations provided (more than " + std::to_string(max_locations) +
                    "), the limit is " + std::to_string(max_locations) + ".";
        return out;
    }
    for (size_t i = 0; i < out.points.size(); ++i) {
        const Vec2 p = out.points[i];
        if (std::abs(p.y) > 90 || std::abs(p.x) > 180) {
            out.error = "Invalid location in position " + std::to_string(i + 1) +
                        ": latitude must be in [-90, 90] and longitude in [-180, 180].";
            return out;
        }
    }
    return out;
}

ElevationAnswer AnswerElevation(const Catalogue& catalogue, const ServerConfig& config,
                                const ElevationRequest& request) {
    const std::string& mode = request.interpolation;
    const bool nearest = mode == "nearest";
    const bool bilinear = mode == "bilinear";
    if (mode == "cubic") {
        return ElevationError(400,
                              "interpolation 'cubic' is not served: use 'triangle' (the default "
                              "here), 'nearest', or 'bilinear' on a grid-layout pack.");
    }
    if (!mode.empty() && mode != "triangle" && !nearest && !bilinear) {
        return ElevationError(400, "Invalid interpolation '" +
                                       EscapeForMessage(mode.substr(0, 40)) +
                                       "': use triangle (the default), nearest, bilinear or "
                                       "cubic.");
    }
    json nodata = nullptr;
    if (request.nodata_value && *request.nodata_value != "null") {
        if (*request.nodata_value == "nan") {
            nodata = nullptr;  // JSON has no NaN (OpenTopoData writes a bare NaN token): null
        } else if (const std::optional<double> v = ParseNumber(*request.nodata_value);
                   v && *v == std::floor(*v) && std::abs(*v) < 1e15) {
            nodata = static_cast<int64_t>(*v);
        } else {
            return ElevationError(400, "Invalid nodata_value: use null, nan or an integer.");
        }
    }
    const ParsedLocations parsed = ParseLocations(
        request.locations, std::min<size_t>(config.http.max_locations, config.max_batch_updates));
    if (!parsed.error.empty()) return ElevationError(400, parsed.error);

    v1::QueryHeightsRequest query;
    query.mutable_frame()->set_crs("EPSG:4326");
    std::vector<std::string> names;
    size_t start = 0;
    while (start <= request.datasets.size()) {
        const size_t comma = std::min(request.datasets.find(',', start), request.datasets.size());
        names.push_back(request.datasets.substr(start, comma - start));
        start = comma + 1;
    }
    for (const std::string& name : names) {
        if (!catalogue.Find(name) || name.empty()) {
            return ElevationError(400, "Dataset '" + EscapeForMessage(name.substr(0, 64)) +
                                           "' is not served (datasets: " + catalogue.Names() +
                                           ").");
        }
        // Bilinear samples the raster's grid, which only a grid-layout pack keeps.
        if (bilinear && !catalogue.Find(name)->terrain.grid_only()) {
            return ElevationError(400,
                                  "interpolation 'bilinear' needs the raster grid, and "
                                  "dataset '" +
                                      EscapeForMessage(name.substr(0, 64)) +
                                      "' keeps the triangle mesh: rebuild its pack with "
                                      "tf-pack build --layout grid, or use 'triangle' or "
                                      "'nearest'.");
        }
        query.add_datasets(name);
    }
    for (const Vec2 p : parsed.points) {
        v1::Point2& q = *query.add_points();
        q.set_x(p.x);
        q.set_y(p.y);
    }
    v1::QueryHeightsResponse answer;
    if (grpc::Status status = AnswerQueryHeights(catalogue, config, query, answer); !status.ok()) {
        return ElevationError(400, status.error_message());
    }
    json results = json::array();
    for (int i = 0; i < answer.results_size(); ++i) {
        const v1::HeightResult& r = answer.results(i);
        const std::string& dataset = r.dataset().empty() ? names.front() : r.dataset();
        const Vec2 p = parsed.points[static_cast<size_t>(i)];
        json elevation = nodata;
        if (!std::isnan(r.height())) {
            double height = r.height();
            if ((nearest || bilinear) && r.has_triangle()) {  // a lone sample is its own
                const std::shared_ptr<const ServedTerrain> served = catalogue.Find(dataset);
                Vec2 source = p;
                geo::TransformFor(served->source_crs, geo::FrameSpec::Crs("EPSG:4326"))
                    .ToSource({&source, 1});
                if (nearest) {
                    height = NearestCornerHeight(*served, r.triangle().triangle(), source);
                } else if (const std::optional<double> b = served->terrain.grid->Bilinear(
                               served->terrain.frame().Snap(source))) {
                    height = *b;  // beside a void the triangle's height stands (GDAL: nodata)
                }
            }
            elevation = height;
        }
        results.push_back({{"dataset", dataset},
                           {"elevation", elevation},
                           {"location", {{"lat", p.y}, {"lng", p.x}}}});
    }
    json body{{"results", std::move(results)}, {"status", "OK"}};
    return {200, body.dump(), parsed.points.size()};
}

}  // namespace terrain::server
