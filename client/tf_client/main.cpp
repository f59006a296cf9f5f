// tf-client: the terrain-height service from the command line (info, health, query, follow,
// sample). Exit codes: 0 ok, 1 the server or the network failed (or health is not SERVING), 2 bad
// arguments or input.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "commands.h"
#include "input.h"
#include "terrain/client/client_error.h"
#include "terrain/tools/connection_options.h"

int main(int argc, char** argv) {
    using namespace tf_client;
    Global global;
    CLI::App app{"tf-client: the terrain-height service from the command line"};
    app.require_subcommand(1);
    app.fallthrough();  // global options also after the subcommand
    app.add_option("--server", global.server, "The server, host:port")
        ->envname("TERRAIN_SERVER")
        ->capture_default_str();
    app.add_flag("--json", global.json, "JSON lines: one object per result");
    app.add_option("--timeout", global.timeout_seconds, "Deadline of each call, seconds")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    terrain::tools::ConnectionFlags connection;
    terrain::tools::AddConnectionOptions(app, connection);
    std::string frame_crs;
    std::vector<double> local;
    constexpr const char* kWhere = "Frame and dataset";
    app.add_option("--frame", frame_crs,
                   "The CRS of positions in and out: EPSG:4326 (x longitude, y latitude), any "
                   "EPSG code, a PROJ string or WKT (default: the terrain's own)")
        ->group(kWhere);
    app.add_option("--local", local,
                   "A local east-north-up frame in metres about LON,LAT,HEIGHT (WGS 84)")
        ->delimiter(',')
        ->expected(3)
        ->excludes("--frame")
        ->group(kWhere);
    app.add_option("--dataset", global.datasets,
                   "The dataset to ask (repeat for query: each point from the first with ground)")
        ->envname("TERRAIN_DATASET")
        ->group(kWhere);

    app.add_subcommand("info", "The served terrain: bounds, CRS, counts, pack id, limits");
    app.add_subcommand("reload",
                       "TerrainAdmin.Reload: the server rereads its datasets (an admin token)");

    std::string service;
    CLI::App* health = app.add_subcommand(
        "health", "grpc.health.v1 Check; exits 0 only when SERVING (a container HEALTHCHECK)");
    health->add_option("--service", service, "Service to ask about (\"\": the whole server)");

    std::vector<std::string> coordinates;
    std::string csv;
    CLI::App* query =
        app.add_subcommand("query", "Heights at points: X Y [X Y ...], --csv FILE or - (stdin)");
    query->add_option("coordinates", coordinates,
                      "X Y pairs (--frame's, else the source CRS); - reads stdin");
    query->add_option("--csv", csv, "Points from a file of \"x,y\" or \"x y\" lines (-: stdin)");

    double spacing = 0;
    CLI::App* sample =
        app.add_subcommand("sample", "A height profile along a polyline: X1 Y1 X2 Y2 ...");
    sample->add_option("coordinates", coordinates, "The polyline's vertices, X Y pairs")
        ->required();
    sample
        ->add_option("--spacing", spacing,
                     "Distance between samples: metres in a geographic frame, else plan units")
        ->required();

    EditArgs edit_args;
    CLI::App* edit = app.add_subcommand(
        "edit", "TerrainAdmin.EditTerrain: change the ground of a dataset (an admin token)");
    edit->add_option("--raise", edit_args.raise, "Raise heights by this much")
        ->each([&](const std::string&) { edit_args.raise_given = true; });
    edit->add_option("--lower", edit_args.lower, "Lower heights by this much")
        ->each([&](const std::string&) { edit_args.lower_given = true; });
    edit->add_option("--set", edit_args.set, "Set heights to this")->each([&](const std::string&) {
        edit_args.set_given = true;
    });
    edit->add_flag("--block", edit_args.block, "Block the triangles of the region");
    edit->add_flag("--unblock", edit_args.unblock, "Unblock the triangles of the region");
    edit->add_option("--disk", edit_args.disk, "The region: a disk, \"X Y RADIUS\" (source CRS)")
        ->allow_extra_args(false);
    edit->add_option("--polygon", edit_args.polygon, "The region: a polygon, \"X Y X Y ...\"")
        ->allow_extra_args(false);
    edit->add_option("--falloff", edit_args.falloff,
                     "A disk's change fades to nothing over this distance beyond its radius");
    edit->add_option("--id", edit_args.id,
                     "The edit's id: sent again after a failure, it is applied once");

    FollowArgs follow_args;
    CLI::App* follow = app.add_subcommand(
        "follow", "Entities walking over the terrain on one Follow stream (random waypoints)");
    follow->add_option("--entities", follow_args.entities, "Walkers")->capture_default_str();
    follow->add_option("--steps", follow_args.steps, "Updates per walker")->capture_default_str();
    follow
        ->add_option("--step-length", follow_args.step_length,
                     "Plan distance per step (0: the terrain's mean edge length)")
        ->capture_default_str();
    follow->add_option("--rate", follow_args.rate_hz, "Steps per second (0: as fast as possible)")
        ->capture_default_str();
    follow->add_option("--path", follow_args.path,
                       "One entity along this file's x,y points (-: stdin) instead");
    follow->add_flag("--summary", follow_args.summary,
                     "Only counts: statuses, tests per update, answers, reconnects");
    follow->add_option("--seed", follow_args.seed, "Seed of the walks")->capture_default_str();
    follow->add_option("--contacts", follow_args.contacts,
                       "Each entity a body on these contact points: X Y X Y ... in metres, x "
                       "forward along its travel, y to its left (wheels, feet)");
    follow->add_option("--radius", follow_args.radius,
                       "Each entity a body on a disk of this radius, metres (an avatar)");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);  // prints help, or the error and a hint
        return code == 0 ? kOk : kUsageError;
    }

    try {
        global.security = terrain::tools::ChannelSecurityFrom(connection);
        if (!frame_crs.empty()) global.frame.set_crs(frame_crs);
        if (local.size() == 3) {
            terrain::v1::LocalFrame& l = *global.frame.mutable_local();
            l.set_longitude(local[0]);
            l.set_latitude(local[1]);
            l.set_height(local[2]);
        }
        if (app.got_subcommand("info")) return Info(global);
        if (app.got_subcommand("reload")) return Reload(global);
        if (app.got_subcommand(health)) return Health(global, service);
        if (app.got_subcommand(query)) return Query(global, coordinates, csv);
        if (app.got_subcommand(sample)) return Sample(global, coordinates, spacing);
        if (app.got_subcommand(follow)) return Follow(global, follow_args);
        if (app.got_subcommand(edit)) return Edit(global, edit_args);
    } catch (const InputError& e) {
        std::fprintf(stderr, "tf-client: %s\n", e.what());
        return kUsageError;
    } catch (const terrain::client::ClientError& e) {
        if (e.transient()) {
            std::fprintf(stderr, "tf-client: cannot reach %s: %s: %s\n", global.server.c_str(),
                         terrain::client::StatusCodeName(e.code()), e.status_message().c_str());
        } else {
            std::fprintf(stderr, "tf-client: %s\n", e.what());
        }
        return kFailed;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "tf-client: %s\n", e.what());
        return kFailed;
    }
    return kUsageError;
}
