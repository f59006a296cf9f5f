#include "terrain/height_grid.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "terrain/text_safety.h"

namespace terrain {

namespace {

// The corners of cell (c, r): a, b along row r, d, e along row r + 1 (d below a).
struct Cell {
    uint32_t a, b, d, e;
};

Cell CellAt(const HeightGrid& grid, uint32_t c, uint32_t r) {
    const uint32_t a = r * grid.columns + c;
    return {a, a + 1, a + grid.columns, a + grid.columns + 1};
}

bool Valid(const HeightGrid& grid, uint32_t i) { return !std::isnan(grid.heights[i]); }

}  // namespace

MeshInput TriangulateGrid(const HeightGrid& grid) {
    MeshInput input;
    input.points.resize(size_t{grid.columns} * grid.rows);
    for (uint32_t r = 0; r < grid.rows; ++r)
        for (uint32_t c = 0; c < grid.columns; ++c)
            input.points[size_t{r} * grid.columns + c] = {grid.x0 + c * grid.dx,
                                                          grid.y0 + r * grid.dy, grid.at(c, r)};
    if (grid.columns < 2 || grid.rows < 2) return input;
    input.triangles.reserve(size_t{grid.columns - 1} * (grid.rows - 1) * 2);
    // Counter-clockwise in plan for either sign of dx * dy (rows run south for north-up
    // rasters), so the builder has nothing to turn: (p, q, s) as given, or (p, s, q).
    const bool ccw = grid.dx * grid.dy > 0;
    auto add = [&](uint32_t p, uint32_t q, uint32_t s) {
        input.triangles.push_back(ccw ? std::array<uint32_t, 3>{p, q, s}
                                      : std::array<uint32_t, 3>{p, s, q});
    };
    for (uint32_t r = 0; r + 1 < grid.rows; ++r) {
        for (uint32_t c = 0; c + 1 < grid.columns; ++c) {
            const auto [a, b, d, e] = CellAt(grid, c, r);
            const bool va = Valid(grid, a), vb = Valid(grid, b), vd = Valid(grid, d),
                       ve = Valid(grid, e);
            if (va && ve) {  // the diagonal a-e
                if (vb) add(a, b, e);
                if (vd) add(a, e, d);
            } else if (vb && vd) {  // a or e is void: the other diagonal, b-d
                if (va) add(a, b, d);
                if (ve) add(b, e, d);
            }
        }
    }
    return input;
}

Bounds SampleFootprint(const HeightGrid& g) {
    const double x1 = g.x0 + (g.columns - 1.0) * g.dx, y1 = g.y0 + (g.rows - 1.0) * g.dy;
    return {std::min(g.x0, x1), std::min(g.y0, y1), std::max(g.x0, x1), std::max(g.y0, y1)};
}

LoneSamples FindLoneSamples(const HeightGrid& grid) {
    LoneSamples lone{grid.x0, grid.y0, grid.dx, grid.dy, {}};
    // A sample is on a triangle when one of its (up to four) cells has three valid corners.
    auto cell_has_triangle = [&](int64_t c, int64_t r) {
        if (c < 0 || r < 0 || c + 1 >= grid.columns || r + 1 >= grid.rows) return false;
        const auto [a, b, d, e] = CellAt(grid, uint32_t(c), uint32_t(r));
        const int valid =
            int(Valid(grid, a)) + int(Valid(grid, b)) + int(Valid(grid, d)) + int(Valid(grid, e));
        return valid >= 3;
    };
    for (uint32_t r = 0; r < grid.rows; ++r) {
        for (uint32_t c = 0; c < grid.columns; ++c) {
            if (std::isnan(grid.at(c, r))) continue;
            const int64_t ci = c, ri = r;
            if (cell_has_triangle(ci - 1, ri - 1) || cell_has_triangle(ci, ri - 1) ||
                cell_has_triangle(ci - 1, ri) || cell_has_triangle(ci, ri)) {
                continue;
            }
            lone.samples.push_back({c, r, grid.at(c, r)});
        }
    }
    return lone;
}

std::optional<float> LoneSamples::HeightAt(Vec2 p) const {
    if (samples.empty()) return std::nullopt;
    const double fc = (p.x - x0) / dx, fr = (p.y - y0) / dy;
    const double c = std::round(fc), r = std::round(fr);
    constexpr double kTolerance = 1e-6;  // of a cell: a client's x0 + c * dx, rounded
    if (!(std::fabs(fc - c) <= kTolerance && std::fabs(fr - r) <= kTolerance)) return std::nullopt;
    if (c < 0 || r < 0 || c > UINT32_MAX || r > UINT32_MAX) return std::nullopt;
    const Sample key{uint32_t(c), uint32_t(r), 0};
    auto before = [](const Sample& s, const Sample& t) {
        return s.row != t.row ? s.row < t.row : s.column < t.column;
    };
    const auto it = std::lower_bound(samples.begin(), samples.end(), key, before);
    if (it == samples.end() || it->row != key.row || it->column != key.column) return std::nullopt;
    return it->height;
}

bool LoneSamples::WellFormed() const {
    if (samples.empty()) return true;
    if (!(std::isfinite(x0) && std::isfinite(y0) && std::isfinite(dx) && std::isfinite(dy) &&
          dx != 0 && dy != 0)) {
        return false;
    }
    for (size_t i = 0; i < samples.size(); ++i) {
        if (!std::isfinite(samples[i].height)) return false;
        if (i == 0) continue;
        const Sample& s = samples[i - 1];
        const Sample& t = samples[i];
        if (!(s.row < t.row || (s.row == t.row && s.column < t.column))) return false;
    }
    return true;
}

namespace {

GridReadResult ReadAsciiGridUnescaped(const std::string& path);

}  // namespace

GridReadResult ReadAsciiGrid(const std::string& path) {
    GridReadResult result = ReadAsciiGridUnescaped(path);
    // The message quotes the file (a key, a value): no terminal control may reach a log.
    if (!result.ok()) result.error = EscapeForMessage(result.error);
    return result;
}

namespace {

GridReadResult ReadAsciiGridUnescaped(const std::string& path) {
    GridReadResult result;
    // A FIFO or device would block or never end: only regular files (checked before opening).
    std::error_code error;
    const auto status = std::filesystem::status(path, error);
    if (error || !std::filesystem::is_regular_file(status)) {
        result.error = path + (error || !std::filesystem::exists(status)
                                   ? ": cannot open the file (no such file)"
                                   : ": not a regular file (a FIFO, device or folder)");
        return result;
    }
    const uintmax_t file_bytes = std::filesystem::file_size(path, error);
    std::ifstream in(path);
    if (!in || error) {
        result.error = path + ": cannot open the file";
        return result;
    }
    double ncols = -1, nrows = -1, xll = NAN, yll = NAN, cellsize = NAN, nodata = NAN;
    bool centre_x = false, centre_y = false, has_nodata = false;
    std::string key;
    int line = 0;
    // Header: "key value" lines until the first line that starts with a number.
    while (in >> std::ws && !in.eof() && std::isalpha(in.peek())) {
        ++line;
        double value = NAN;
        if (!(in >> key >> value)) {
            result.error = path + ":" + std::to_string(line) + ": malformed header line";
            return result;
        }
        for (auto& ch : key) ch = static_cast<char>(std::tolower(ch));
        if (key == "ncols")
            ncols = value;
        else if (key == "nrows")
            nrows = value;
        else if (key == "xllcorner")
            xll = value;
        else if (key == "xllcenter")
            xll = value, centre_x = true;
        else if (key == "yllcorner")
            yll = value;
        else if (key == "yllcenter")
            yll = value, centre_y = true;
        else if (key == "cellsize")
            cellsize = value;
        else if (key == "nodata_value")
            nodata = value, has_nodata = true;
        else {
            result.error = path + ":" + std::to_string(line) + ": unknown header key '" + key + "'";
            return result;
        }
    }
    if (!(ncols >= 1 && nrows >= 1 && ncols <= 1e6 && nrows <= 1e6 && std::isfinite(xll) &&
          std::isfinite(yll) && cellsize > 0 && std::isfinite(cellsize))) {
        result.error = path +
                       ": the header needs ncols, nrows (1 to 10^6), xllcorner or "
                       "xllcenter, yllcorner or yllcenter and a positive cellsize";
        return result;
    }
    // Every value takes at least two bytes ("0 "): a header that declares more values than the
    // file can hold is refused before the grid is allocated.
    if (std::floor(ncols) * std::floor(nrows) > static_cast<double>(file_bytes) / 2 + 1) {
        result.error = path + ": the header declares " + std::to_string(uint64_t(ncols)) + " x " +
                       std::to_string(uint64_t(nrows)) + " values, more than the file's " +
                       std::to_string(file_bytes) + " bytes can hold";
        return result;
    }
    HeightGrid& g = result.grid;
    g.columns = static_cast<uint32_t>(ncols);
    g.rows = static_cast<uint32_t>(nrows);
    g.dx = cellsize;
    g.dy = -cellsize;
    g.x0 = centre_x ? xll : xll + cellsize / 2;
    const double south = centre_y ? yll : yll + cellsize / 2;
    g.y0 = south + (g.rows - 1) * cellsize;
    g.heights.resize(size_t{g.columns} * g.rows);
    for (size_t i = 0; i < g.heights.size(); ++i) {
        double v = 0;
        if (!(in >> v)) {
            result.error = path + ": expected " + std::to_string(g.heights.size()) +
                           " height values, found " + std::to_string(i) +
                           (in.eof() ? " (the file ends early)" : " (then a non-number)");
            return result;
        }
        g.heights[i] =
            (has_nodata && v == nodata) || !std::isfinite(v) ? NAN : static_cast<float>(v);
    }
    std::string extra;
    if (in >> extra) {
        result.error = path + ": more values than ncols x nrows (" + extra + " ...)";
        return result;
    }
    return result;
}

}  // namespace

}  // namespace terrain
