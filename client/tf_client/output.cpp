#include "output.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace tf_client {
namespace {

bool LooksNumeric(const std::string& cell) {
    if (cell == "nan" || cell == "inf" || cell == "-inf") return true;
    return !cell.empty() && (std::isdigit(static_cast<unsigned char>(cell[0])) ||
                             ((cell[0] == '-' || cell[0] == '+') && cell.size() > 1));
}

}  // namespace

JsonObject& JsonObject::Add(std::string_view key, std::string_view value) {
    // nlohmann's writer escapes; text that is not UTF-8 (a peer's message) becomes U+FFFD
    // instead of an exception.
    body_[std::string(key)] = std::string(value);
    return *this;
}

JsonObject& JsonObject::Add(std::string_view key, double value) {
    // Whole numbers as integers ("distance":300, as the shortest round-trip text has it).
    if (std::isfinite(value) && value == std::floor(value) && std::abs(value) < 9.007e15) {
        body_[std::string(key)] = static_cast<int64_t>(value);
    } else {
        body_[std::string(key)] = value;  // NaN and infinities: null
    }
    return *this;
}

JsonObject& JsonObject::Add(std::string_view key, uint64_t value) {
    body_[std::string(key)] = value;
    return *this;
}

JsonObject& JsonObject::Add(std::string_view key, int64_t value) {
    body_[std::string(key)] = value;
    return *this;
}

JsonObject& JsonObject::Add(std::string_view key, bool value) {
    body_[std::string(key)] = value;
    return *this;
}

JsonObject& JsonObject::Add(std::string_view key, const JsonObject& value) {
    body_[std::string(key)] = value.body_;
    return *this;
}

JsonObject& JsonObject::Add(std::string_view key, const std::vector<JsonObject>& values) {
    nlohmann::ordered_json array = nlohmann::ordered_json::array();
    for (const JsonObject& v : values) array.push_back(v.body_);
    body_[std::string(key)] = std::move(array);
    return *this;
}

std::string JsonObject::Render() const {
    return body_.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

void Table::Print(std::FILE* out) const {
    std::vector<size_t> width(header_.size(), 0);
    // A column of numbers is right-aligned, header included.
    std::vector<bool> right(header_.size(), !rows_.empty());
    for (size_t i = 0; i < header_.size(); ++i) width[i] = header_[i].size();
    for (const auto& row : rows_) {
        for (size_t i = 0; i < row.size() && i < width.size(); ++i) {
            width[i] = std::max(width[i], row[i].size());
            if (row[i] != "-" && !LooksNumeric(row[i])) right[i] = false;
        }
    }
    auto print = [&](const std::vector<std::string>& row) {
        std::string line;
        for (size_t i = 0; i < row.size() && i < width.size(); ++i) {
            if (i > 0) line += "  ";
            const std::string pad(width[i] - row[i].size(), ' ');
            line += right[i] ? pad + row[i] : row[i] + (i + 1 < row.size() ? pad : "");
        }
        std::fprintf(out, "%s\n", line.c_str());
    };
    print(header_);
    for (const auto& row : rows_) print(row);
}

std::string Number(double value) {
    if (std::isnan(value)) return "nan";
    if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
    char text[32];
    const auto [end, ec] = std::to_chars(text, text + sizeof text, value);
    return ec == std::errc() ? std::string(text, end) : std::to_string(value);
}

std::string Fixed(double value, int digits) {
    if (std::isnan(value)) return "-";
    char text[64];
    std::snprintf(text, sizeof text, "%.*f", digits, value);
    return text;
}

std::string StatusName(terrain::v1::LocateStatus status) {
    std::string name = terrain::v1::LocateStatus_Name(status);
    constexpr std::string_view kPrefix = "LOCATE_STATUS_";
    if (name.starts_with(kPrefix)) name.erase(0, kPrefix.size());
    return name;
}

}  // namespace tf_client
