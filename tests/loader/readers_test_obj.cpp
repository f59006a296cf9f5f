// The Wavefront OBJ reader: hand-written files, every index form, and the errors by line.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>

#include "readers_test_support.h"
#include "terrain/load_error.h"
#include "terrain/mesh_builder.h"
#include "terrain/obj_reader.h"

namespace terrain {
namespace {

using Tri = std::array<uint32_t, 3>;

std::string ObjErrorOf(const std::string& name, const std::string& text) {
    return ErrorAfterPath(name, text, [](const std::string& path) { (void)(ReadObj(path)); });
}

TEST(ReadObj, SquareOfTwoTriangles) {
    const std::string path = WriteTemp("square.obj",
                                       "# a 10 m square, z up\n"
                                       "o ground patch\n"
                                       "v 0 0 1\n"
                                       "v 10 0 2\n"
                                       "v 10 10 3\n"
                                       "v 0 10 4\n"
                                       "f 1 2 3\n"
                                       "f 1 3 4\n");
    const TinTerrain tin = ReadObj(path);
    EXPECT_EQ(tin.source, path);
    EXPECT_EQ(tin.surface_name, "ground patch");
    ASSERT_EQ(tin.mesh.points.size(), 4u);
    EXPECT_EQ(tin.mesh.points[2].x, 10.0);
    EXPECT_EQ(tin.mesh.points[2].y, 10.0);
    EXPECT_EQ(tin.mesh.points[2].z, 3.0);  // z is the height
    EXPECT_EQ(tin.mesh.triangles, (std::vector<Tri>{{0, 1, 2}, {0, 2, 3}}));
    EXPECT_FALSE(tin.crs.known());
    const BuildResult built = BuildMesh(tin.mesh);
    ASSERT_TRUE(built.ok()) << built.message;
    EXPECT_EQ(built.report.border_edges, 4u);
}

TEST(ReadObj, QuadFacesNegativeIndicesSlashFormsAndContinuations) {
    // A 2 x 1-cell strip: a quad in a/b/c form, then a quad with relative indices in a//c form.
    const std::string path = WriteTemp("forms.obj",
                                       "mtllib terrain.mtl\r\n"
                                       "v 0 0 0\r\n"
                                       "v 1 0 0.5 1.0\r\n"  // a w component: ignored
                                       "v 1 1 1\n"
                                       "v 0 1 0.25 0.1 0.2 0.3\n"  // vertex colours: ignored
                                       "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                                       "vn 0 0 1\n"
                                       "g cells\ns off\nusemtl grass\n"
                                       "f 1/1/1 2/2/1 3/3/1 4/4/1\n"
                                       "v 2 0 +1e0\n"
                                       "v 2 1 2\n"
                                       "f -5//1 -2//1 \\\n"
                                       "  -1//1 -4//1\n"
                                       "f 1/1 2/2 3/3\n");
    const TinTerrain tin = ReadObj(path);
    ASSERT_EQ(tin.mesh.points.size(), 6u);
    EXPECT_EQ(tin.mesh.points[4].z, 1.0);
    EXPECT_EQ(tin.mesh.triangles,
              (std::vector<Tri>{{0, 1, 2}, {0, 2, 3}, {1, 4, 5}, {1, 5, 2}, {0, 1, 2}}));
    EXPECT_TRUE(tin.surface_name.empty());
    // The last face repeats the first: BuildMesh names the conflict (non-manifold edges).
    MeshInput strip = tin.mesh;
    strip.triangles.pop_back();
    const BuildResult built = BuildMesh(strip);
    ASSERT_TRUE(built.ok()) << built.message;
    size_t neighbours = 0;
    for (TriangleId t = 0; t < built.mesh.triangle_count(); ++t)
        for (TriangleId n : built.mesh.neighbors(t)) neighbours += n != kNoTriangle;
    EXPECT_EQ(neighbours, 2u * 3);  // 3 interior edges in the strip of 4 triangles
}

TEST(ReadObj, ForwardReferencesResolveAtTheEnd) {
    const TinTerrain tin =
        ReadObj(WriteTemp("forward.obj", "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"));
    EXPECT_EQ(tin.mesh.triangles, (std::vector<Tri>{{0, 1, 2}}));
}

TEST(ReadObj, ErrorsNameTheLine) {
    const std::string v3 = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    EXPECT_EQ(ObjErrorOf("zero.obj", v3 + "f 0 1 2\n"),
              ":4: vertex index 0 (OBJ indices start at 1)");
    EXPECT_EQ(ObjErrorOf("range.obj", v3 + "f 1 2 3\nf 1 2 7\n"),
              ":5: vertex index 7 is out of range (the file has 3 vertices)");
    EXPECT_EQ(ObjErrorOf("relative.obj", v3 + "f -1 -2 -4\n"),
              ":4: relative vertex index -4 goes before the first vertex (3 read so far)");
    EXPECT_EQ(ObjErrorOf("two.obj", v3 + "# a comment\nf 1 2\n"),
              ":5: a face needs 3 corners, this one has 2");
    EXPECT_EQ(ObjErrorOf("word.obj", v3 + "f 1 two 3\n"), ":4: 'two' is not a vertex index");
    EXPECT_EQ(ObjErrorOf("slash.obj", v3 + "f 1 /2 3\n"), ":4: '/2' is not a vertex index");
    EXPECT_EQ(ObjErrorOf("short_v.obj", "v 1 2\n"), ":1: 'v' needs x y z");
    EXPECT_EQ(ObjErrorOf("comma.obj", "v 1 2,5 3\n"), ":1: '2,5' is not a finite number");
    EXPECT_EQ(ObjErrorOf("nan.obj", "v 1 nan 3\n"), ":1: 'nan' is not a finite number");
    EXPECT_EQ(ObjErrorOf("no_faces.obj", v3), ": no faces in the file");
    EXPECT_EQ(ObjErrorOf("empty.obj", ""), ": no faces in the file");
    EXPECT_EQ(ObjErrorOf("huge.obj", v3 + "f 1 2 99999999999999999999\n"),
              ":4: '99999999999999999999' is not a vertex index");
    try {
        (void)ReadObj("/nonexistent/mesh.obj");
        ADD_FAILURE();
    } catch (const LoadError& e) {
        EXPECT_STREQ(e.what(), "/nonexistent/mesh.obj: cannot open the file");
    }
}

}  // namespace
}  // namespace terrain
