// tf-pack: terrain in (DEM rasters, TINs), a sharded, memory-mappable pack out.
//   tf-pack build INPUT -o PACK [options]
//   tf-pack info PACK
//   tf-pack verify PACK
// Exit codes: 0 done, 1 a fault (input, pack), 2 a usage error. Everything printed that comes
// from a file or an argument is escaped (EscapeForMessage).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "terrain/load_error.h"
#include "terrain/mosaic.h"
#include "terrain/pack.h"
#include "terrain/prepare.h"
#include "terrain/raster_reader.h"
#include "terrain/text_safety.h"

namespace {

using Clock = std::chrono::steady_clock;

constexpr int kUsageError = 2;

// Text from a file or an argument, made safe for the terminal.
std::string Safe(const std::string& text) { return terrain::EscapeForMessage(text); }

int Fail(const std::string& message, int code = 1) {
    std::fprintf(stderr, "tf-pack: %s\n", Safe(message).c_str());
    return code;
}

double Seconds(Clock::time_point since) {
    return std::chrono::duration<double>(Clock::now() - since).count();
}

// Stage lines on stderr: rewritten in place on a terminal, one line each otherwise.
class Progress {
  public:
    Progress() : tty_(isatty(STDERR_FILENO) != 0), start_(Clock::now()) {}
    void Stage(std::string_view stage) {
        Print(std::string(stage));
        if (!tty_) std::fputc('\n', stderr);
    }
    void Shard(uint32_t done, uint32_t total) {
        if (tty_) {
            const int width = 30, filled = static_cast<int>(width * double(done) / total);
            std::string bar(static_cast<size_t>(filled), '#');
            bar.resize(width, '.');
            Print("writing shards [" + bar + "] " + std::to_string(done) + "/" +
                  std::to_string(total));
        } else if (done == total || done % 16 == 0) {
            Print("writing shards " + std::to_string(done) + "/" + std::to_string(total));
            std::fputc('\n', stderr);
        }
    }
    void Done() {
        if (tty_) std::fputc('\n', stderr);
    }
    void Warning(std::string_view text) {
        if (tty_) std::fputc('\n', stderr);
        std::fprintf(stderr, "tf-pack: warning: %s\n", Safe(std::string(text)).c_str());
    }

  private:
    void Print(const std::string& text) {
        if (tty_) {
            std::fprintf(stderr, "\r[%6.1f s] %-60s", Seconds(start_), text.c_str());
        } else {
            std::fprintf(stderr, "[%6.1f s] %s", Seconds(start_), text.c_str());
        }
        std::fflush(stderr);
    }
    bool tty_;
    Clock::time_point start_;
};

// A CLI11 check: a finite number >= lo (CLI::Range lets NaN through).
CLI::Validator AtLeast(double lo) {
    return CLI::Validator(
        [lo](std::string& text) -> std::string {
            char* end = nullptr;
            const double v = std::strtod(text.c_str(), &end);
            if (end == text.c_str() || *end != '\0' || !std::isfinite(v) || v < lo) {
                char bound[32];
                std::snprintf(bound, sizeof bound, "%g", lo);
                return std::string("takes a number >= ") + bound + ", not '" + text + "'";
            }
            return {};
        },
        [lo] {
            char bound[32];
            std::snprintf(bound, sizeof bound, ">= %g", lo);
            return std::string(bound);
        }());
}

int Build(terrain::PrepareOptions& o, const std::string& output) {
    Progress progress;
    o.progress = [&](std::string_view stage) { progress.Stage(stage); };
    o.warning = [&](std::string_view warning) { progress.Warning(warning); };
    const auto t0 = Clock::now();
    try {
        terrain::PreparedTerrain prepared = terrain::PrepareTerrain(o);
        const double tables_s = Seconds(t0);
        const auto t1 = Clock::now();
        const terrain::PackInfo info =
            terrain::WritePack(output, prepared.terrain, prepared.metadata,
                               [&](uint32_t done, uint32_t total) { progress.Shard(done, total); });
        progress.Done();
        const terrain::Terrain& terrain = prepared.terrain;
        const auto& r = prepared.report;
        if (info.layout == terrain::PackLayout::kGrid) {
            std::printf(
                "%s: %u triangles, grid layout (%u x %u samples, %.2f bytes per "
                "triangle), pack %016" PRIx64 "\n",
                Safe(output).c_str(), terrain.surface_triangle_count(), info.grid.columns,
                info.grid.rows, terrain.BytesPerTriangle(), info.pack_id);
        } else {
            std::printf("%s: %u triangles, %u shards, pack %016" PRIx64 "\n", Safe(output).c_str(),
                        terrain.surface_triangle_count(), static_cast<unsigned>(info.shards.size()),
                        info.pack_id);
            std::printf(
                "repairs: %u duplicate points merged, %u degenerate and %u clockwise triangles, "
                "%u unused points; %u border edges, %u pieces\n",
                r.merged_duplicate_points, r.removed_degenerate, r.flipped_orientation,
                r.unused_points, r.border_edges, r.components);
        }
        if (o.tin_max_error > 0 || o.tin_triangles > 0)
            std::printf("TIN error against the raster: max %.4f, RMS %.4f\n",
                        prepared.tin_max_error, prepared.tin_rms_error);
        std::printf("read, tables and index %.2f s (%.2f M triangles/s), written in %.2f s\n",
                    tables_s, terrain.surface_triangle_count() / tables_s / 1e6, Seconds(t1));
    } catch (const terrain::LoadError& e) {
        progress.Done();
        return Fail(e.what());
    } catch (const terrain::PackError& e) {
        progress.Done();
        return Fail(e.what());
    } catch (const std::bad_alloc&) {
        progress.Done();
        return Fail(o.input + ": out of memory (a smaller --max-memory refuses such inputs early)");
    }
    return 0;
}

int Info(const std::string& dir) {
    const auto t0 = Clock::now();
    const terrain::OpenedPack pack = terrain::OpenPack(dir);  // checksums checked
    const double open_s = Seconds(t0);
    const terrain::PackInfo& i = pack.info;
    const terrain::PackMetadata& m = i.metadata;
    const terrain::Terrain& t = pack.terrain;
    // The manifest's strings are valid UTF-8 (OpenPack checks), but may hold control characters.
    std::printf("pack        %s (format %u, id %016" PRIx64 ")\n", Safe(dir).c_str(),
                i.format_version, i.pack_id);
    std::printf("source      %s (xxh3 %016" PRIx64 ")\n", Safe(m.source_name).c_str(),
                m.source_checksum);
    std::printf("built with  %s\n", Safe(m.build_options).c_str());
    const std::string epsg = m.crs.epsg ? " (EPSG:" + std::to_string(m.crs.epsg) + ")" : "";
    std::printf("CRS         %s%s%s\n", m.crs.name.empty() ? "unknown" : Safe(m.crs.name).c_str(),
                epsg.c_str(), m.crs.geographic ? ", geographic" : "");
    std::printf("heights     unit %s, datum %s, scale %g, offset %g\n",
                m.crs.vertical_unit.empty() ? "unstated" : Safe(m.crs.vertical_unit).c_str(),
                m.crs.vertical_datum.empty() ? "unstated" : Safe(m.crs.vertical_datum).c_str(),
                m.crs.scale, m.crs.offset);
    std::printf("bounds      x %.3f .. %.3f, y %.3f .. %.3f\n", i.bounds.min_x, i.bounds.max_x,
                i.bounds.min_y, i.bounds.max_y);
    std::printf("counts      %u triangles (%u ids with padding), %u vertex slots, mean edge %.3f\n",
                i.surface_triangle_count, i.triangle_count, i.vertex_count, i.mean_edge_length);
    std::printf("blocked     %s\n", i.has_blocked ? "some triangles" : "none");
    if (m.has_footprint)
        std::printf(
            "footprint   x %.3f .. %.3f, y %.3f .. %.3f (voids inside are NODATA), "
            "%zu lone samples\n",
            m.footprint.min_x, m.footprint.max_x, m.footprint.min_y, m.footprint.max_y,
            m.lone_samples.samples.size());
    if (i.layout == terrain::PackLayout::kGrid) {
        std::printf(
            "layout      grid: %u x %u samples from column %u, row %u (no neighbour "
            "tables)\n",
            i.grid.columns, i.grid.rows, i.grid.first_column, i.grid.first_row);
        std::printf("memory      %.2f bytes per triangle (the samples)\n", t.BytesPerTriangle());
        std::printf("checksums   ok (the grid), opened in %.3f s\n", open_s);
        return 0;
    }
    std::printf("layout      mesh\n");
    std::printf("shards      %zu of side %g from (%.3f, %.3f)\n", i.shards.size(), i.shard_size,
                i.shard_origin.x, i.shard_origin.y);
    std::printf("memory      %.1f bytes per triangle (mesh %.1f, index %.1f)\n",
                double(t.mesh.MemoryBytes() + t.index.MemoryBytes()) / i.surface_triangle_count,
                double(t.mesh.MemoryBytes()) / i.surface_triangle_count,
                double(t.index.MemoryBytes()) / i.surface_triangle_count);
    std::printf("checksums   ok (every shard and the index), opened in %.3f s\n", open_s);
    return 0;
}

int Verify(const std::string& dir) {
    const std::vector<std::string> faults = terrain::VerifyPack(dir);
    if (faults.empty()) {
        std::printf("%s: ok\n", Safe(dir).c_str());
        return 0;
    }
    for (const std::string& f : faults)
        std::fprintf(stderr, "tf-pack verify: %s\n", Safe(f).c_str());
    return 1;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"tf-pack: terrain in (DEM rasters, TINs), a sharded, memory-mappable pack out"};
    app.require_subcommand(1);
    app.fallthrough(false);

    terrain::PrepareOptions o;
    std::vector<std::string> inputs;
    std::string output;
    CLI::App* build = app.add_subcommand("build", "Preprocess terrain into a pack");
    build->footer(
        "Grids become two triangles a cell, split from sample (c, r) to (c+1, r+1); nodata\n"
        "samples become holes. Both layouts answer the same heights bit for bit; triangle ids\n"
        "differ (the grid's come from cells).");
    build
        ->add_option("INPUT", inputs,
                     "A raster GDAL opens (GeoTIFF, SRTM .hgt, ESRI ASCII grid, a VRT, ...), "
                     "LandXML (.xml), Wavefront OBJ (.obj), PLY (.ply) or an OGR vector TIN "
                     "(e.g. GeoPackage). Several rasters, a folder of them or a glob ('tiles/"
                     "*.hgt') make one seamless mosaic (OUTPUT.vrt, kept beside the pack)")
        ->required();
    build->add_option("-o,--output", output, "The pack's folder (created)")->required();
    std::string layout = "auto";
    build
        ->add_option("--layout", layout,
                     "How the pack holds the terrain: 'grid' keeps a raster's samples alone (2 "
                     "bytes per triangle, no neighbour tables), 'mesh' the triangle mesh "
                     "(vertex, triangle and neighbour tables: 32 bytes per triangle; TINs, "
                     "blocked areas, materials and the mesh baselines need it). 'auto': the "
                     "grid for a raster without --tin, --blocked, --blocked-mask or --materials")
        ->check(CLI::IsMember({"auto", "grid", "mesh"}))
        ->capture_default_str();
    build->add_option("--band", o.band, "Raster band")
        ->check(CLI::Range(1, std::numeric_limits<int>::max()))
        ->capture_default_str();
    build
        ->add_option("--tin-error", o.tin_max_error,
                     "Rasters: simplify to a TIN within E (height units) by greedy insertion")
        ->check(AtLeast(1e-9));
    build
        ->add_option("--tin-triangles", o.tin_triangles,
                     "Rasters: simplify to a TIN of N triangles")
        ->check(CLI::Range(uint64_t{2}, std::numeric_limits<uint64_t>::max()));
    build->add_option("--blocked", o.blocked_polygons,
                      "OGR polygon layer: triangles under it are blocked");
    build->add_option("--blocked-mask", o.blocked_mask,
                      "Raster: non-zero cells mark triangles blocked");
    build->add_option("--materials", o.materials,
                      "Raster: class id (0..127) per triangle from the cell under it");
    build
        ->add_option("--shard-size", o.shard_size,
                     "Shard side in the source CRS's units (default: ~2^20 triangles)")
        ->check(AtLeast(1e-9));
    build
        ->add_option("--max-memory", o.max_memory_bytes,
                     "Refuse inputs that would need more memory than BYTES to build (suffixes "
                     "k, M, G: powers of 1024; default: half of this machine's memory, " +
                         terrain::FormatBytes(double(terrain::DefaultMemoryBudget())) + ")")
        ->transform(CLI::AsSizeValue(false))
        ->type_name("BYTES");

    std::string pack;
    CLI::App* info = app.add_subcommand(
        "info", "Summary: counts, bounds, CRS, shards, checksums (opens with every check)");
    info->add_option("PACK", pack, "The pack's folder")->required();
    CLI::App* verify = app.add_subcommand("verify", "Full check of every table");
    verify->add_option("PACK", pack, "The pack's folder")->required();

    // CLI11 would call a mistyped command "a subcommand is required".
    const std::string first = argc > 1 ? argv[1] : "";
    if (!first.empty() && first[0] != '-' && first != "build" && first != "info" &&
        first != "verify") {
        std::fprintf(stderr,
                     "tf-pack: unknown command '%s' (build, info, verify; see tf-pack "
                     "--help)\n",
                     Safe(argv[1]).c_str());
        return kUsageError;
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        // Printed here rather than by app.exit: the message may echo an argument, escaped.
        const CLI::App* failed = build->parsed() ? build : info->parsed() ? info : verify;
        const std::string command =
            failed->parsed() ? "tf-pack " + failed->get_name() : std::string("tf-pack");
        std::fprintf(stderr, "%s: %s\nRun '%s --help' for the options.\n", command.c_str(),
                     terrain::EscapeForMessage(e.what()).c_str(), command.c_str());
        return kUsageError;
    }
    if (build->parsed()) {
        o.layout = layout == "grid"   ? std::optional(terrain::PackLayout::kGrid)
                   : layout == "mesh" ? std::optional(terrain::PackLayout::kMesh)
                                      : std::nullopt;
        // One input as it is; several, a folder or a pattern: their mosaic.
        const bool one = inputs.size() == 1 && !std::filesystem::is_directory(inputs.front()) &&
                         (std::filesystem::exists(inputs.front()) ||
                          inputs.front().find_first_of("*?[") == std::string::npos);
        if (one) {
            o.input = inputs.front();
        } else {
            try {
                const std::string vrt =
                    std::filesystem::path(output).lexically_normal().string() + ".vrt";
                const terrain::MosaicResult mosaic =
                    terrain::BuildMosaic(terrain::ExpandRasterInputs(inputs), vrt);
                std::printf("mosaic of %zu rasters: %s\n", mosaic.tiles.size(), Safe(vrt).c_str());
                o.input = mosaic.vrt_path;
            } catch (const terrain::LoadError& e) {
                return Fail(e.what());
            }
        }
        return Build(o, output);
    }
    try {
        return info->parsed() ? Info(pack) : Verify(pack);
    } catch (const terrain::PackError& e) {
        return Fail(e.what());
    }
}
