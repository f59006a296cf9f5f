// The LandXML reader on the two real survey TINs (Finland, Sweden) and on small files written
// here to reach every error.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <iostream>

#include "gdal_grid.h"
#include "readers_test_support.h"
#include "terrain/landxml_reader.h"
#include "terrain/load_error.h"
#include "terrain/mesh_builder.h"

namespace terrain {
namespace {

using testing::SharedTerrain;

const std::string kFinnish = "tin/InfraModel_M3_Terrain.mm.xml";
const std::string kSwedish = "tin/qgis-landxml_3D_modell_underlag_skyfall_20230915.xml";

Bounds Extent(const std::vector<Vec3>& points, double& z_min, double& z_max) {
    Bounds b{INFINITY, INFINITY, -INFINITY, -INFINITY};
    z_min = INFINITY;
    z_max = -INFINITY;
    for (const Vec3& p : points) {
        b.min_x = std::min(b.min_x, p.x);
        b.max_x = std::max(b.max_x, p.x);
        b.min_y = std::min(b.min_y, p.y);
        b.max_y = std::max(b.max_y, p.y);
        z_min = std::min(z_min, p.z);
        z_max = std::max(z_max, p.z);
    }
    return b;
}

void PrintRepairs(const std::string& name, const BuildResult& built) {
    const BuildReport& r = built.report;
    std::cout << "[ BuildMesh ] " << name << ": " << built.mesh.triangle_count() << " triangles, "
              << built.mesh.vertex_count() << " vertices; merged_duplicate_points "
              << r.merged_duplicate_points << ", removed_degenerate " << r.removed_degenerate
              << ", flipped_orientation " << r.flipped_orientation << ", unused_points "
              << r.unused_points << ", border_edges " << r.border_edges << ", components "
              << r.components << "\n";
    ::testing::Test::RecordProperty(name + "_flipped", int(r.flipped_orientation));
    ::testing::Test::RecordProperty(name + "_degenerate", int(r.removed_degenerate));
}

// Every mesh vertex's height is float(z) of the parsed point at its plan position (found
// through the input triangle each mesh triangle came from).
void ExpectMeshHeightsAreTheParsedHeights(const MeshInput& input, const BuildResult& built) {
    const TriangleMesh& mesh = built.mesh;
    ASSERT_EQ(built.report.input_triangle.size(), mesh.triangle_count());
    size_t checked = 0;
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t) {
        const auto& source = input.triangles[built.report.input_triangle[t]];
        for (int i = 0; i < 3; ++i) {
            const MeshVertex& v = mesh.vertex(mesh.triangle(t)[size_t(i)]);
            bool found = false;
            for (uint32_t p : source) {
                const Vec3& q = input.points[p];
                if (mesh.frame().Snap({q.x, q.y}) == v.xy) {
                    ASSERT_EQ(v.z, static_cast<float>(q.z)) << "triangle " << t;
                    found = true;
                }
            }
            ASSERT_TRUE(found) << "triangle " << t << " corner " << i;
            ++checked;
        }
    }
    EXPECT_EQ(checked, 3u * mesh.triangle_count());
}

TEST(ReadLandXml, FinnishInfraModelTerrain) {
    const std::string path = SharedTerrain(kFinnish);
    const TinTerrain tin = ReadLandXml(path);
    EXPECT_EQ(tin.source, path);
    EXPECT_EQ(tin.surface_name, "M3_Terrain - Terrain");
    EXPECT_EQ(tin.mesh.points.size(), 19872u);
    EXPECT_EQ(tin.mesh.triangles.size(), 36067u);
    EXPECT_EQ(tin.invisible_faces, 0u);
    EXPECT_TRUE(tin.mesh.attributes.empty());
    EXPECT_EQ(tin.crs.epsg, 3875);
    EXPECT_TRUE(Contains(tin.crs.name, "GK21")) << tin.crs.name;
    EXPECT_TRUE(Contains(tin.crs.wkt, "GK21")) << tin.crs.wkt;
    EXPECT_FALSE(tin.crs.geographic);
    EXPECT_EQ(tin.crs.horizontal_unit, "metre");
    EXPECT_EQ(tin.crs.vertical_unit, "meter");  // <Metric elevationUnit="meter">

    // <P id="1">6783186.168000 21531281.582000 20.507000</P>: northing first, parsed exactly.
    EXPECT_EQ(tin.mesh.points[0].x, 21531281.582);
    EXPECT_EQ(tin.mesh.points[0].y, 6783186.168);
    EXPECT_EQ(tin.mesh.points[0].z, 20.507);
    // The extremes, as the file writes them (the README rounds them: 21 530 214..21 531 306,
    // 14.82..22.82, though the highest point is 22.814773).
    double z_min = 0, z_max = 0;
    const Bounds b = Extent(tin.mesh.points, z_min, z_max);
    EXPECT_EQ(b.min_x, 21530213.801398);
    EXPECT_EQ(b.max_x, 21531306.207);
    EXPECT_EQ(b.min_y, 6782503.630674);
    EXPECT_EQ(b.max_y, 6783189.088592);
    EXPECT_EQ(z_min, 14.817);
    EXPECT_EQ(z_max, 22.814773);
    const BuildResult built = BuildMesh(tin.mesh);
    ASSERT_TRUE(built.ok()) << built.message;
    PrintRepairs("finnish", built);
    EXPECT_EQ(built.mesh.triangle_count() + built.report.removed_degenerate, 36067u);
    ExpectMeshHeightsAreTheParsedHeights(tin.mesh, built);
}

TEST(ReadLandXml, SwedishCivil3dSurfaceSkipsItsInvisibleFaces) {
    const std::string path = SharedTerrain(kSwedish);
    const TinTerrain tin = ReadLandXml(path);
    EXPECT_EQ(tin.surface_name, "Underlag skyfall");
    EXPECT_EQ(tin.mesh.points.size(), 3330u);
    EXPECT_EQ(tin.invisible_faces, 161u);
    EXPECT_EQ(tin.mesh.triangles.size(), 6609u - 161u);
    EXPECT_EQ(tin.crs.epsg, 3007);
    EXPECT_TRUE(Contains(tin.crs.name, "SWEREF99 12 00")) << tin.crs.name;
    // The last <P> (ids skip some numbers): <P id="3333">6407662.942195641808
    // 155842.573565105733 88.</P>.
    EXPECT_EQ(tin.mesh.points[3329].x, 155842.573565105733);
    EXPECT_EQ(tin.mesh.points[3329].y, 6407662.942195641808);
    EXPECT_EQ(tin.mesh.points[3329].z, 88.0);
    double z_min = 0, z_max = 0;
    const Bounds b = Extent(tin.mesh.points, z_min, z_max);
    EXPECT_EQ(b.min_x, 155551.313630998251);
    EXPECT_EQ(b.max_x, 156124.237461950688);
    EXPECT_EQ(b.min_y, 6407243.751221075654);
    EXPECT_EQ(b.max_y, 6407800.678363344632);
    EXPECT_EQ(z_min, 71.0);
    EXPECT_EQ(z_max, 105.0);

    const BuildResult built = BuildMesh(tin.mesh);
    ASSERT_TRUE(built.ok()) << built.message;
    PrintRepairs("swedish", built);
    ExpectMeshHeightsAreTheParsedHeights(tin.mesh, built);

    // By name too; a missing name lists the surfaces there are.
    EXPECT_EQ(ReadLandXml(path, "Underlag skyfall").mesh.triangles.size(), 6448u);
    const std::string message = LoadErrorOf([&] { (void)ReadLandXml(path, "Ground"); });
    EXPECT_TRUE(Contains(message, "no surface named 'Ground' (surfaces: 'Underlag skyfall')"))
        << message;
}

// A small LandXML file: a namespace prefix, ISO-8859-1, a grid surface before the TIN, a
// quad face, an invisible face, a CRS from its WKT only.
std::string SmallLandXml(const std::string& faces, const std::string& extra_points = "") {
    return "<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\n"                                 // 1
           "<lx:LandXML xmlns:lx=\"http://www.landxml.org/schema/LandXML-1.2\">\n"             // 2
           "<lx:Units><lx:Metric linearUnit=\"meter\"/></lx:Units>\n"                          // 3
           "<lx:Surfaces>\n"                                                                   // 4
           "<lx:Surface name=\"Rutn\xe4t\"><lx:Definition surfType=\"grid\"/></lx:Surface>\n"  // 5
           "<lx:Surface name=\"Mark\">\n"                                                      // 6
           "<lx:Definition surfType=\"TIN\">\n"                                                // 7
           "<lx:Pnts>\n"                                                                       // 8
           "<lx:P id=\"10\">100 200 1.5</lx:P>\n"                                              // 9
           "<lx:P id=\"20\">  100\t210 +2.5 </lx:P>\n"                                         // 10
           "<lx:P id=\"30\">110 210 3.5e0</lx:P>\n"                                            // 11
           "<lx:P id=\"40\">110 200 4.</lx:P>\n" +                                             // 12
           extra_points +
           "</lx:Pnts>\n"
           "<lx:Faces>\n" +
           faces +
           "</lx:Faces>\n"
           "</lx:Definition>\n"
           "</lx:Surface>\n"
           "</lx:Surfaces>\n"
           "</lx:LandXML>\n";
}

TEST(ReadLandXml, SmallFileWithPrefixesQuadAndInvisibleFaces) {
    const std::string path = WriteTemp(
        "small.xml", SmallLandXml("<lx:F>10 20 30 40</lx:F>\n<lx:F i=\"1\">10 20 30</lx:F>\n"));
    const TinTerrain tin = ReadLandXml(path);
    EXPECT_EQ(tin.surface_name, "Mark");  // the first TIN, not the grid before it
    ASSERT_EQ(tin.mesh.points.size(), 4u);
    EXPECT_EQ(tin.mesh.points[1].x, 210.0);
    EXPECT_EQ(tin.mesh.points[1].y, 100.0);
    EXPECT_EQ(tin.mesh.points[1].z, 2.5);
    EXPECT_EQ(tin.mesh.points[3].z, 4.0);
    ASSERT_EQ(tin.mesh.triangles.size(), 2u);  // the quad, fanned
    EXPECT_EQ(tin.mesh.triangles[0], (std::array<uint32_t, 3>{0, 1, 2}));
    EXPECT_EQ(tin.mesh.triangles[1], (std::array<uint32_t, 3>{0, 2, 3}));
    EXPECT_EQ(tin.invisible_faces, 1u);
    EXPECT_FALSE(tin.crs.known());
    EXPECT_EQ(tin.crs.horizontal_unit, "meter");
    const BuildResult built = BuildMesh(tin.mesh);
    ASSERT_TRUE(built.ok()) << built.message;

    // The grid surface by name (its name decoded from ISO-8859-1 to UTF-8) is not a TIN.
    const std::string message = LoadErrorOf([&] { (void)ReadLandXml(path, "Rutn\xc3\xa4t"); });
    EXPECT_TRUE(Contains(message, "is a grid surface, not a TIN")) << message;
}

TEST(ReadLandXml, CrsFromOgcWktWhenThereIsNoEpsgCode) {
    std::string text = SmallLandXml("<lx:F>10 20 30</lx:F>\n");
    // WGS 84 / UTM zone 33N without its AUTHORITY nodes: the code is identified, not read.
    const std::string wkt =
        "PROJCS[&quot;WGS 84 / UTM zone 33N&quot;,GEOGCS[&quot;WGS 84&quot;,DATUM[&quot;"
        "WGS_1984&quot;,SPHEROID[&quot;WGS 84&quot;,6378137,298.257223563]],PRIMEM[&quot;"
        "Greenwich&quot;,0],UNIT[&quot;degree&quot;,0.0174532925199433]],PROJECTION[&quot;"
        "Transverse_Mercator&quot;],PARAMETER[&quot;latitude_of_origin&quot;,0],PARAMETER[&quot;"
        "central_meridian&quot;,15],PARAMETER[&quot;scale_factor&quot;,0.9996],PARAMETER[&quot;"
        "false_easting&quot;,500000],PARAMETER[&quot;false_northing&quot;,0],UNIT[&quot;metre&quot;"
        ",1]]";
    text.insert(text.find("<lx:Units>"),
                "<lx:CoordinateSystem name=\"UTM33\" ogcWktCode=\"" + wkt + "\"/>\n");
    const TinTerrain tin = ReadLandXml(WriteTemp("wkt.xml", text));
    EXPECT_TRUE(Contains(tin.crs.wkt, "UTM zone 33N")) << tin.crs.wkt;
    EXPECT_EQ(tin.crs.epsg, 32633);
    EXPECT_EQ(tin.crs.horizontal_unit, "metre");
}

TEST(ReadLandXml, MalformedXmlNamesTheLine) {
    std::string text = SmallLandXml("<lx:F>10 20 30</lx:F>\n");
    text.replace(text.find("<lx:P id=\"30\">"), 14, "<lx:P id=\"30\"");  // line 11
    const std::string path = WriteTemp("malformed.xml", text);
    const std::string message = LoadErrorOf([&] { (void)ReadLandXml(path); });
    EXPECT_TRUE(Contains(message, path + ":11: malformed XML")) << message;

    // Cut off in the middle of the real Finnish file: an error, not a partial surface.
    std::ifstream in(SharedTerrain(kFinnish), std::ios::binary);
    std::string head(1 << 20, '\0');
    in.read(head.data(), std::streamsize(head.size()));
    const std::string cut = WriteTemp("cut.xml", head);
    EXPECT_TRUE(Contains(LoadErrorOf([&] { (void)ReadLandXml(cut); }), "malformed XML"));
    const std::string empty = WriteTemp("empty.xml", "");
    EXPECT_TRUE(Contains(LoadErrorOf([&] { (void)ReadLandXml(empty); }), "malformed XML"));
}

TEST(ReadLandXml, UnknownPointIdNamesTheLineAndTheId) {
    const std::string path =
        WriteTemp("unknown_id.xml", SmallLandXml("<lx:F>10 20 30</lx:F>\n<lx:F>10 99 30</lx:F>\n"));
    const std::string message = LoadErrorOf([&] { (void)ReadLandXml(path); });
    // Line 16: the second face (after 12 point lines, </Pnts>, <Faces> and the first face).
    EXPECT_TRUE(Contains(message, path + ":16: <F>: point id 99 is not a <P> of surface 'Mark'"))
        << message;
}

TEST(ReadLandXml, BadFacesAndPointsNameTheLine) {
    std::string message = LoadErrorOf([] {
        (void)ReadLandXml(WriteTemp("short_face.xml", SmallLandXml("<lx:F>10 20</lx:F>\n")));
    });
    EXPECT_TRUE(Contains(message, ":15: <F>: a face needs 3 point ids, this one has 2")) << message;
    message = LoadErrorOf([] {
        (void)ReadLandXml(WriteTemp("bad_id.xml", SmallLandXml("<lx:F>10 2x 30</lx:F>\n")));
    });
    EXPECT_TRUE(Contains(message, ":15: <F>: '2x' is not a point id")) << message;
    message = LoadErrorOf([] {
        (void)ReadLandXml(
            WriteTemp("bad_point.xml",
                      SmallLandXml("<lx:F>10 20 30</lx:F>\n", "<lx:P id=\"50\">1 2,5 3</lx:P>\n")));
    });
    EXPECT_TRUE(Contains(message, ":13: <P id=\"50\">: '2,5' is not a finite number")) << message;
    message = LoadErrorOf([] {
        (void)ReadLandXml(
            WriteTemp("two_numbers.xml",
                      SmallLandXml("<lx:F>10 20 30</lx:F>\n", "<lx:P id=\"50\">1 2</lx:P>\n")));
    });
    EXPECT_TRUE(Contains(message, ":13: <P id=\"50\">: needs 3 numbers")) << message;
    message = LoadErrorOf([] {
        (void)ReadLandXml(
            WriteTemp("duplicate.xml",
                      SmallLandXml("<lx:F>10 20 30</lx:F>\n", "<lx:P id=\"10\">1 2 3</lx:P>\n")));
    });
    EXPECT_TRUE(Contains(message, ":13: <P>: duplicate point id 10")) << message;
    message = LoadErrorOf([] {
        (void)ReadLandXml(
            WriteTemp("all_invisible.xml", SmallLandXml("<lx:F i=\"1\">10 20 30</lx:F>\n")));
    });
    EXPECT_TRUE(Contains(message, "surface 'Mark' has no visible face")) << message;
}

TEST(ReadLandXml, FileWithoutSurfacesOrWithoutTheFileIsALoadError) {
    const std::string none = WriteTemp("no_surface.xml", "<LandXML><Units/></LandXML>\n");
    std::string message = LoadErrorOf([&] { (void)ReadLandXml(none); });
    EXPECT_TRUE(Contains(message, none + ": no <Surface> in the file")) << message;
    const std::string grid_only =
        WriteTemp("grid_only.xml",
                  "<LandXML><Surfaces><Surface name=\"G\"><Definition surfType=\"grid\"/></Surface>"
                  "</Surfaces></LandXML>\n");
    message = LoadErrorOf([&] { (void)ReadLandXml(grid_only); });
    EXPECT_TRUE(Contains(message, "no TIN surface (surfaces: 'G')")) << message;
    const std::string bare =
        WriteTemp("bare.xml", "<LandXML><Surfaces><Surface name=\"S\"/></Surfaces></LandXML>\n");
    message = LoadErrorOf([&] { (void)ReadLandXml(bare, "S"); });
    EXPECT_TRUE(Contains(message, bare + ": surface 'S' has no <Definition>")) << message;
    message = LoadErrorOf([] { (void)ReadLandXml("/nonexistent/site.xml"); });
    EXPECT_TRUE(Contains(message, "/nonexistent/site.xml: cannot open the file")) << message;
}

}  // namespace
}  // namespace terrain
