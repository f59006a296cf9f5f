// tf-client's input: numbers and x,y points from the command line, a file or stdin.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "terrain/client/terrain_client.h"

namespace tf_client {

// Bad input on the command line or in a file: tf-client prints it and exits 2.
class InputError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

// `text` as a number (decimal or exponent notation; "nan" and "inf" too). Throws InputError
// naming `what` and the text.
[[nodiscard]] double ParseNumber(const std::string& text, const std::string& what);

// Every whitespace-separated word of `args`: "X Y X Y" in one quoted argument or several (a
// quoted "-1" is not taken for an option).
[[nodiscard]] std::vector<std::string> Words(const std::vector<std::string>& args);

// Coordinates "X Y X Y ..." as points. Throws InputError for an odd count or a bad number.
[[nodiscard]] std::vector<terrain::client::Point> ParsePairs(const std::vector<std::string>& args);

// Points from `path` ("-": stdin), one per line as "x,y" or "x y" (tabs, "x, y" too). Blank lines
// and lines starting with '#' are skipped, and so is a first line that is not numeric (a CSV
// header). Throws InputError naming the file and line.
[[nodiscard]] std::vector<terrain::client::Point> ReadPoints(const std::string& path);

}  // namespace tf_client
