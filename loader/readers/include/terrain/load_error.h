// LoadError: the one exception the loader's readers throw for input they cannot use.
#pragma once

#include <stdexcept>
#include <string>

#include "terrain/text_safety.h"

namespace terrain {

// The message names the file first, then where in it when that is known (band, line, element,
// layer, feature), then the fault, for a person to read:
//   "dem.tif: band 3 does not exist (the raster has 1 band)"
//   "site.xml:2114: <F>: point id 99 is not a <P> of surface 'Ground'"
// Readers throw nothing else for bad input (std::bad_alloc aside); they never crash or hang on it.
// The message is passed through EscapeForMessage here, so that no path can forget it: a file's
// bytes (a bad line, a Latin-1 or terminal-escape file name) reach a terminal or a log as "\x1B",
// never as the control sequence itself, and the message is always valid UTF-8.
class LoadError : public std::runtime_error {
  public:
    explicit LoadError(const std::string& message)
        : std::runtime_error(EscapeForMessage(message)) {}
};

}  // namespace terrain
