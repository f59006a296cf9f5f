// Reads a real DEM with GDAL into a HeightGrid (tests only: the core itself has no GDAL).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "terrain/height_grid.h"
#include "terrain/types.h"

class OGRCoordinateTransformation;
class OGRSpatialReference;

namespace terrain::testing {

// The project's shared real data (../shared/data/terrain beside the checkout).
std::string SharedTerrain(const std::string& relative);

// Band 1 of `path`, or the window of `columns` x `rows` samples from (col0, row0) when columns
// is non-zero. Nodata samples become NaN. Samples stand at pixel centres.
HeightGrid ReadWithGdal(const std::string& path, int col0 = 0, int row0 = 0, int columns = 0,
                        int rows = 0);

// gdal_translate `args` (GDALTranslate) from `in` to the file `out`; fails the test on an error.
void TranslateWithGdal(const std::string& in, const std::string& out,
                       const std::vector<std::string>& args);

// GDAL's own transformation between two CRSs ("EPSG:n", a PROJ string, WKT), x = longitude for
// geographic ones: the reference the service's frames are checked against.
class GdalTransform {
  public:
    GdalTransform(const std::string& from, const std::string& to);
    ~GdalTransform();
    [[nodiscard]] Vec2 operator()(Vec2 p) const;

  private:
    std::unique_ptr<OGRSpatialReference> a_, b_;
    std::unique_ptr<OGRCoordinateTransformation> t_;
};

}  // namespace terrain::testing
