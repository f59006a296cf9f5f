// What PROJ can tell of a CRS from its WKT alone: its EPSG code, name, kind and unit, as a
// CrsInfo (the WKT itself included; nothing of heights). For the server built without GDAL
// (TERRAIN_SERVER_READERS=OFF), which reads an ESRI grid's .prj itself.
#pragma once

#include <string>

#include "terrain/crs_info.h"

namespace terrain::geo {

// epsg is 0 when PROJ is not at least 90% sure of one code. Throws FrameError when PROJ cannot
// read `wkt`.
[[nodiscard]] CrsInfo IdentifyCrs(const std::string& wkt);

}  // namespace terrain::geo
