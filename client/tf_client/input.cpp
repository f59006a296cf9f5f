#include "input.h"

#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>
#include <iostream>
#include <istream>
#include <optional>
#include <sstream>

namespace tf_client {
namespace {

std::optional<double> ToNumber(std::string_view text) {
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    double value = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (text.empty() || ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
    return value;
}

// The fields of a line split on commas, spaces and tabs.
std::vector<std::string_view> Fields(std::string_view line) {
    std::vector<std::string_view> fields;
    size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && std::strchr(", \t\r", line[i]) != nullptr) ++i;
        const size_t start = i;
        while (i < line.size() && std::strchr(", \t\r", line[i]) == nullptr) ++i;
        if (i > start) fields.push_back(line.substr(start, i - start));
    }
    return fields;
}

std::vector<terrain::client::Point> ReadStream(std::istream& in, const std::string& name) {
    std::vector<terrain::client::Point> points;
    std::string line;
    for (size_t number = 1; std::getline(in, line); ++number) {
        const std::vector<std::string_view> fields = Fields(line);
        if (fields.empty() || fields.front().front() == '#') continue;
        const std::optional<double> x = fields.size() == 2 ? ToNumber(fields[0]) : std::nullopt;
        const std::optional<double> y = fields.size() == 2 ? ToNumber(fields[1]) : std::nullopt;
        if (!x || !y) {
            if (points.empty() && number == 1) continue;  // a header such as "x,y"
            throw InputError(name + ":" + std::to_string(number) +
                             ": expected \"x,y\" or \"x y\", got \"" + line + "\"");
        }
        points.push_back({*x, *y});
    }
    if (in.bad()) throw InputError(name + ": read error");
    return points;
}

}  // namespace

double ParseNumber(const std::string& text, const std::string& what) {
    const std::optional<double> value = ToNumber(text);
    if (!value) throw InputError("bad number for " + what + ": \"" + text + "\"");
    return *value;
}

std::vector<terrain::client::Point> ParsePairs(const std::vector<std::string>& args) {
    if (args.size() % 2 != 0) {
        throw InputError("odd number of coordinates (" + std::to_string(args.size()) +
                         "): give X Y pairs");
    }
    std::vector<terrain::client::Point> points;
    for (size_t i = 0; i < args.size(); i += 2) {
        const std::string n = std::to_string(i / 2 + 1);
        points.push_back(
            {ParseNumber(args[i], "x of point " + n), ParseNumber(args[i + 1], "y of point " + n)});
    }
    return points;
}

std::vector<terrain::client::Point> ReadPoints(const std::string& path) {
    if (path == "-") return ReadStream(std::cin, "stdin");
    std::ifstream in(path);
    if (!in) throw InputError("cannot open " + path + ": " + std::strerror(errno));
    return ReadStream(in, path);
}

std::vector<std::string> Words(const std::vector<std::string>& args) {
    std::vector<std::string> words;
    for (const std::string& arg : args) {
        std::istringstream in(arg);
        for (std::string w; in >> w;) words.push_back(w);
    }
    return words;
}

}  // namespace tf_client
