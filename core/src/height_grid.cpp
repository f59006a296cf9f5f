#include "terrain/height_grid.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "terrain/text_safety.h"

namespace terrain {

MeshInput TriangulateGrid(const HeightGrid& grid) {
    MeshInput input;
    input.points.resize(size_t{grid.columns} * grid.rows);
    for (uint32_t r = 0; r < grid.rows; ++r)
        for (uint32_t c = 0; c < grid.columns; ++c)
            input.points[size_t{r} * grid.columns + c] = {grid.x0 + c * grid.dx,
                                                          grid.y0 + r * grid.dy, grid.at(c, r)};
    if (grid.columns < 2 || grid.rows < 2) return input;
    input.triangles.reserve(size_t{grid.columns - 1} * (grid.rows - 1) * 2);
    auto valid = [&](uint32_t i) { return !std::isnan(input.points[i].z); };
    const bool ccw = grid.dx * grid.dy > 0;
    for (uint32_t r = 0; r + 1 < grid.rows; ++r) {
        for (uint32_t c = 0; c + 1 < grid.columns; ++c) {
            const uint32_t a = r * grid.columns + c, b = a + 1;
            const uint32_t d = a + grid.columns, e = d + 1;  // d below a, e below b
            // The diagonal is a-e; counter-clockwise in plan for either sign of dx * dy (rows
            // run south for north-up rasters), so the builder has nothing to turn.
            if (valid(a) && valid(b) && valid(e))
                input.triangles.push_back(ccw ? std::array<uint32_t, 3>{a, b, e}
                                              : std::array<uint32_t, 3>{a, e, b});
            if (valid(a) && valid(e) && valid(d))
                input.triangles.push_back(ccw ? std::array<uint32_t, 3>{a, e, d}
                                              : std::array<uint32_t, 3>{a, d, e});
        }
    }
    return input;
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
