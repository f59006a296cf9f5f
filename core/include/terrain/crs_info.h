// CrsInfo: what a terrain's source says about its plan coordinates and its height values. One
// struct from the readers (the file's CRS) through the pack's manifest (PackMetadata::crs) to
// the server (GetTerrainInfo); geo::IdentifyCrs fills it from WKT alone.
#pragma once

#include <string>

namespace terrain {

// The readers never reproject: points stay in the file's CRS. Plan coordinates are always
// x = easting (or longitude), y = northing (or latitude), whatever axis order the CRS's
// definition declares (EPSG:4326 and EPSG:3875, for example, list northing/latitude first).
struct CrsInfo {
    std::string wkt;              // WKT2 (2019) of the CRS; empty when the file has none
    int epsg = 0;                 // EPSG code, stated or identified; 0 when unknown
    std::string name;             // e.g. "WGS 84", "ETRS89 / GK21FIN"
    bool geographic = false;      // x, y are longitude and latitude
    std::string horizontal_unit;  // unit of x and y: "degree", "metre", ...
    std::string vertical_unit;    // unit of heights as the file states it ("m", "meter"), or ""
    // The heights' datum as the file states it (a compound CRS's vertical part, "ellipsoidal
    // (DATUM)" for a geographic 3D CRS, a format's own: SRTM HGT and DTED are EGM96), or "".
    std::string vertical_datum;
    // Heights were computed as stored * scale + offset (a raster band's scale and offset). The
    // readers have already applied them; they are recorded for the record.
    double scale = 1, offset = 0;

    [[nodiscard]] bool known() const { return epsg != 0 || !wkt.empty(); }
};

}  // namespace terrain
