// The geo module on its own: the ellipsoid's metric, metric normals, frames and their errors,
// and geodesic path segments, against published values and GDAL's own transformations.
#include <gtest/gtest.h>
#include <ogr_spatialref.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "terrain/crs_identity.h"
#include "terrain/ellipsoid.h"
#include "terrain/frame.h"
#include "terrain/geodesic_path.h"

namespace terrain::geo {
namespace {

std::string Wkt(int epsg) {
    OGRSpatialReference srs;
    EXPECT_EQ(srs.importFromEPSG(epsg), OGRERR_NONE);
    char* text = nullptr;
    srs.exportToWkt(&text);
    std::string wkt = text;
    CPLFree(text);
    return wkt;
}

// GDAL's own transformation (x = longitude for geographic CRSs), the reference for ours.
Vec2 GdalTransform(const std::string& from, const std::string& to, Vec2 p) {
    OGRSpatialReference a, b;
    a.SetFromUserInput(from.c_str());
    b.SetFromUserInput(to.c_str());
    a.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    b.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    std::unique_ptr<OGRCoordinateTransformation> t(OGRCreateCoordinateTransformation(&a, &b));
    EXPECT_TRUE(t);
    EXPECT_TRUE(t->Transform(1, &p.x, &p.y));
    return p;
}

TEST(EllipsoidTest, MetresPerDegreeMatchWgs84sPublishedValues) {
    const Ellipsoid wgs84;
    // The equator's degree of longitude is a * pi / 180.
    EXPECT_NEAR(wgs84.MetresPerDegree(0).x, 111319.4908, 1e-4);
    // Elsewhere: a millidegree's geodesic (GeographicLib, PROJ's geodesic.h), per degree.
    for (const double latitude : {0.0, 30.0, 45.0, 60.0, 89.0}) {
        const double north =
            PathDistance({10, latitude - 5e-4}, {10, latitude + 5e-4}, true, wgs84);
        const double east = PathDistance({10, latitude}, {10.001, latitude}, true, wgs84);
        EXPECT_NEAR(wgs84.MetresPerDegree(latitude).y, north * 1000, 1e-3) << latitude;
        EXPECT_NEAR(wgs84.MetresPerDegree(latitude).x, east * 1000, 1e-3) << latitude;
    }
}

TEST(EllipsoidTest, ReadsTheEllipsoidOfAProjectedCrs) {
    const Ellipsoid clarke = EllipsoidOf("EPSG:26718");  // NAD27 / UTM 18N: Clarke 1866
    EXPECT_NEAR(clarke.semi_major, 6378206.4, 1e-6);
    EXPECT_NEAR(clarke.inverse_flattening, 294.978698, 1e-6);
    const Ellipsoid grs80 = EllipsoidOf(Wkt(26918));  // NAD83 / UTM 18N
    EXPECT_NEAR(grs80.inverse_flattening, 298.257222101, 1e-9);
    EXPECT_THROW((void)EllipsoidOf("not a crs"), FrameError);
}

TEST(EllipsoidTest, AMetricNormalHasTheSlopeOfThePlaneInMetres) {
    const Ellipsoid wgs84;
    for (const double latitude : {0.0, 30.0, 45.0, 60.0, -70.0}) {
        const Vec2 m = wgs84.MetresPerDegree(latitude);
        // A plane rising 1 m per metre east and 0.5 m per metre north, written in degrees.
        const double a = 1.0 * m.x, b = 0.5 * m.y;
        const double norm = std::sqrt(a * a + b * b + 1);
        const Vec3 n = MetricNormal({-a / norm, -b / norm, 1 / norm}, wgs84, latitude);
        const double expected = std::sqrt(1 + 0.25 + 1);
        EXPECT_NEAR(n.x, -1 / expected, 1e-12) << latitude;
        EXPECT_NEAR(n.y, -0.5 / expected, 1e-12) << latitude;
        EXPECT_NEAR(n.z, 1 / expected, 1e-12) << latitude;
    }
    const Vec3 flat = MetricNormal({0, 0, 1}, wgs84, 10);
    EXPECT_EQ(flat.z, 1.0);
}

TEST(FrameTest, LongitudeLatitudeToAProjectedSourceAgreesWithGdal) {
    const SourceCrs utm{1, Wkt(26918), false};
    const FrameTransform& t = TransformFor(utm, FrameSpec::Crs("EPSG:4326"));
    EXPECT_FALSE(t.identity());
    EXPECT_TRUE(t.geographic());
    std::vector<Vec2> points{{-72.9, 44.1}, {-73.5, 44.5}, {-75, 0}};
    std::vector<Vec2> expected;
    for (const Vec2 p : points) expected.push_back(GdalTransform("EPSG:4326", "EPSG:26918", p));
    t.ToSource(points);
    for (size_t i = 0; i < points.size(); ++i) {
        EXPECT_NEAR(points[i].x, expected[i].x, 1e-6);
        EXPECT_NEAR(points[i].y, expected[i].y, 1e-6);
    }
    t.FromSource(points);
    EXPECT_NEAR(points[0].x, -72.9, 1e-9);
    EXPECT_NEAR(points[0].y, 44.1, 1e-9);
}

TEST(FrameTest, ALocalFrameIsEastNorthMetresAboutItsOrigin) {
    const SourceCrs geographic{2, Wkt(4326), true};
    const FrameTransform& t = TransformFor(geographic, FrameSpec::Local(-97.4, 32.8, 150));
    EXPECT_FALSE(t.geographic());
    EXPECT_EQ(t.height_offset(), 150);
    std::vector<Vec2> points{{0, 0}, {1000, 0}, {0, 1000}};
    t.ToSource(points);
    EXPECT_NEAR(points[0].x, -97.4, 1e-12);
    EXPECT_NEAR(points[0].y, 32.8, 1e-12);
    // 1 km east and north of the origin, by the geodesic's length (east: within transverse
    // Mercator's scale error there).
    const Ellipsoid wgs84;
    EXPECT_NEAR(PathDistance({-97.4, 32.8}, points[1], true, wgs84), 1000, 1e-4);
    EXPECT_NEAR(points[1].y, 32.8, 1e-4);  // a parallel curves away from the east line slowly
    EXPECT_NEAR(PathDistance({-97.4, 32.8}, points[2], true, wgs84), 1000, 1e-6);
    EXPECT_NEAR(points[2].x, -97.4, 1e-12);
}

TEST(FrameTest, TheSourceFrameAndAnEquivalentCrsConvertNothing) {
    const SourceCrs utm{3, Wkt(32611), false};
    EXPECT_TRUE(TransformFor(utm, FrameSpec::Source()).identity());
    EXPECT_TRUE(TransformFor(utm, FrameSpec::Crs("EPSG:32611")).identity());
    EXPECT_FALSE(TransformFor(utm, FrameSpec::Crs("EPSG:32612")).identity());
}

TEST(FrameTest, AFrameThatCannotBeServedSaysWhy) {
    const SourceCrs utm{4, Wkt(32611), false};
    auto message = [&](const FrameSpec& frame) {
        try {
            (void)TransformFor(utm, frame);
        } catch (const FrameError& error) {
            return std::string(error.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(message(FrameSpec::Crs("EPSG:99999999")).find("PROJ cannot read the CRS"),
              std::string::npos);
    EXPECT_NE(message(FrameSpec::Crs("")).find("empty"), std::string::npos);
    EXPECT_NE(message(FrameSpec::Crs(std::string(20000, 'x'))).find("over the limit"),
              std::string::npos);
    EXPECT_NE(message(FrameSpec::Local(0, 91, 0)).find("latitude"), std::string::npos);
    EXPECT_NE(message(FrameSpec::Local(NAN, 0, 0)).find("finite"), std::string::npos);
    const SourceCrs unknown{5, "", false};
    try {
        (void)TransformFor(unknown, FrameSpec::Crs("EPSG:4326"));
        ADD_FAILURE() << "a terrain with no CRS converted a frame";
    } catch (const FrameError& error) {
        EXPECT_NE(std::string(error.what()).find("CRS is unknown"), std::string::npos);
    }
}

TEST(FrameTest, APointTheConversionCannotMapBecomesInfinite) {
    const SourceCrs utm{6, Wkt(32611), false};
    std::vector<Vec2> points{{0, 95}};  // latitude beyond the pole
    TransformFor(utm, FrameSpec::Crs("EPSG:4326")).ToSource(points);
    EXPECT_FALSE(std::isfinite(points[0].x) && std::isfinite(points[0].y));
}

TEST(FrameTest, EachThreadKeepsABoundedNumberOfTransforms) {
    const SourceCrs geographic{7, Wkt(4326), true};
    const FrameTransform* first = &TransformFor(geographic, FrameSpec::Local(1, 1, 0));
    EXPECT_EQ(first, &TransformFor(geographic, FrameSpec::Local(1, 1, 0)));  // cached
    for (size_t i = 0; i < kTransformsPerThread + 4; ++i) {
        (void)TransformFor(geographic, FrameSpec::Local(2, static_cast<double>(i), 0));
    }
    // Still answers after the first was evicted (made again).
    std::vector<Vec2> origin{{0, 0}};
    TransformFor(geographic, FrameSpec::Local(1, 1, 0)).ToSource(origin);
    EXPECT_NEAR(origin[0].x, 1, 1e-12);
}

TEST(PathSegmentTest, GeodesicLengthsAndPositionsAreMetresOnTheEllipsoid) {
    const Ellipsoid wgs84;
    const PathSegment equator({0, 0}, {1, 0}, true, wgs84);
    EXPECT_NEAR(equator.length(), 111319.491, 1e-3);
    const Vec2 half = equator.At(equator.length() / 2);
    EXPECT_NEAR(half.x, 0.5, 1e-12);
    EXPECT_NEAR(half.y, 0, 1e-12);
    // Across the antimeridian the positions stay on the segment's side.
    const PathSegment across({179.5, 10}, {180.5, 10}, true, wgs84);
    EXPECT_GT(across.At(across.length() * 0.9).x, 180);
    const PathSegment plane({0, 0}, {3, 4}, false, wgs84);
    EXPECT_EQ(plane.length(), 5);
    EXPECT_EQ(plane.At(2.5).x, 1.5);
}

// The stops of a walk, with a visitor that records them and stops after `limit`.
std::vector<PathStop> Stops(const PathWalk& path, double spacing, size_t limit, bool& finished) {
    std::vector<PathStop> stops;
    finished = path.Walk(spacing, [&](const PathStop& stop) {
        stops.push_back(stop);
        return stops.size() < limit;
    });
    return stops;
}

void ExpectStop(const PathStop& stop, Vec2 position, double distance, bool sample) {
    EXPECT_NEAR(stop.position.x, position.x, 1e-12);
    EXPECT_NEAR(stop.position.y, position.y, 1e-12);
    EXPECT_NEAR(stop.distance, distance, 1e-12);
    EXPECT_EQ(stop.sample, sample);
}

TEST(PathWalkTest, SamplesEverySpacingAndVisitsTheCornersBetween) {
    const std::vector<Vec2> corner = {{0, 0}, {4, 0}, {4, 4}};
    const PathWalk path(corner, false, Ellipsoid{});
    EXPECT_EQ(path.length(), 8);
    EXPECT_EQ(path.MaxSamples(3), 4);  // 0, 3, 6 and the end
    bool finished = false;
    const std::vector<PathStop> stops = Stops(path, 3, 100, finished);
    EXPECT_TRUE(finished);
    ASSERT_EQ(stops.size(), 5U);
    ExpectStop(stops[0], {0, 0}, 0, true);
    ExpectStop(stops[1], {3, 0}, 3, true);
    ExpectStop(stops[2], {4, 0}, 4, false);  // the corner: walked through, not a sample
    ExpectStop(stops[3], {4, 2}, 6, true);
    ExpectStop(stops[4], {4, 4}, 8, true);  // the last vertex is always a sample
}

TEST(PathWalkTest, ASampleOnACornerComesAfterItAndAWalkStopsWhenTold) {
    const std::vector<Vec2> corner = {{0, 0}, {4, 0}, {4, 4}};
    const PathWalk path(corner, false, Ellipsoid{});
    bool finished = true;
    std::vector<PathStop> stops = Stops(path, 2, 100, finished);
    EXPECT_TRUE(finished);
    ASSERT_EQ(stops.size(), 6U);
    ExpectStop(stops[1], {2, 0}, 2, true);
    ExpectStop(stops[2], {4, 0}, 4, false);
    ExpectStop(stops[3], {4, 0}, 4, true);  // the sample at 4, as the next segment's first
    ExpectStop(stops[5], {4, 4}, 8, true);

    stops = Stops(path, 2, 3, finished);
    EXPECT_FALSE(finished);
    EXPECT_EQ(stops.size(), 3U);
}

TEST(PathWalkTest, OneVertexIsOneSampleAndGeodesicStopsAreMetresApart) {
    const Ellipsoid wgs84;
    const std::vector<Vec2> point = {{7, 45}};
    bool finished = false;
    std::vector<PathStop> stops = Stops(PathWalk(point, true, wgs84), 10, 100, finished);
    EXPECT_TRUE(finished);
    ASSERT_EQ(stops.size(), 1U);
    ExpectStop(stops[0], {7, 45}, 0, true);

    // One degree of the equator (111,319.491 m) every 50 km: 0, 50 km, 100 km, the end.
    const std::vector<Vec2> equator = {{0, 0}, {1, 0}};
    const PathWalk path(equator, true, wgs84);
    EXPECT_NEAR(path.length(), 111319.491, 1e-3);
    stops = Stops(path, 50'000, 100, finished);
    ASSERT_EQ(stops.size(), 4U);
    EXPECT_NEAR(stops[1].position.x, 50'000 / 111319.491, 1e-9);
    EXPECT_NEAR(stops[2].distance, 100'000, 1e-9);
    EXPECT_NEAR(stops[3].distance, path.length(), 1e-9);
    EXPECT_NEAR(path.Distance(stops[1].position, stops[2].position), 50'000, 1e-3);
}

}  // namespace
}  // namespace terrain::geo

namespace terrain::geo {
namespace {

TEST(CrsIdentityTest, TheBundledTerrainsPrjIsNad83Utm18N) {
    std::ifstream file(TERRAIN_DEFAULT_PRJ);
    std::stringstream wkt;
    wkt << file.rdbuf();
    const CrsInfo identity = IdentifyCrs(wkt.str());
    EXPECT_EQ(identity.wkt, wkt.str());
    EXPECT_EQ(identity.epsg, 26918);
    EXPECT_EQ(identity.name, "NAD83 / UTM zone 18N");  // PROJ reads ESRI names as EPSG's
    EXPECT_FALSE(identity.geographic);
    EXPECT_EQ(identity.horizontal_unit, "metre");
    const CrsInfo wgs84 = IdentifyCrs(Wkt(4326));
    EXPECT_EQ(wgs84.epsg, 4326);
    EXPECT_TRUE(wgs84.geographic);
    EXPECT_THROW((void)IdentifyCrs("PROJCS[broken"), FrameError);
}

}  // namespace
}  // namespace terrain::geo
