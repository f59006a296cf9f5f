// Locale-independent number parsing for the text formats (LandXML, OBJ).
#pragma once

#include <cstdint>
#include <string_view>

namespace terrain::detail {

// Removes leading ASCII whitespace (space, tab, CR, LF, FF, VT) from `text`.
void SkipSpace(std::string_view& text);

// Removes and returns the next whitespace-delimited token ("" at the end).
std::string_view NextToken(std::string_view& text);

// Parses all of `token` as a decimal number in the C locale's syntax (std::from_chars, which
// also takes a leading '+' here, "nan" and "inf"): false when anything is left over.
bool ParseDouble(std::string_view token, double& value);
bool ParseInt64(std::string_view token, int64_t& value);
bool ParseUInt64(std::string_view token, uint64_t& value);

}  // namespace terrain::detail
