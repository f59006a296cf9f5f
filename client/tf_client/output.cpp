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

void JsonObject::Key(std::string_view key) {
    if (!body_.empty()) body_ += ',';
    body_ += '"';
    body_ += key;
    body_ += "\":";
}

JsonObject& JsonObject::Add(std::string_view key, std::string_view value) {
    Key(key);
    body_ += '"';
    for (const char c : value) {
        switch (c) {
            case '"':
                body_ += "\\\"";
                break;
            case '\\':
                body_ += "\\\\";
                break;
            case '\n':
                body_ += "\\n";
                break;
            case '\r':
                body_ += "\\r";
                break;
            case '\t':
                body_ += "\\t";
                break;
            default:
                if (static_cast<unsigned char>(c) < 0x20) {
                    char escaped[8];
                    std::snprintf(escaped, sizeof escaped, "\\u%04x", c);
                    body_ += escaped;
                } else {
                    body_ += c;
                }
        }
    }
    body_ += '"';
    return *this;
}

JsonObject& JsonObject::Add(std::string_view key, double value) {
    Key(key);
    body_ += std::isfinite(value) ? Number(value) : "null";
    return *this;
}

JsonObject& JsonObject::Add(std::string_view key, uint64_t value) {
    Key(key);
    body_ += std::to_string(value);
    return *this;
}

JsonObject& JsonObject::Add(std::string_view key, int64_t value) {
    Key(key);
    body_ += std::to_string(value);
    return *this;
}

JsonObject& JsonObject::Add(std::string_view key, bool value) {
    Key(key);
    body_ += value ? "true" : "false";
    return *this;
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
