// TinTerrain: an irregular triangle mesh read from a file (LandXML, OBJ, OGR), with its CRS.
#pragma once

#include <cstdint>
#include <string>

#include "terrain/crs_info.h"
#include "terrain/mesh_builder.h"

namespace terrain {

struct TinTerrain {
    // Points in the file's CRS (x east, y north, z height) and triangles as the file lists them
    // (either winding: BuildMesh fixes it); attributes empty.
    MeshInput mesh;
    CrsInfo crs;
    std::string source;            // the path read
    std::string surface_name;      // LandXML surface, OGR layer or OBJ object name; may be empty
    uint64_t invisible_faces = 0;  // LandXML faces marked i="1" (holes): not in the mesh
};

}  // namespace terrain
