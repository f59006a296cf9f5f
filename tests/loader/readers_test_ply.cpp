// The Stanford PLY reader: ascii and binary files written here, the dispatch, and the errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>

#include "readers_test_support.h"
#include "terrain/load_error.h"
#include "terrain/mesh_builder.h"
#include "terrain/ply_reader.h"
#include "terrain/terrain_reader.h"

namespace terrain {
namespace {

using Tri = std::array<uint32_t, 3>;

std::string PlyErrorOf(const std::string& name, const std::string& bytes) {
    return ErrorAfterPath(name, bytes, [](const std::string& path) { (void)(ReadPly(path)); });
}

// Appends `value` in little- or big-endian byte order.
template <typename T>
void Put(std::string& out, T value, bool big_endian = false) {
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    if ((std::endian::native == std::endian::big) != big_endian)
        std::reverse(bytes, bytes + sizeof(T));
    out.append(reinterpret_cast<const char*>(bytes), sizeof(T));
}

// A 10 m square of 2 triangles, then a quad east of it: 6 vertices, 3 faces, 4 triangles.
const std::vector<Tri> kStripTriangles = {{0, 1, 2}, {0, 2, 3}, {1, 4, 5}, {1, 5, 2}};

// The header of the strip in `format` with coordinates of type `coordinate`; extra vertex and
// face properties, and an edge element after the faces.
std::string StripHeader(const std::string& format, const std::string& coordinate) {
    std::string h = "ply\nformat " + format + " 1.0\n";
    h += "comment exported by a terrain tool\n";
    h += "obj_info survey 2024, z up\n";
    h += "element vertex 6\n";
    h += "property " + coordinate + " x\n";
    h += "property " + coordinate + " y\n";
    h += "property uchar red\n";
    h += "property " + coordinate + " z\n";
    h += "property float nx\nproperty float ny\nproperty float nz\n";
    h += "element face 3\n";
    h += "property list uchar int32 vertex_indices\n";
    h += "property uchar flags\n";
    h += "element edge 2\n";
    h += "property int vertex1\nproperty int vertex2\nproperty uchar red\n";
    h += "end_header\n";
    return h;
}

constexpr double kEast = 21530214.123456;  // not exact as a float
constexpr double kNorth = 6654321.654321;
const double kX[6] = {kEast, kEast + 10, kEast + 10, kEast, kEast + 20, kEast + 20};
const double kY[6] = {kNorth, kNorth, kNorth + 10, kNorth + 10, kNorth, kNorth + 10};
const double kZ[6] = {101.25, 102.5, 103.75, 104.125, 105.0625, 106.03125};

// The strip in binary (little- or big-endian): double coordinates, int32 indices, uchar counts.
std::string BinaryStrip(bool big_endian, bool with_edges = true) {
    std::string header =
        StripHeader(big_endian ? "binary_big_endian" : "binary_little_endian", "double");
    if (!with_edges)
        header.erase(header.find("element edge"),
                     header.find("end_header") - header.find("element edge"));
    std::string out = header;
    for (int i = 0; i < 6; ++i) {
        Put(out, kX[i], big_endian);
        Put(out, kY[i], big_endian);
        Put(out, static_cast<uint8_t>(200 + i), big_endian);
        Put(out, kZ[i], big_endian);
        Put(out, 0.0f, big_endian);
        Put(out, 0.0f, big_endian);
        Put(out, 1.0f, big_endian);
    }
    const std::vector<std::vector<int32_t>> faces = {{0, 1, 2}, {0, 2, 3}, {1, 4, 5, 2}};
    for (const auto& face : faces) {
        Put(out, static_cast<uint8_t>(face.size()), big_endian);
        for (int32_t v : face) Put(out, v, big_endian);
        Put(out, uint8_t{7}, big_endian);
    }
    if (with_edges)
        for (int32_t e = 0; e < 2; ++e) {
            Put(out, e, big_endian);
            Put(out, e + 1, big_endian);
            Put(out, uint8_t{255}, big_endian);
        }
    return out;
}

void ExpectStripMesh(const TinTerrain& tin) {
    ASSERT_EQ(tin.mesh.points.size(), 6u);
    EXPECT_EQ(tin.mesh.triangles, kStripTriangles);
    EXPECT_FALSE(tin.crs.known());
    EXPECT_TRUE(tin.surface_name.empty());
    const BuildResult built = BuildMesh(tin.mesh);
    ASSERT_TRUE(built.ok()) << built.message;
    EXPECT_EQ(built.mesh.triangle_count(), 4u);
    EXPECT_EQ(built.report.border_edges, 6u);
}

TEST(ReadPly, AsciiSquareAndQuadWithExtraPropertiesAndEdges) {
    const std::string path =
        WriteTemp("ply_ascii_strip.ply", StripHeader("ascii", "float") +
                                             "0 0 255 1 0 0 1\n"
                                             "10 0 128 2 0 0 1\r\n"
                                             "10 10 0 3 0 0 1\n"
                                             "\n"  // blank lines are skipped
                                             "0 10 7 4 0 0 1\n"
                                             "  20\t0 1 5 0 0 1\n"
                                             "20 10 2 6.5 0 0 1\n"
                                             "3 0 1 2 0\n"
                                             "3 0 2 3 1\n"
                                             "4 1 4 5 2 0\n"
                                             "0 1 255\n"
                                             "1 2 128");  // no newline at the end
    const TinTerrain tin = ReadPly(path);
    EXPECT_EQ(tin.source, path);
    ExpectStripMesh(tin);
    EXPECT_EQ(tin.mesh.points[5].x, 20.0);
    EXPECT_EQ(tin.mesh.points[5].y, 10.0);
    EXPECT_EQ(tin.mesh.points[5].z, 6.5);  // z is the height, not the uchar before it
    EXPECT_EQ(tin.mesh.points[1].z, 2.0);
}

TEST(ReadPly, BinaryLittleEndianKeepsDoubleEastingsExact) {
    const std::string path = WriteTemp("ply_binary_le.ply", BinaryStrip(false));
    const TinTerrain tin = ReadPly(path);
    ExpectStripMesh(tin);
    for (size_t i = 0; i < 6; ++i) {
        EXPECT_EQ(tin.mesh.points[i].x, kX[i]) << i;
        EXPECT_EQ(tin.mesh.points[i].y, kY[i]) << i;
        EXPECT_EQ(tin.mesh.points[i].z, kZ[i]) << i;
    }
    EXPECT_NE(static_cast<double>(static_cast<float>(kEast)), kEast);
}

TEST(ReadPly, BinaryBigEndian) {
    const TinTerrain tin = ReadPly(WriteTemp("ply_binary_be.ply", BinaryStrip(true)));
    ExpectStripMesh(tin);
    EXPECT_EQ(tin.mesh.points[4].x, kX[4]);
    EXPECT_EQ(tin.mesh.points[3].z, kZ[3]);
}

TEST(ReadPly, ScalarTypesSkippedListsAndElementsBeforeTheVertices) {
    // Faces before the vertices, a material element first, integer x and y, a texture-coordinate
    // list in each vertex, ushort counts and uint indices, big-endian.
    std::string file =
        "ply\r\n"
        "format binary_big_endian 1.0\r\n"
        "element material 1\r\n"
        "property uint8 ambient_red\r\n"
        "property list uint8 float32 spectrum\r\n"
        "element face 1\r\n"
        "property short region\r\n"
        "property list ushort uint vertex_index\r\n"
        "element vertex 3\r\n"
        "property int32 x\r\n"
        "property list uchar float texcoord\r\n"
        "property uint16 y\r\n"
        "property int8 quality\r\n"
        "property float32 z\r\n"
        "end_header\r\n";
    Put(file, uint8_t{9}, true);
    Put(file, uint8_t{2}, true);
    Put(file, 0.5f, true);
    Put(file, 0.25f, true);
    Put(file, int16_t{-3}, true);
    Put(file, uint16_t{3}, true);
    for (uint32_t v : {2u, 0u, 1u}) Put(file, v, true);
    const int32_t xs[3] = {-100000, 70000, -100000};
    const uint16_t ys[3] = {0, 0, 65535};
    const float zs[3] = {1.5f, -2.25f, 3.0f};
    for (int i = 0; i < 3; ++i) {
        Put(file, xs[i], true);
        Put(file, static_cast<uint8_t>(i), true);  // i texture coordinates
        for (int t = 0; t < i; ++t) Put(file, 0.125f, true);
        Put(file, ys[i], true);
        Put(file, int8_t{-1}, true);
        Put(file, zs[i], true);
    }
    const TinTerrain tin = ReadPly(WriteTemp("ply_types.ply", file));
    ASSERT_EQ(tin.mesh.points.size(), 3u);
    EXPECT_EQ(tin.mesh.points[0].x, -100000.0);
    EXPECT_EQ(tin.mesh.points[1].x, 70000.0);
    EXPECT_EQ(tin.mesh.points[2].y, 65535.0);
    EXPECT_EQ(tin.mesh.points[1].z, -2.25);
    EXPECT_EQ(tin.mesh.triangles, (std::vector<Tri>{{2, 0, 1}}));
    EXPECT_TRUE(BuildMesh(tin.mesh).ok());
}

TEST(ReadPly, DispatchByExtension) {
    const std::string path =
        WriteTemp("ply_dispatch.PLY",
                  "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
                  "property double z\nelement face 1\nproperty list uint8 uint32 vertex_indices\n"
                  "end_header\n0 0 1\n1 0 2\n0 1 3\n3 0 1 2\n");
    EXPECT_EQ(DetectTerrainFormat(path), TerrainFormat::kPly);
    const AnyTerrain any = ReadTerrain(path);
    EXPECT_EQ(any.format, TerrainFormat::kPly);
    EXPECT_EQ(any.source, path);
    EXPECT_EQ(any.mesh.triangles.size(), 1u);
    EXPECT_EQ(any.mesh.points[2].z, 3.0);
    EXPECT_STREQ(ToString(TerrainFormat::kPly), "PLY");
}

TEST(ReadPly, HeaderErrors) {
    const std::string v3 =
        "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
    const std::string f1 = "element face 1\nproperty list uchar int vertex_indices\n";
    const std::string data = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    const std::string ascii = "ply\nformat ascii 1.0\n";
    EXPECT_EQ(PlyErrorOf("ply_magic.ply", "plx\n" + ascii.substr(4) + v3 + f1 + "end_header\n"),
              ": not a PLY file (the first line is not 'ply')");
    EXPECT_EQ(PlyErrorOf("ply_empty.ply", ""), ": not a PLY file (the first line is not 'ply')");
    EXPECT_EQ(PlyErrorOf("ply_obj.ply", "v 0 0 0\nv 1 0 0\n"),
              ": not a PLY file (the first line is not 'ply')");
    EXPECT_EQ(PlyErrorOf("ply_format.ply",
                         "ply\nformat binary_middle_endian 1.0\n" + v3 + f1 + "end_header\n"),
              ":2: unknown format 'binary_middle_endian' (PLY has ascii, binary_little_endian "
              "and binary_big_endian)");
    EXPECT_EQ(PlyErrorOf("ply_version.ply", "ply\nformat ascii 2.0\nend_header\n"),
              ":2: format version '2.0' (only 1.0 is known)");
    EXPECT_EQ(PlyErrorOf("ply_no_format.ply", "ply\n" + v3 + f1 + "end_header\n" + data),
              ": the header has no 'format' line");
    EXPECT_EQ(PlyErrorOf("ply_no_end.ply", ascii + v3 + f1),
              ": the header ends without 'end_header' (after line 8)");
    EXPECT_EQ(
        PlyErrorOf("ply_no_z.ply", ascii +
                                       "element vertex 3\nproperty float x\nproperty float y\n"
                                       "property float height\n" +
                                       f1 + "end_header\n" + data),
        ":3: element 'vertex' has no property 'z'");
    EXPECT_EQ(PlyErrorOf("ply_no_list.ply",
                         ascii + v3 + "element face 1\nproperty list uchar int corners\n" +
                             "end_header\n" + data),
              ":7: element 'face' has no list property 'vertex_indices' (or 'vertex_index')");
    EXPECT_EQ(PlyErrorOf("ply_not_list.ply", ascii + v3 +
                                                 "element face 1\nproperty int vertex_indices\n" +
                                                 "end_header\n" + data),
              ":8: 'vertex_indices' is not a list");
    EXPECT_EQ(PlyErrorOf("ply_float_index.ply",
                         ascii + v3 + "element face 1\nproperty list uchar float vertex_indices\n" +
                             "end_header\n" + data),
              ":8: 'vertex_indices' needs integer count and index types");
    EXPECT_EQ(PlyErrorOf("ply_no_faces.ply", ascii + v3 + "end_header\n0 0 0\n1 0 0\n0 1 0\n"),
              ": no 'face' element in the header (a point cloud, not a mesh)");
    EXPECT_EQ(PlyErrorOf("ply_zero_faces.ply",
                         ascii + v3 + "element face 0\nproperty list uchar int vertex_indices\n" +
                             "end_header\n0 0 0\n1 0 0\n0 1 0\n"),
              ": no faces in the file");
    EXPECT_EQ(
        PlyErrorOf("ply_type.ply", ascii +
                                       "element vertex 3\nproperty float x\nproperty float y\n"
                                       "property int64 z\n" +
                                       f1 + "end_header\n" + data),
        ":6: unknown property type 'int64'");
    EXPECT_EQ(PlyErrorOf("ply_keyword.ply", ascii + v3 + "elements face 1\nend_header\n"),
              ":7: 'elements' is not a PLY header keyword");
    EXPECT_EQ(PlyErrorOf("ply_orphan.ply", ascii + "property float x\nend_header\n"),
              ":3: 'property' before any 'element'");
    // Counts no file this short could hold, checked before anything is allocated.
    EXPECT_EQ(PlyErrorOf("ply_many_faces.ply",
                         ascii + v3 +
                             "element face 1000000\n"
                             "property list uchar int vertex_indices\nend_header\n" +
                             data),
              ":7: element 'face' declares 1000000 entries, more than the file can hold "
              "(26 bytes of data, room for at most 4)");
    std::string binary =
        "ply\nformat binary_little_endian 1.0\nelement vertex 5000000000\n"
        "property double x\nproperty double y\nproperty double z\n" +
        f1 + "end_header\n";
    binary += std::string(100, '\0');
    EXPECT_EQ(PlyErrorOf("ply_many_vertices.ply", binary),
              ":3: element 'vertex' declares 5000000000 entries, more than 2^32 - 1");
    binary.replace(binary.find("5000000000"), 10, "3000000000");
    EXPECT_EQ(PlyErrorOf("ply_many_vertices.ply", binary),
              ":3: element 'vertex' declares 3000000000 entries, more than the file can hold "
              "(100 bytes of data, room for at most 4)");
    try {
        (void)ReadPly("/nonexistent/mesh.ply");
        ADD_FAILURE();
    } catch (const LoadError& e) {
        EXPECT_STREQ(e.what(), "/nonexistent/mesh.ply: cannot open the file");
    }
}

TEST(ReadPly, AsciiDataErrorsNameTheLine) {
    const std::string header =
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
        "property float z\nelement face 2\nproperty list uchar int vertex_indices\n"
        "end_header\n";                                     // 9 lines
    const std::string v4 = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n";  // lines 10 to 13
    const std::string f2 = "3 0 1 2\n3 0 2 3\n";
    EXPECT_EQ(PlyErrorOf("ply_range.ply", header + v4 + "3 0 1 2\n3 0 2 9\n"),
              ":15: face 1: vertex index 9 is out of range (the file has 4 vertices)");
    EXPECT_EQ(PlyErrorOf("ply_negative.ply", header + v4 + "3 0 1 -1\n3 0 2 3\n"),
              ":14: face 0: vertex index -1 is out of range (the file has 4 vertices)");
    EXPECT_EQ(PlyErrorOf("ply_ends.ply", header + v4 + "3 0 1 2\n"),
              ":14: face 1: the file ends early (the header declares 2 'face' elements)");
    EXPECT_EQ(PlyErrorOf("ply_ends_vertex.ply", header + "0 0 0\n1 0 0\n1 1 0\n3 0 1 2 3 0 1 2\n"),
              ":13: vertex 3: more values than the header declares (the first extra is '2')");
    EXPECT_EQ(PlyErrorOf("ply_short_list.ply", header + v4 + "3 0 1 2\n4 0 2 3\n"),
              ":15: face 1: the line ends inside list 'vertex_indices' (it has 3 of its 4 "
              "values)");
    EXPECT_EQ(PlyErrorOf("ply_short_vertex.ply", header + "0 0 0\n1 0\n1 1 0\n0 1 0\n" + f2),
              ":11: vertex 1: the line ends before property 'z'");
    EXPECT_EQ(PlyErrorOf("ply_two.ply", header + v4 + "3 0 1 2\n2 0 2\n"),
              ":15: face 1: a face needs 3 vertices, this one has 2");
    EXPECT_EQ(PlyErrorOf("ply_nan.ply", header + "0 0 0\n1 nan 0\n1 1 0\n0 1 0\n" + f2),
              ":11: vertex 1: 'nan' is not a finite number ('y')");
    EXPECT_EQ(PlyErrorOf("ply_comma.ply", header + "0 0 0\n1 0,5 0\n1 1 0\n0 1 0\n" + f2),
              ":11: vertex 1: '0,5' is not a number ('y')");
    EXPECT_EQ(PlyErrorOf("ply_fraction.ply", header + v4 + "3 0 1 2\n3 0 2.5 3\n"),
              ":15: face 1: '2.5' is not a vertex index");
    EXPECT_EQ(PlyErrorOf("ply_count.ply", header + v4 + "3 0 1 2\n-3 0 2 3\n"),
              ":15: face 1: '-3' is not a count for list 'vertex_indices'");
}

TEST(ReadPly, BinaryDataErrorsNameTheElement) {
    // Without the edges, the faces end the file: their last bytes can go without the header's
    // counts becoming impossible.
    const std::string strip = BinaryStrip(false, false);
    EXPECT_EQ(PlyErrorOf("ply_truncated.ply", strip.substr(0, strip.size() - 6)),
              ": face 2: the file ends early (the header declares 3 'face' elements)");
    EXPECT_EQ(PlyErrorOf("ply_truncated_count.ply", strip.substr(0, strip.size() - 18)),
              ": face 2: the file ends early (the header declares 3 'face' elements)");
    std::string range = strip;
    // The last face's third index (of 1 4 5 2), 4 + 1 + 4 bytes from the end.
    const size_t at = range.size() - 9;
    std::string index;
    Put(index, int32_t{6});
    range.replace(at, 4, index);
    EXPECT_EQ(PlyErrorOf("ply_binary_range.ply", range),
              ": face 2: vertex index 6 is out of range (the file has 6 vertices)");
    // A NaN height in vertex 4.
    std::string nan = BinaryStrip(false);
    std::string bytes;
    Put(bytes, std::numeric_limits<double>::quiet_NaN());
    const size_t vertex4_z = nan.find("end_header\n") + 11 + 4 * 37 + 17;
    nan.replace(vertex4_z, 8, bytes);
    EXPECT_EQ(PlyErrorOf("ply_binary_nan.ply", nan), ": vertex 4: 'z' is not a finite number");
}

// Every prefix of the files and random byte changes: each either reads or throws LoadError.
TEST(ReadPly, DamagedFilesThrowLoadErrorOnly) {
    const std::string path = ::testing::TempDir() + "ply_damaged.ply";
    const auto survive = [&](const std::string& bytes) {
        WriteTemp("ply_damaged.ply", bytes);
        try {
            (void)ReadPly(path);
        } catch (const LoadError&) {
        }
    };
    const std::string ascii = StripHeader("ascii", "float") +
                              "0 0 255 1 0 0 1\n10 0 128 2 0 0 1\n10 10 0 3 0 0 1\n"
                              "0 10 7 4 0 0 1\n20 0 1 5 0 0 1\n20 10 2 6 0 0 1\n"
                              "3 0 1 2 0\n3 0 2 3 1\n4 1 4 5 2 0\n0 1 255\n1 2 128\n";
    std::mt19937 random(20240611);
    for (const std::string& file : {BinaryStrip(false), BinaryStrip(true), ascii}) {
        for (size_t n = 0; n <= file.size(); ++n) survive(file.substr(0, n));
        std::uniform_int_distribution<size_t> position(0, file.size() - 1);
        std::uniform_int_distribution<int> byte(0, 255);
        for (int k = 0; k < 400; ++k) {
            std::string damaged = file;
            for (int changes = 1 + k % 3; changes > 0; --changes)
                damaged[position(random)] = static_cast<char>(byte(random));
            survive(damaged);
        }
    }
}

}  // namespace
}  // namespace terrain
