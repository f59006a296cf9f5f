// ReadObj: a terrain mesh in Wavefront OBJ.
#pragma once

#include <string>

#include "terrain/tin_terrain.h"

namespace terrain {

// Reads `v x y z` vertices and `f` faces. Z is up: x and y are the plan position and z the
// height, taken as they are (no axis swap; many modelling tools export Y up and need
// "Z up" on export). Face corners are 1-based vertex indices, or negative ones counting back
// from the last vertex read so far, in the forms a, a/t, a//n and a/t/n (texture and normal
// indices are ignored); faces with more than 3 corners are fan-triangulated from their first
// corner. Everything else (vt, vn, g, o, s, usemtl, comments, ...) is skipped; a line ending
// in '\' continues on the next. surface_name is the first `o` name. No CRS. Throws LoadError
// naming the line for a malformed vertex or face, an index out of range, or a face with fewer
// than 3 corners; and for a file without faces.
[[nodiscard]] TinTerrain ReadObj(const std::string& path);

}  // namespace terrain
