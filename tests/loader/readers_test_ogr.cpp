// OGR vector TINs (GeoPackages and GeoJSON written here) and the per-triangle attributes from
// polygons, mask rasters and class rasters.
#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <ogr_geometry.h>
#include <ogr_spatialref.h>
#include <ogrsf_frmts.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <set>

#include "readers_test_support.h"
#include "terrain/blocked_areas.h"
#include "terrain/height_grid.h"
#include "terrain/load_error.h"
#include "terrain/mesh_builder.h"
#include "terrain/ogr_tin_reader.h"

namespace terrain {
namespace {

// A new vector dataset in the temp folder (an old one of the same name is replaced).
GDALDatasetUniquePtr CreateVector(const char* driver_name, const std::string& path) {
    RegisterGdal();
    GDALDriver* driver = GetGDALDriverManager()->GetDriverByName(driver_name);
    EXPECT_NE(driver, nullptr) << driver_name;
    std::remove(path.c_str());
    GDALDatasetUniquePtr ds(driver->Create(path.c_str(), 0, 0, 0, GDT_Unknown, nullptr));
    EXPECT_TRUE(ds) << path;
    return ds;
}

OGRSpatialReference Epsg(int code) {
    OGRSpatialReference srs;
    srs.importFromEPSG(code);
    srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    return srs;
}

std::unique_ptr<OGRGeometry> FromWkt(const std::string& wkt) {
    OGRGeometry* g = nullptr;
    EXPECT_EQ(OGRGeometryFactory::createFromWkt(wkt.c_str(), nullptr, &g), OGRERR_NONE) << wkt;
    return std::unique_ptr<OGRGeometry>(g);
}

void AddFeature(OGRLayer& layer, const std::string& wkt) {
    OGRFeatureUniquePtr f(OGRFeature::CreateFeature(layer.GetLayerDefn()));
    f->SetGeometryDirectly(FromWkt(wkt).release());
    EXPECT_EQ(layer.CreateFeature(f.get()), OGRERR_NONE) << wkt;
}

// The triangles of an n x n-cell grid with spacing 10 m from (x0, y0), z = x / 10 + y / 100,
// as WKT rings "x y z,x y z,x y z,x y z" (closed).
std::vector<std::string> GridTriangleRings(int n, double x0, double y0) {
    auto corner = [&](int i, int j) {
        const double x = x0 + 10 * i, y = y0 + 10 * j;
        char buffer[96];
        std::snprintf(buffer, sizeof buffer, "%.3f %.3f %.3f", x, y, 10 * i * 0.1 + 10 * j * 0.01);
        return std::string(buffer);
    };
    std::vector<std::string> rings;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const std::string a = corner(i, j), b = corner(i + 1, j), c = corner(i + 1, j + 1),
                              d = corner(i, j + 1);
            rings.push_back(a + "," + b + "," + c + "," + a);
            rings.push_back(a + "," + c + "," + d + "," + a);
        }
    return rings;
}

size_t NeighbourEntries(const TriangleMesh& mesh) {
    size_t n = 0;
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t)
        for (TriangleId u : mesh.neighbors(t)) n += u != kNoTriangle;
    return n;
}

TEST(ReadOgrTin, GeoPackageTrianglePolygonsShareTheirCorners) {
    const std::string path = ::testing::TempDir() + "triangles.gpkg";
    {
        GDALDatasetUniquePtr ds = CreateVector("GPKG", path);
        ASSERT_TRUE(ds);
        OGRSpatialReference srs = Epsg(3067);
        OGRLayer* layer = ds->CreateLayer("tin", &srs, wkbPolygon25D, nullptr);
        ASSERT_NE(layer, nullptr);
        for (const std::string& ring : GridTriangleRings(2, 400000, 7000000))
            AddFeature(*layer, "POLYGON Z ((" + ring + "))");
    }
    const TinTerrain tin = ReadOgrTin(path);
    EXPECT_EQ(tin.source, path);
    EXPECT_EQ(tin.surface_name, "tin");
    EXPECT_EQ(tin.mesh.points.size(), 9u);  // 8 features x 3 corners, deduplicated
    EXPECT_EQ(tin.mesh.triangles.size(), 8u);
    EXPECT_EQ(tin.crs.epsg, 3067);
    EXPECT_FALSE(tin.crs.geographic);
    const BuildResult built = BuildMesh(tin.mesh);
    ASSERT_TRUE(built.ok()) << built.message;
    EXPECT_EQ(built.report.merged_duplicate_points, 0u);
    EXPECT_EQ(built.report.border_edges, 8u);
    EXPECT_EQ(built.report.components, 1u);
    EXPECT_EQ(NeighbourEntries(built.mesh), 16u);  // 8 interior edges, seen from both sides
}

TEST(ReadOgrTin, GeoPackageTinPolyhedralSurfaceAndTriangleLayers) {
    const std::string path = ::testing::TempDir() + "tins.gpkg";
    const std::vector<std::string> rings = GridTriangleRings(3, 0, 0);  // 18 triangles
    {
        GDALDatasetUniquePtr ds = CreateVector("GPKG", path);
        ASSERT_TRUE(ds);
        OGRSpatialReference srs = Epsg(32633);
        // GDAL warns that these types need a non-standard GeoPackage extension: expected.
        CPLPushErrorHandler(CPLQuietErrorHandler);
        OGRLayer* tin = ds->CreateLayer("tin_surface", &srs, wkbTINZ, nullptr);
        OGRLayer* poly = ds->CreateLayer("polyhedral", &srs, wkbPolyhedralSurfaceZ, nullptr);
        OGRLayer* tris = ds->CreateLayer("triangles", &srs, wkbTriangleZ, nullptr);
        ASSERT_TRUE(tin && poly && tris);
        std::string patches;
        for (size_t i = 0; i < rings.size(); ++i) {
            patches += (patches.empty() ? "((" : ",((") + rings[i] + "))";
            // Two features: the TIN in two halves.
            if (i == 8 || i + 1 == rings.size()) {
                AddFeature(*tin, "TIN Z (" + patches + ")");
                AddFeature(*poly, "POLYHEDRALSURFACE Z (" + patches + ")");
                patches.clear();
            }
            AddFeature(*tris, "TRIANGLE Z ((" + rings[i] + "))");
        }
        CPLPopErrorHandler();
    }
    for (const char* name : {"tin_surface", "polyhedral", "triangles"}) {
        SCOPED_TRACE(name);
        const TinTerrain t = ReadOgrTin(path, name);
        EXPECT_EQ(t.surface_name, name);
        EXPECT_EQ(t.mesh.points.size(), 16u);
        EXPECT_EQ(t.mesh.triangles.size(), 18u);
        EXPECT_EQ(t.crs.epsg, 32633);
        const BuildResult built = BuildMesh(t.mesh);
        ASSERT_TRUE(built.ok()) << built.message;
        EXPECT_EQ(built.report.border_edges, 12u);
        // A disc: E = V + F - 1 = 33 edges, 12 on the border, 21 seen from both sides.
        EXPECT_EQ(NeighbourEntries(built.mesh), 2u * 21);
    }
    // Without a name, the dataset's first layer (in the GeoPackage's own order).
    GDALDatasetUniquePtr ds(GDALDataset::Open(path.c_str(), GDAL_OF_VECTOR));
    ASSERT_TRUE(ds);
    EXPECT_EQ(ReadOgrTin(path).surface_name, ds->GetLayer(0)->GetName());
    const std::string message = LoadErrorOf([&] { (void)ReadOgrTin(path, "dem"); });
    EXPECT_TRUE(Contains(message, path + ": no layer named 'dem' (layers: '")) << message;
    for (const char* name : {"'tin_surface'", "'polyhedral'", "'triangles'"})
        EXPECT_TRUE(Contains(message, name)) << message;
}

std::string FeatureCollection(const std::string& geometry) {
    return R"({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {},
        "geometry": )" +
           geometry + "}]}";
}

TEST(ReadOgrTin, GeometriesThatAreNotTrianglesWithHeightsAreLoadErrors) {
    std::string message = LoadErrorOf([] {
        (void)ReadOgrTin(WriteTemp("flat.geojson", FeatureCollection(R"({"type": "Polygon",
            "coordinates": [[[0, 0], [1, 0], [0, 1], [0, 0]]]})")));
    });
    EXPECT_TRUE(Contains(message, ": layer 'flat': feature 0: the geometry has no Z")) << message;
    message = LoadErrorOf([] {
        (void)ReadOgrTin(WriteTemp("quad.geojson", FeatureCollection(R"({"type": "Polygon",
            "coordinates": [[[0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1], [0, 0, 1]]]})")));
    });
    EXPECT_TRUE(Contains(message, "feature 0: a polygon with 4 corners is not a triangle"))
        << message;
    message = LoadErrorOf([] {
        (void)ReadOgrTin(WriteTemp("holed.geojson", FeatureCollection(R"({"type": "Polygon",
            "coordinates": [[[0, 0, 1], [9, 0, 1], [0, 9, 1], [0, 0, 1]],
                            [[1, 1, 1], [2, 1, 1], [1, 2, 1], [1, 1, 1]]]})")));
    });
    EXPECT_TRUE(Contains(message, "a polygon with holes is not a triangle")) << message;
    message = LoadErrorOf([] {
        (void)ReadOgrTin(WriteTemp("point.geojson", FeatureCollection(R"({"type": "Point",
            "coordinates": [0, 0, 1]})")));
    });
    EXPECT_TRUE(Contains(message, "feature 0: a POINT is not a triangle")) << message;
    message = LoadErrorOf([] {
        (void)ReadOgrTin(WriteTemp("none.geojson", R"({"type": "FeatureCollection", "features": [
            {"type": "Feature", "properties": {}, "geometry": null}]})"));
    });
    EXPECT_TRUE(Contains(message, ": no triangles in the layer")) << message;
    message = LoadErrorOf([] { (void)ReadOgrTin("/nonexistent/tin.gpkg"); });
    EXPECT_TRUE(Contains(message, "/nonexistent/tin.gpkg: GDAL cannot open it as a vector"))
        << message;
}

// A 10 x 10-cell grid of 10 m cells over (0, 0)..(100, 100): 200 triangles.
MeshInput SmallGrid() {
    HeightGrid g;
    g.columns = g.rows = 11;
    g.x0 = 0;
    g.y0 = 100;
    g.dx = 10;
    g.dy = -10;
    for (uint32_t r = 0; r < 11; ++r)
        for (uint32_t c = 0; c < 11; ++c) g.heights.push_back(float(c + r));
    return TriangulateGrid(g);
}

Vec2 Centroid(const MeshInput& mesh, size_t t) {
    const auto& tri = mesh.triangles[t];
    Vec2 c;
    for (uint32_t v : tri) c.x += mesh.points[v].x / 3, c.y += mesh.points[v].y / 3;
    return c;
}

TEST(MarkBlockedByPolygons, BlocksExactlyTheTrianglesWhoseCentroidsAreInside) {
    const std::string path = ::testing::TempDir() + "areas.gpkg";
    const std::vector<std::string> areas = {
        // A square with a square hole, and (in one MultiPolygon) a triangle and a far-off square.
        "POLYGON ((12 12, 58 12, 58 58, 12 58, 12 12), (25 25, 45 25, 45 45, 25 45, 25 25))",
        "MULTIPOLYGON (((60 70, 98 70, 98 99, 60 70)), ((500 500, 600 500, 600 600, 500 500)))",
    };
    {
        GDALDatasetUniquePtr ds = CreateVector("GPKG", path);
        ASSERT_TRUE(ds);
        OGRSpatialReference srs = Epsg(3067);
        ASSERT_NE(ds->CreateLayer("roads", &srs, wkbLineString, nullptr), nullptr);
        OGRLayer* layer = ds->CreateLayer("no_go", &srs, wkbUnknown, nullptr);
        ASSERT_NE(layer, nullptr);
        for (const std::string& wkt : areas) AddFeature(*layer, wkt);
    }
    MeshInput mesh = SmallGrid();
    ASSERT_EQ(mesh.triangles.size(), 200u);
    MarkBlockedByPolygons(mesh, path, "no_go");
    ASSERT_EQ(mesh.attributes.size(), 200u);

    // The oracle: OGR's own point-in-polygon.
    std::vector<std::unique_ptr<OGRGeometry>> geometries;
    for (const std::string& wkt : areas) geometries.push_back(FromWkt(wkt));
    size_t blocked = 0;
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
        const Vec2 c = Centroid(mesh, t);
        const OGRPoint p(c.x, c.y);
        bool inside = false;
        for (const auto& g : geometries) inside = inside || g->Contains(&p);
        EXPECT_EQ(mesh.attributes[t].blocked(), inside) << "triangle " << t;
        EXPECT_EQ(mesh.attributes[t].material(), 0);
        blocked += inside;
    }
    EXPECT_GT(blocked, 20u);
    EXPECT_LT(blocked, 100u);

    // Existing attributes keep their materials; an already blocked triangle stays blocked.
    MeshInput again = SmallGrid();
    again.attributes.assign(200, TriangleAttributes::Make(false, 9));
    again.attributes[0] = TriangleAttributes::Make(true, 3);
    MarkBlockedByPolygons(again, path, "no_go");
    EXPECT_TRUE(again.attributes[0].blocked());
    EXPECT_EQ(again.attributes[0].material(), 3);
    for (size_t t = 1; t < 200; ++t) {
        EXPECT_EQ(again.attributes[t].material(), 9);
        EXPECT_EQ(again.attributes[t].blocked(), mesh.attributes[t].blocked());
    }

    // The first layer holds lines: not areas.
    const std::string lines = ::testing::TempDir() + "lines.gpkg";
    {
        GDALDatasetUniquePtr ds = CreateVector("GPKG", lines);
        OGRLayer* layer = ds->CreateLayer("roads", nullptr, wkbLineString, nullptr);
        AddFeature(*layer, "LINESTRING (0 0, 50 50)");
    }
    MeshInput untouched = SmallGrid();
    const std::string message = LoadErrorOf([&] { MarkBlockedByPolygons(untouched, lines); });
    EXPECT_TRUE(Contains(message, "layer 'roads': feature 1: a LINESTRING is not an area"))
        << message;
    EXPECT_TRUE(untouched.attributes.empty());  // a failed read leaves the mesh as it was
}

// A GeoTIFF in the temp folder of `values` (row-major) with pixel size 20 m from (40, 100).
std::string WriteRaster(const std::string& name, int columns, int rows, GDALDataType type,
                        std::vector<double> values,
                        const std::function<void(GDALRasterBand&)>& setup) {
    RegisterGdal();
    const std::string path = ::testing::TempDir() + name;
    GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
    GDALDatasetUniquePtr ds(driver->Create(path.c_str(), columns, rows, 1, type, nullptr));
    EXPECT_TRUE(ds);
    double gt[6] = {40, 20, 0, 100, 0, -20};
    ds->SetGeoTransform(gt);
    GDALRasterBand* band = ds->GetRasterBand(1);
    if (setup) setup(*band);
    EXPECT_EQ(band->RasterIO(GF_Write, 0, 0, columns, rows, values.data(), columns, rows,
                             GDT_Float64, 0, 0, nullptr),
              CE_None);
    return path;
}

// The value of the raster's pixel under (x, y) through GDAL's inverse geotransform, or NaN
// outside the raster or on nodata.
double PixelUnder(const std::string& path, Vec2 p) {
    GDALDatasetUniquePtr ds(GDALDataset::Open(path.c_str(), GDAL_OF_RASTER));
    double gt[6], inverse[6];
    ds->GetGeoTransform(gt);
    EXPECT_TRUE(GDALInvGeoTransform(gt, inverse));
    double px = 0, py = 0;
    GDALApplyGeoTransform(inverse, p.x, p.y, &px, &py);
    const int c = int(std::floor(px)), r = int(std::floor(py));
    if (c < 0 || r < 0 || c >= ds->GetRasterXSize() || r >= ds->GetRasterYSize()) return NAN;
    double v = 0;
    GDALRasterBand* band = ds->GetRasterBand(1);
    EXPECT_EQ(band->RasterIO(GF_Read, c, r, 1, 1, &v, 1, 1, GDT_Float64, 0, 0, nullptr), CE_None);
    int has_nodata = 0;
    const double nodata = band->GetNoDataValue(&has_nodata);
    return has_nodata && v == nodata ? NAN : v;
}

TEST(MarkBlockedByMask, NonZeroCellsUnderTheCentroidBlock) {
    // 4 x 6 cells of 20 m over x 40..120, y 100..-20: the grid's western 40 m lie outside.
    std::vector<double> values(24, 0);
    for (size_t i = 0; i < values.size(); i += 3) values[i] = double(i % 7 + 1);
    values[5] = 255;  // nodata: unchanged
    const std::string path = WriteRaster("mask.tif", 4, 6, GDT_Byte, values,
                                         [](GDALRasterBand& b) { b.SetNoDataValue(255); });
    MeshInput mesh = SmallGrid();
    mesh.attributes.assign(200, TriangleAttributes::Make(false, 4));
    mesh.attributes[0] = TriangleAttributes::Make(true, 4);  // (x < 10): outside, stays blocked
    MarkBlockedByMask(mesh, path);
    size_t blocked = 0, outside = 0;
    for (size_t t = 0; t < 200; ++t) {
        const Vec2 c = Centroid(mesh, t);
        const double v = PixelUnder(path, c);
        outside += c.x < 40;
        const bool want = t == 0 || (!std::isnan(v) && v != 0);
        EXPECT_EQ(mesh.attributes[t].blocked(), want) << "triangle " << t;
        EXPECT_EQ(mesh.attributes[t].material(), 4);
        blocked += want;
    }
    EXPECT_GT(outside, 0u);
    EXPECT_GT(blocked, 20u);
    EXPECT_LT(blocked, 150u);
}

TEST(SetMaterialsFromRaster, ClassUnderTheCentroidClampedTo0Through127) {
    std::vector<double> values(24);
    for (size_t i = 0; i < values.size(); ++i) values[i] = double(int(i) * 11 - 40);  // -40..213
    values[7] = -9999;                                                                // nodata
    values[8] = 3.6;                                                                  // rounds to 4
    const std::string path = WriteRaster("classes.tif", 4, 6, GDT_Float32, values,
                                         [](GDALRasterBand& b) { b.SetNoDataValue(-9999); });
    MeshInput mesh = SmallGrid();
    mesh.attributes.assign(200, TriangleAttributes::Make(false, 50));
    for (size_t t = 0; t < 200; t += 5) mesh.attributes[t] = TriangleAttributes::Make(true, 50);
    SetMaterialsFromRaster(mesh, path);
    std::set<int> seen;
    for (size_t t = 0; t < 200; ++t) {
        const double v = PixelUnder(path, Centroid(mesh, t));
        const int want = std::isnan(v) ? 50 : int(std::lround(std::clamp(v, 0.0, 127.0)));
        EXPECT_EQ(mesh.attributes[t].material(), want) << "triangle " << t;
        EXPECT_EQ(mesh.attributes[t].blocked(), t % 5 == 0);
        seen.insert(mesh.attributes[t].material());
    }
    EXPECT_TRUE(seen.count(0) && seen.count(127) && seen.count(4) && seen.count(50));
}

TEST(BlockedAreas, MismatchedAttributesAndBadIndicesAreLoadErrors) {
    const std::string path = WriteRaster("zeros.tif", 2, 2, GDT_Byte, {0, 0, 0, 0}, {});
    MeshInput mesh = SmallGrid();
    mesh.attributes.resize(3);
    std::string message = LoadErrorOf([&] { MarkBlockedByMask(mesh, path); });
    EXPECT_TRUE(Contains(message, "the mesh has 3 attributes for 200 triangles")) << message;
    mesh.attributes.clear();
    mesh.triangles[7][1] = 999;
    message = LoadErrorOf([&] { SetMaterialsFromRaster(mesh, path); });
    EXPECT_TRUE(Contains(message, "mesh triangle 7 names point 999 of 121")) << message;
    MeshInput good = SmallGrid();
    message = LoadErrorOf([&] { MarkBlockedByMask(good, "/nonexistent/mask.tif"); });
    EXPECT_TRUE(Contains(message, "/nonexistent/mask.tif")) << message;
    EXPECT_TRUE(good.attributes.empty());
}

// The grid moved far from every raster and polygon here, as a terrain in another CRS would be.
MeshInput FarGrid() {
    MeshInput mesh = SmallGrid();
    for (Vec3& p : mesh.points) p.x += 1e6, p.y += 5e6;
    return mesh;
}

TEST(BlockedAreas, AMaskOrClassRasterThatMissesTheTerrainIsAnErrorNamingBothExtents) {
    const std::string path =
        WriteRaster("far_mask.tif", 4, 6, GDT_Byte, std::vector<double>(24, 1), {});
    MeshInput mesh = FarGrid();
    std::string message = LoadErrorOf([&] { MarkBlockedByMask(mesh, path); });
    EXPECT_TRUE(Contains(message, path + ": the blocked-area mask covers x 40 .. 120, y -20 .. "
                                         "100, which does not overlap the terrain (x 1000000 .. "
                                         "1000100, y 5000000 .. 5000100)"))
        << message;
    EXPECT_TRUE(mesh.attributes.empty() ||
                std::none_of(mesh.attributes.begin(), mesh.attributes.end(),
                             [](auto a) { return a.bits != 0; }));
    message = LoadErrorOf([&] { SetMaterialsFromRaster(mesh, path); });
    EXPECT_TRUE(Contains(message, path + ": the class raster covers x 40 .. 120")) << message;
    // Overlapping in part: no error, and the count tells how much (prepare warns).
    MeshInput near = SmallGrid();
    const uint64_t covered = MarkBlockedByMask(near, path);
    EXPECT_GT(covered, 0u);
    EXPECT_LT(covered, 200u);
}

TEST(BlockedAreas, PolygonsThatHoldNoTriangleAreAnErrorAndChangeNothing) {
    const std::string path = ::testing::TempDir() + "far_areas.gpkg";
    {
        GDALDatasetUniquePtr ds = CreateVector("GPKG", path);
        ASSERT_TRUE(ds);
        OGRSpatialReference srs = Epsg(3067);
        OGRLayer* layer = ds->CreateLayer("no_go", &srs, wkbPolygon, nullptr);
        ASSERT_NE(layer, nullptr);
        AddFeature(*layer, "POLYGON ((10 10, 90 10, 90 90, 10 90, 10 10))");
        ASSERT_NE(ds->CreateLayer("empty", &srs, wkbPolygon, nullptr), nullptr);
    }
    MeshInput mesh = FarGrid();
    std::string message = LoadErrorOf([&] { MarkBlockedByPolygons(mesh, path, "no_go"); });
    EXPECT_TRUE(Contains(message, path + ": layer 'no_go': its polygons (x 10 .. 90, y 10 .. 90) "
                                         "hold no triangle's centroid (the terrain: x 1000000 .. "
                                         "1000100, y 5000000 .. 5000100): nothing would be "
                                         "blocked"))
        << message;
    EXPECT_TRUE(mesh.attributes.empty());
    message = LoadErrorOf([&] { MarkBlockedByPolygons(mesh, path, "empty"); });
    EXPECT_TRUE(Contains(message, "layer 'empty': no polygon in the layer: nothing to block"))
        << message;
    MeshInput near = SmallGrid();
    EXPECT_EQ(MarkBlockedByPolygons(near, path, "no_go"), 128u);  // 8 x 8 cells, 2 triangles each
}

TEST(BlockedAreas, PolygonCornersAtHugeCoordinatesBucketWithoutOverflow) {
    // A corner at 1e300 made the centroid grid convert an out-of-range double to size_t
    // (undefined behaviour; UBSan reports it). The area still holds the centroids it holds.
    const std::string path = ::testing::TempDir() + "huge_areas.gpkg";
    {
        GDALDatasetUniquePtr ds = CreateVector("GPKG", path);
        ASSERT_TRUE(ds);
        OGRLayer* layer = ds->CreateLayer("no_go", nullptr, wkbPolygon, nullptr);
        ASSERT_NE(layer, nullptr);
        AddFeature(*layer, "POLYGON ((0 0, 1e300 0, 0 1e300, 0 0))");  // holds the whole grid
    }
    MeshInput mesh = SmallGrid();
    const uint64_t inside = MarkBlockedByPolygons(mesh, path);
    uint64_t blocked = 0;
    for (const TriangleAttributes a : mesh.attributes) blocked += a.blocked();
    EXPECT_EQ(blocked, inside);
    EXPECT_EQ(inside, 200u);
}

}  // namespace
}  // namespace terrain
