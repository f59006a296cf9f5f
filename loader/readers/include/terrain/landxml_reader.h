// ReadLandXml: a TIN surface of a LandXML 1.x file.
#pragma once

#include <string>

#include "terrain/tin_terrain.h"

namespace terrain {

// Reads <Surface><Definition surfType="TIN"><Pnts><P id="..">N E Z</P>...</Pnts>
// <Faces><F>id id id</F>...</Faces> of the surface named `surface`, or of the first TIN surface
// when `surface` is empty. Points are written northing first: x = E, y = N, z = Z, parsed as
// doubles (locale-independent, so 21,531,306.123 m eastings stay exact). Faces name <P id>
// values; faces with i="1" are invisible (holes): skipped and counted; faces with more than 3
// ids are fan-triangulated. A <P> without an id gets its 1-based position in <Pnts>.
// CRS from <CoordinateSystem epsgCode | ogcWktCode | name>, units from <Units>. Streams the file
// through expat, which decodes UTF-8, UTF-16, ISO-8859-1 and US-ASCII itself; element names
// may carry a namespace prefix. Throws LoadError naming the line for malformed XML, a bad
// number, a duplicate point id, a face with fewer than 3 ids or an unknown point id; and for a
// file without the surface (listing the surfaces it has) or one with no visible face.
[[nodiscard]] TinTerrain ReadLandXml(const std::string& path, const std::string& surface = "");

}  // namespace terrain
