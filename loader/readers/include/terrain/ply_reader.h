// ReadPly: a terrain mesh in Stanford PLY (ascii, binary little- or big-endian).
#pragma once

#include <string>

#include "terrain/tin_terrain.h"

namespace terrain {

// Reads `format ascii 1.0`, `format binary_little_endian 1.0` and `format binary_big_endian
// 1.0`: the x, y and z properties of the `vertex` element, of any scalar type (char/int8,
// uchar/uint8, short/int16, ushort/uint16, int/int32, uint/uint32, float/float32,
// double/float64), as doubles (so double coordinates, eastings over 2e7 m included, stay
// exact), and the `face` element's list `vertex_indices` (or `vertex_index`) of 0-based vertex
// indices, with integer count and index types. Z is up: x and y are the plan position and z the
// height, taken as they are (no axis swap; tools that export Y up need "Z up" on export). Faces
// with more than 3 corners are fan-triangulated from their first corner. Other properties
// (normals, colours, texture lists, ...) and other elements (edge, material, ...), before or
// after the vertices and faces, are skipped; `comment` and `obj_info` lines are ignored. In
// ascii each element is one line (blank lines are skipped). No surface name, no CRS.
//
// Throws LoadError naming the file, then the header line, or in the data the element (numbered
// from 0, as PLY's indices are: "face 17") and in ascii its line, for: a file that does not
// start with "ply", an unknown format or property type, a header without end_header, without
// the vertex x, y or z or without the face list; counts the file is too short to hold (checked
// before anything is allocated); a malformed or non-finite value, a face with fewer than 3
// corners, a vertex index out of range; a file that ends early; and a file without faces.
[[nodiscard]] TinTerrain ReadPly(const std::string& path);

}  // namespace terrain
