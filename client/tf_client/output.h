// tf-client's output: an aligned table, or JSON lines (one object per result).
#pragma once

#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "terrain/v1/terrain.pb.h"

namespace tf_client {

// One JSON object, built field by field in order and rendered on one line (nlohmann-json).
class JsonObject {
  public:
    JsonObject& Add(std::string_view key, std::string_view value);
    JsonObject& Add(std::string_view key, const char* value) {
        return Add(key, std::string_view(value));
    }
    JsonObject& Add(std::string_view key, double value);  // NaN and infinities: null
    JsonObject& Add(std::string_view key, uint64_t value);
    JsonObject& Add(std::string_view key, int64_t value);
    JsonObject& Add(std::string_view key, uint32_t value) {
        return Add(key, static_cast<uint64_t>(value));
    }
    JsonObject& Add(std::string_view key, int32_t value) {
        return Add(key, static_cast<int64_t>(value));
    }
    JsonObject& Add(std::string_view key, bool value);
    JsonObject& Add(std::string_view key, const JsonObject& value);                // nested
    JsonObject& Add(std::string_view key, const std::vector<JsonObject>& values);  // an array
    [[nodiscard]] std::string Render() const;

  private:
    nlohmann::ordered_json body_ = nlohmann::ordered_json::object();  // fields in order added
};

// Columns of text, printed with each column as wide as its widest cell (numbers right-aligned).
class Table {
  public:
    explicit Table(std::vector<std::string> header) : header_(std::move(header)) {}
    void Add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
    void Print(std::FILE* out) const;
    [[nodiscard]] bool empty() const { return rows_.empty(); }

  private:
    std::vector<std::string> header_;
    std::vector<std::vector<std::string>> rows_;
};

// Shortest round-trip text of a double; "nan", "inf" and "-inf" as such.
[[nodiscard]] std::string Number(double value);
// Fixed-point text with `digits` decimals; "-" for NaN.
[[nodiscard]] std::string Fixed(double value, int digits);

// "OK", "OUTSIDE", "BLOCKED", "INVALID_POSITION" (the proto name without its prefix).
[[nodiscard]] std::string StatusName(terrain::v1::LocateStatus status);

}  // namespace tf_client
