#include "commands.h"

#include <algorithm>
#include <cstdio>
#include <span>

#include "input.h"
#include "output.h"

namespace tf_client {
namespace {

namespace v1 = terrain::v1;

std::string Triangle(const v1::TriangleRef& ref, bool has) {
    return has ? std::to_string(ref.triangle()) : "-";
}

}  // namespace

int Info(const Global& global) {
    const terrain::client::TerrainClient client(global.Channel());
    const v1::GetTerrainInfoResponse info = client.Info(global.Call());
    char pack_id[32];
    std::snprintf(pack_id, sizeof pack_id, "%016llx",
                  static_cast<unsigned long long>(info.pack_id()));
    if (global.json) {
        JsonObject o;
        o.Add("pack_id", std::string_view(pack_id))
            .Add("pack_format_version", info.pack_format_version())
            .Add("source_name", info.source_name())
            .Add("crs_name", info.crs_name())
            .Add("epsg", info.epsg())
            .Add("geographic", info.geographic())
            .Add("horizontal_unit", info.horizontal_unit())
            .Add("vertical_unit", info.vertical_unit())
            .Add("vertical_datum", info.vertical_datum())
            .Add("min_x", info.min_x())
            .Add("min_y", info.min_y())
            .Add("max_x", info.max_x())
            .Add("max_y", info.max_y())
            .Add("vertex_count", info.vertex_count())
            .Add("triangle_count", info.triangle_count())
            .Add("surface_triangle_count", info.surface_triangle_count())
            .Add("shard_count", info.shard_count())
            .Add("mean_edge_length", info.mean_edge_length())
            .Add("has_blocked", info.has_blocked())
            .Add("layout", info.layout())
            .Add("locator", info.locator())
            .Add("max_batch_updates", info.max_batch_updates())
            .Add("max_entities_per_stream", info.max_entities_per_stream())
            .Add("max_message_bytes", info.max_message_bytes())
            .Add("idle_session_seconds", info.idle_session_seconds())
            .Add("max_path_samples", info.max_path_samples())
            .Add("session_bytes", info.session_bytes())
            .Add("max_body_contacts", info.max_body_contacts())
            .Add("max_body_extent", info.max_body_extent())
            .Add("dataset", info.dataset())
            .Add("catalogue_generation", info.catalogue_generation())
            .Add("terrain_version", info.terrain_version());
        std::printf("%s\n", o.Render().c_str());
        return kOk;
    }
    Table t({"field", "value"});
    std::string datasets;
    for (const v1::DatasetSummary& d : info.datasets()) {
        datasets +=
            (datasets.empty() ? "" : ", ") + d.name() + (d.is_default() ? " (default)" : "");
    }
    t.Add({"dataset", info.dataset().empty() ? "-" : info.dataset()});
    t.Add({"datasets", datasets.empty() ? "-" : datasets});
    t.Add({"pack_id", pack_id});
    t.Add({"pack_format_version", std::to_string(info.pack_format_version())});
    t.Add({"source_name", info.source_name()});
    t.Add({"crs", info.crs_name().empty() ? "-" : info.crs_name()});
    t.Add({"epsg", std::to_string(info.epsg())});
    t.Add({"geographic", info.geographic() ? "yes" : "no"});
    t.Add({"vertical_datum", info.vertical_datum().empty() ? "-" : info.vertical_datum()});
    t.Add({"units", (info.horizontal_unit().empty() ? "-" : info.horizontal_unit()) + " / " +
                        (info.vertical_unit().empty() ? "-" : info.vertical_unit())});
    t.Add({"bounds", Number(info.min_x()) + " " + Number(info.min_y()) + " .. " +
                         Number(info.max_x()) + " " + Number(info.max_y())});
    t.Add({"vertices", std::to_string(info.vertex_count())});
    t.Add({"triangles", std::to_string(info.surface_triangle_count()) + " (ids " +
                            std::to_string(info.triangle_count()) + ", shards " +
                            std::to_string(info.shard_count()) + ")"});
    t.Add({"mean_edge_length", Fixed(info.mean_edge_length(), 3)});
    t.Add({"has_blocked", info.has_blocked() ? "yes" : "no"});
    t.Add({"layout", info.layout().empty() ? "-" : info.layout()});
    t.Add({"locator", info.locator()});
    t.Add({"max_batch_updates", std::to_string(info.max_batch_updates())});
    t.Add({"max_entities_per_stream", std::to_string(info.max_entities_per_stream())});
    t.Add({"max_message_bytes", std::to_string(info.max_message_bytes())});
    t.Add({"idle_session_seconds", std::to_string(info.idle_session_seconds())});
    t.Add({"max_path_samples", std::to_string(info.max_path_samples())});
    t.Add({"session_bytes", std::to_string(info.session_bytes())});
    t.Add({"max_body_contacts", std::to_string(info.max_body_contacts())});
    t.Add({"max_body_extent", Fixed(info.max_body_extent(), 1)});
    t.Add({"terrain_version", std::to_string(info.terrain_version())});
    t.Print(stdout);
    return kOk;
}

int Reload(const Global& global) {
    const terrain::client::TerrainClient client(global.Channel());
    const v1::ReloadResponse r = client.Reload(global.Call());
    auto names = [](const google::protobuf::RepeatedPtrField<std::string>& list) {
        std::string text;
        for (const std::string& name : list) text += (text.empty() ? "" : ",") + name;
        return text.empty() ? std::string("-") : text;
    };
    if (global.json) {
        JsonObject o;
        o.Add("generation", r.generation())
            .Add("added", names(r.added()))
            .Add("removed", names(r.removed()))
            .Add("replaced", names(r.replaced()))
            .Add("unchanged", names(r.unchanged()))
            .Add("seconds", r.seconds());
        std::printf("%s\n", o.Render().c_str());
        return kOk;
    }
    std::printf("generation %llu in %.2f s: added %s, removed %s, replaced %s, unchanged %s\n",
                static_cast<unsigned long long>(r.generation()), r.seconds(),
                names(r.added()).c_str(), names(r.removed()).c_str(), names(r.replaced()).c_str(),
                names(r.unchanged()).c_str());
    return kOk;
}

int Edit(const Global& global, const EditArgs& args) {
    v1::EditTerrainRequest request;
    const int operations = int(args.raise_given) + int(args.lower_given) + int(args.set_given) +
                           int(args.block) + int(args.unblock);
    if (operations != 1) {
        throw InputError("edit takes one of --raise, --lower, --set, --block and --unblock");
    }
    if (args.raise_given) request.set_operation(v1::EditTerrainRequest::RAISE);
    if (args.lower_given) request.set_operation(v1::EditTerrainRequest::LOWER);
    if (args.set_given) request.set_operation(v1::EditTerrainRequest::SET);
    if (args.block) request.set_operation(v1::EditTerrainRequest::BLOCK);
    if (args.unblock) request.set_operation(v1::EditTerrainRequest::UNBLOCK);
    request.set_amount(args.raise_given ? args.raise : args.lower_given ? args.lower : args.set);
    if (args.disk.empty() == args.polygon.empty()) {
        throw InputError("edit takes one region: --disk X Y RADIUS or --polygon X Y X Y ...");
    }
    if (!args.disk.empty()) {
        const std::vector<std::string> disk = Words(args.disk);
        if (disk.size() != 3) throw InputError("--disk takes X Y RADIUS");
        request.mutable_centre()->set_x(ParseNumber(disk[0], "--disk x"));
        request.mutable_centre()->set_y(ParseNumber(disk[1], "--disk y"));
        request.set_radius(ParseNumber(disk[2], "--disk radius"));
        request.set_falloff(args.falloff);
    } else {
        for (const terrain::client::Point p : ParsePairs(Words(args.polygon))) {
            v1::Point2& v = *request.add_polygon();
            v.set_x(p.x);
            v.set_y(p.y);
        }
    }
    if (!global.datasets.empty()) request.set_dataset(global.datasets.front());
    request.set_edit_id(args.id);
    const terrain::client::TerrainClient client(global.Channel());
    const v1::EditTerrainResponse r = client.EditTerrain(request, global.Call());
    if (global.json) {
        JsonObject o;
        o.Add("terrain_version", r.terrain_version())
            .Add("triangles", r.triangles())
            .Add("heights", r.heights())
            .Add("seconds", r.seconds())
            .Add("repeated_edit", r.repeated_edit());
        std::printf("%s\n", o.Render().c_str());
        return kOk;
    }
    if (r.repeated_edit()) {
        std::printf("terrain version %llu: edit %s was applied before\n",
                    static_cast<unsigned long long>(r.terrain_version()), args.id.c_str());
    } else {
        std::printf("terrain version %llu: %u triangles changed (%llu heights) in %.1f ms\n",
                    static_cast<unsigned long long>(r.terrain_version()), r.triangles(),
                    static_cast<unsigned long long>(r.heights()), r.seconds() * 1e3);
    }
    return kOk;
}

int Health(const Global& global, const std::string& service) {
    const terrain::client::TerrainClient client(global.Channel());
    const terrain::client::HealthStatus status = client.Health(service, global.Call());
    const char* name = terrain::client::ToString(status);
    if (global.json) {
        std::printf("%s\n",
                    JsonObject().Add("service", service).Add("status", name).Render().c_str());
    } else {
        std::printf("%s\n", name);
    }
    return status == terrain::client::HealthStatus::kServing ? kOk : kFailed;
}

int Query(const Global& global, const std::vector<std::string>& coordinates,
          const std::string& csv) {
    if (!coordinates.empty() && !csv.empty()) throw InputError("give X Y pairs or --csv, not both");
    const bool from_stdin = coordinates.size() == 1 && coordinates[0] == "-";
    const std::vector<terrain::client::Point> points = !csv.empty() ? ReadPoints(csv)
                                                       : from_stdin ? ReadPoints("-")
                                                                    : ParsePairs(coordinates);
    if (points.empty()) throw InputError("no points: give X Y pairs or --csv FILE");
    const terrain::client::TerrainClient client(global.Channel());
    // Batches within the server's limit.
    const size_t batch = std::max<uint32_t>(1, client.Info(global.Call()).max_batch_updates());
    const bool fallback = global.datasets.size() > 1;  // then each result names its dataset
    std::vector<std::string> columns{"x",        "y",         "status", "height",
                                     "triangle", "slope_deg", "tests"};
    if (fallback) columns.emplace_back("dataset");
    Table table(columns);
    for (size_t start = 0; start < points.size(); start += batch) {
        const std::span<const terrain::client::Point> chunk =
            std::span(points).subspan(start, std::min(batch, points.size() - start));
        const v1::QueryHeightsResponse response = client.QueryHeights(chunk, global.Call());
        for (int i = 0; i < response.results_size(); ++i) {
            const v1::HeightResult& r = response.results(i);
            const terrain::client::Point& p = chunk[static_cast<size_t>(i)];
            if (global.json) {
                JsonObject o;
                o.Add("x", p.x).Add("y", p.y).Add("status", StatusName(r.status()));
                o.Add("height", r.height());
                if (r.has_triangle()) o.Add("triangle", r.triangle().triangle());
                o.Add("slope_degrees", r.slope_degrees()).Add("tests", r.tests());
                if (fallback) o.Add("dataset", r.dataset());
                std::printf("%s\n", o.Render().c_str());
            } else {
                std::vector<std::string> row{Number(p.x),
                                             Number(p.y),
                                             StatusName(r.status()),
                                             Fixed(r.height(), 3),
                                             Triangle(r.triangle(), r.has_triangle()),
                                             Fixed(r.slope_degrees(), 2),
                                             std::to_string(r.tests())};
                if (fallback) row.push_back(r.dataset());
                table.Add(row);
            }
        }
    }
    if (!global.json) table.Print(stdout);
    return kOk;
}

int Sample(const Global& global, const std::vector<std::string>& coordinates, double spacing) {
    const std::vector<terrain::client::Point> polyline = ParsePairs(coordinates);
    if (polyline.empty()) throw InputError("no vertices: give X1 Y1 [X2 Y2 ...]");
    if (!(spacing > 0)) throw InputError("--spacing must be > 0");
    const terrain::client::TerrainClient client(global.Channel());
    const v1::SamplePathResponse response = client.SamplePath(polyline, spacing, global.Call());
    Table table({"distance", "x", "y", "status", "height", "triangle"});
    for (const v1::PathSample& s : response.samples()) {
        if (global.json) {
            JsonObject o;
            o.Add("distance", s.distance())
                .Add("x", s.position().x())
                .Add("y", s.position().y())
                .Add("status", StatusName(s.status()))
                .Add("height", s.height());
            if (s.has_triangle()) o.Add("triangle", s.triangle().triangle());
            std::printf("%s\n", o.Render().c_str());
        } else {
            table.Add({Fixed(s.distance(), 3), Fixed(s.position().x(), 3),
                       Fixed(s.position().y(), 3), StatusName(s.status()), Fixed(s.height(), 3),
                       Triangle(s.triangle(), s.has_triangle())});
        }
    }
    if (!global.json) {
        table.Print(stdout);
        std::printf("length %s, %d samples%s\n", Fixed(response.length(), 3).c_str(),
                    response.samples_size(),
                    response.blocked() ? ", stopped at a blocked triangle" : "");
    }
    return kOk;
}

}  // namespace tf_client
