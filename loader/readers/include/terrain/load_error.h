// LoadError: the one exception the loader's readers throw for input they cannot use.
#pragma once

#include <stdexcept>
#include <string>

namespace terrain {

// The message names the file first, then where in it when that is known (band, line, element,
// layer, feature), then the fault, for a person to read:
//   "dem.tif: band 3 does not exist (the raster has 1 band)"
//   "site.xml:2114: <F>: point id 99 is not a <P> of surface 'Ground'"
// Readers throw nothing else for bad input (std::bad_alloc aside); they never crash or hang on it.
class LoadError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

}  // namespace terrain
