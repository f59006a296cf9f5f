#include "text_numbers.h"

#include <charconv>
#include <system_error>

namespace terrain::detail {
namespace {

bool IsSpace(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}

// from_chars rejects the '+' that strtod and the formats' writers allow.
std::string_view DropPlus(std::string_view token) {
    if (token.size() > 1 && token.front() == '+' && token[1] != '-') token.remove_prefix(1);
    return token;
}

template <typename T>
bool ParseWhole(std::string_view token, T& value) {
    token = DropPlus(token);
    if (token.empty()) return false;
    const char* end = token.data() + token.size();
    const auto [ptr, ec] = std::from_chars(token.data(), end, value);
    return ec == std::errc() && ptr == end;
}

}  // namespace

void SkipSpace(std::string_view& text) {
    size_t i = 0;
    while (i < text.size() && IsSpace(text[i])) ++i;
    text.remove_prefix(i);
}

std::string_view NextToken(std::string_view& text) {
    SkipSpace(text);
    size_t i = 0;
    while (i < text.size() && !IsSpace(text[i])) ++i;
    const std::string_view token = text.substr(0, i);
    text.remove_prefix(i);
    return token;
}

bool ParseDouble(std::string_view token, double& value) { return ParseWhole(token, value); }
bool ParseInt64(std::string_view token, int64_t& value) { return ParseWhole(token, value); }
bool ParseUInt64(std::string_view token, uint64_t& value) { return ParseWhole(token, value); }

}  // namespace terrain::detail
