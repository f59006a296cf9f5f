// ReadOgrTin: a triangulated surface from an OGR vector dataset (GeoPackage, FlatGeobuf, ...).
#pragma once

#include <string>

#include "terrain/tin_terrain.h"

namespace terrain {

// Reads every feature of layer `layer` (the first layer when empty). Geometries may be TIN,
// POLYHEDRALSURFACE (of triangles), TRIANGLE or Polygon with a 4-point closed exterior ring
// (3 points unclosed also), all with Z, or multi-geometries and collections of these; null
// geometries are skipped. Corners with exactly equal x, y, z become one point, so that
// BuildMesh sees the shared edges. CRS from the layer's spatial reference. Throws LoadError
// naming the layer and feature for a geometry without Z, another geometry type, or a polygon
// that is not a triangle (holes, more corners); and for a missing layer (listing the layers)
// or a layer without triangles.
[[nodiscard]] TinTerrain ReadOgrTin(const std::string& path, const std::string& layer = "");

}  // namespace terrain
