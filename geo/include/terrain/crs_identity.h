// What PROJ can tell of a CRS from its WKT alone: its EPSG code, name, kind and unit. For the
// server built without GDAL (TERRAIN_SERVER_READERS=OFF), which reads an ESRI grid's .prj itself.
#pragma once

#include <string>

namespace terrain::geo {

struct CrsIdentity {
    int epsg = 0;  // 0: no EPSG code PROJ is at least 90% sure of
    std::string name;
    bool geographic = false;
    std::string horizontal_unit;  // "metre", "degree", ...
};

// Throws FrameError when PROJ cannot read `wkt`.
[[nodiscard]] CrsIdentity IdentifyCrs(const std::string& wkt);

}  // namespace terrain::geo
