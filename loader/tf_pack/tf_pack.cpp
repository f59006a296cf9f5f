// tf-pack: terrain in (DEM rasters, TINs), a sharded, memory-mappable pack out.
//   tf-pack build INPUT -o PACK [options]
//   tf-pack info PACK
//   tf-pack verify PACK
#include <unistd.h>

#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "terrain/load_error.h"
#include "terrain/pack.h"
#include "terrain/prepare.h"

namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kUsage =
    "usage: tf-pack build INPUT -o PACK [options]   preprocess terrain into a pack\n"
    "       tf-pack info PACK                       summary: counts, bounds, CRS, shards, "
    "checksums\n"
    "       tf-pack verify PACK                     full check of every table\n"
    "       tf-pack COMMAND --help                  the command's options\n";

constexpr const char* kBuildUsage =
    "usage: tf-pack build INPUT -o PACK [options]\n"
    "INPUT: a raster GDAL opens (GeoTIFF, SRTM .hgt, ESRI ASCII grid, ...), LandXML (.xml),\n"
    "       Wavefront OBJ (.obj) or an OGR vector TIN (e.g. GeoPackage)\n"
    "  -o, --output PACK       the pack's folder (created)\n"
    "  --band N                raster band (default 1)\n"
    "  --tin-error E           rasters: simplify to a TIN within E (height units) by greedy\n"
    "                          insertion\n"
    "  --tin-triangles N       rasters: simplify to a TIN of N triangles\n"
    "  --blocked FILE          OGR polygon layer: triangles under it are blocked\n"
    "  --blocked-mask RASTER   non-zero cells mark triangles blocked\n"
    "  --materials RASTER      class id (0..127) per triangle from the cell under it\n"
    "  --shard-size S          shard side in the source CRS's units (default: ~2^20 triangles)\n"
    "Grids become two triangles a cell, split from sample (c, r) to (c+1, r+1); nodata samples\n"
    "become holes.\n";

int Fail(const std::string& message, int code = 1) {
    std::fprintf(stderr, "tf-pack: %s\n", message.c_str());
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

bool ParseDouble(const char* text, double& out) {
    char* end = nullptr;
    out = std::strtod(text, &end);
    return end != text && *end == '\0' && std::isfinite(out);
}

int Build(int argc, char** argv) {
    terrain::PrepareOptions o;
    std::string output;
    for (int i = 0; i < argc; ++i) {
        const std::string arg = argv[i];
        auto value = [&]() -> const char* {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "tf-pack build: %s needs a value\n", arg.c_str());
                std::exit(2);
            }
            return argv[++i];
        };
        auto number = [&](double lo) {
            double v = 0;
            const char* text = value();
            if (!ParseDouble(text, v) || v < lo) {
                std::fprintf(stderr, "tf-pack build: %s takes a number >= %g, not '%s'\n",
                             arg.c_str(), lo, text);
                std::exit(2);
            }
            return v;
        };
        if (arg == "--help" || arg == "-h") {
            std::fputs(kBuildUsage, stdout);
            return 0;
        } else if (arg == "-o" || arg == "--output") {
            output = value();
        } else if (arg == "--band") {
            o.band = static_cast<int>(number(1));
        } else if (arg == "--tin-error") {
            o.tin_max_error = number(1e-9);
        } else if (arg == "--tin-triangles") {
            o.tin_triangles = static_cast<uint64_t>(number(2));
        } else if (arg == "--blocked") {
            o.blocked_polygons = value();
        } else if (arg == "--blocked-mask") {
            o.blocked_mask = value();
        } else if (arg == "--materials") {
            o.materials = value();
        } else if (arg == "--shard-size") {
            o.shard_size = number(1e-9);
        } else if (!arg.empty() && arg[0] == '-') {
            return Fail("build: unknown option '" + arg + "' (see tf-pack build --help)", 2);
        } else if (o.input.empty()) {
            o.input = arg;
        } else {
            return Fail("build: one INPUT only, not also '" + arg + "'", 2);
        }
    }
    if (o.input.empty() || output.empty()) {
        std::fputs(kBuildUsage, stderr);
        return 2;
    }
    Progress progress;
    o.progress = [&](std::string_view stage) { progress.Stage(stage); };
    const auto t0 = Clock::now();
    try {
        terrain::PreparedTerrain prepared = terrain::PrepareTerrain(o);
        const double tables_s = Seconds(t0);
        const auto t1 = Clock::now();
        const terrain::PackInfo info =
            terrain::WritePack(output, prepared.terrain, prepared.metadata,
                               [&](uint32_t done, uint32_t total) { progress.Shard(done, total); });
        progress.Done();
        const terrain::TriangleMesh& mesh = prepared.terrain.mesh;
        const auto& r = prepared.report;
        std::printf("%s: %u triangles, %u shards, pack %016" PRIx64 "\n", output.c_str(),
                    mesh.surface_triangle_count(), static_cast<unsigned>(info.shards.size()),
                    info.pack_id);
        std::printf(
            "repairs: %u duplicate points merged, %u degenerate and %u clockwise triangles, "
            "%u unused points; %u border edges, %u pieces\n",
            r.merged_duplicate_points, r.removed_degenerate, r.flipped_orientation, r.unused_points,
            r.border_edges, r.components);
        if (o.tin_max_error > 0 || o.tin_triangles > 0)
            std::printf("TIN error against the raster: max %.4f, RMS %.4f\n",
                        prepared.tin_max_error, prepared.tin_rms_error);
        std::printf("read, tables and index %.2f s (%.2f M triangles/s), written in %.2f s\n",
                    tables_s, mesh.surface_triangle_count() / tables_s / 1e6, Seconds(t1));
    } catch (const terrain::LoadError& e) {
        progress.Done();
        return Fail(e.what());
    } catch (const terrain::PackError& e) {
        progress.Done();
        return Fail(e.what());
    } catch (const std::bad_alloc&) {
        progress.Done();
        return Fail(o.input + ": out of memory");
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
    std::printf("pack        %s (format %u, id %016" PRIx64 ")\n", dir.c_str(), i.format_version,
                i.pack_id);
    std::printf("source      %s (xxh3 %016" PRIx64 ")\n", m.source_name.c_str(), m.source_checksum);
    std::printf("built with  %s\n", m.build_options.c_str());
    std::printf("CRS         %s%s%s\n", m.crs_name.empty() ? "unknown" : m.crs_name.c_str(),
                m.epsg ? (" (EPSG:" + std::to_string(m.epsg) + ")").c_str() : "",
                m.geographic ? ", geographic" : "");
    std::printf("heights     unit %s, scale %g, offset %g\n",
                m.vertical_unit.empty() ? "unstated" : m.vertical_unit.c_str(), m.vertical_scale,
                m.vertical_offset);
    std::printf("bounds      x %.3f .. %.3f, y %.3f .. %.3f\n", i.bounds.min_x, i.bounds.max_x,
                i.bounds.min_y, i.bounds.max_y);
    std::printf("counts      %u triangles (%u ids with padding), %u vertex slots, mean edge %.3f\n",
                i.surface_triangle_count, i.triangle_count, i.vertex_count, i.mean_edge_length);
    std::printf("blocked     %s\n", i.has_blocked ? "some triangles" : "none");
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
        std::printf("%s: ok\n", dir.c_str());
        return 0;
    }
    for (const std::string& f : faults) std::fprintf(stderr, "tf-pack verify: %s\n", f.c_str());
    return 1;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
        std::fputs(kUsage, argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    const std::string command = argv[1];
    if (command == "build") return Build(argc - 2, argv + 2);
    if (command != "info" && command != "verify")
        return Fail("unknown command '" + command + "'\n" + kUsage, 2);
    if (argc == 3 && (std::strcmp(argv[2], "--help") == 0 || std::strcmp(argv[2], "-h") == 0)) {
        std::printf("usage: tf-pack %s PACK\n", command.c_str());
        return 0;
    }
    if (argc != 3) return Fail(command + ": needs exactly one PACK", 2);
    try {
        return command == "info" ? Info(argv[2]) : Verify(argv[2]);
    } catch (const terrain::PackError& e) {
        return Fail(e.what());
    }
}
