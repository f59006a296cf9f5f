// libFuzzer target: the project's own TIN parsers (LandXML through expat, OBJ, PLY in its ASCII
// and binary forms) on arbitrary bytes, then BuildMesh on whatever they accept. The first byte
// picks the reader. A reader may fail only with LoadError, BuildMesh only with a status: any
// other exception escapes to libFuzzer and counts as a crash.
#include <cstdint>
#include <string_view>

#include "fuzz_support.h"
#include "terrain/landxml_reader.h"
#include "terrain/load_error.h"
#include "terrain/mesh_builder.h"
#include "terrain/obj_reader.h"
#include "terrain/ply_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace terrain;
    if (size < 1) return 0;
    const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
    TinTerrain tin;
    try {
        switch (data[0] % 3) {
            case 0:
                tin = ReadLandXml(fuzz::WriteInput("input.xml", bytes));
                break;
            case 1:
                tin = ReadObj(fuzz::WriteInput("input.obj", bytes));
                break;
            default:
                tin = ReadPly(fuzz::WriteInput("input.ply", bytes));
                break;
        }
    } catch (const LoadError&) {
        return 0;  // a clear error: what the reader is for
    }
    const BuildResult built = BuildMesh(tin.mesh);
    if (built.ok() && built.mesh.surface_triangle_count() == 0) fuzz::Fault();
    return 0;
}
