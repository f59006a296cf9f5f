// The grid triangulation and the ESRI ASCII grid reader (the bundled default terrain).
#include "terrain/height_grid.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <future>

#include "gdal_grid.h"
#include "terrain/mesh_builder.h"

namespace terrain {
namespace {

std::string WriteTemp(const std::string& name, const std::string& text) {
    const std::string path = ::testing::TempDir() + name;
    std::ofstream(path) << text;
    return path;
}

TEST(HeightGrid, BundledTerrainMatchesTheSourceGeoTiffBitForBit) {
    const GridReadResult asc = ReadAsciiGrid(TERRAIN_DEFAULT_GRID);
    ASSERT_TRUE(asc.ok()) << asc.error;
    const HeightGrid tif = testing::ReadWithGdal(testing::SharedTerrain("dem/whiteboxR_DEM.tif"));
    ASSERT_EQ(asc.grid.columns, tif.columns);
    ASSERT_EQ(asc.grid.rows, tif.rows);
    EXPECT_DOUBLE_EQ(asc.grid.x0, tif.x0);
    EXPECT_DOUBLE_EQ(asc.grid.y0, tif.y0);
    EXPECT_DOUBLE_EQ(asc.grid.dx, tif.dx);
    EXPECT_DOUBLE_EQ(asc.grid.dy, tif.dy);
    for (size_t i = 0; i < tif.heights.size(); ++i)
        ASSERT_EQ(asc.grid.heights[i], tif.heights[i]) << i;
}

TEST(HeightGrid, NodataSamplesBecomeHolesThatNoTriangleTouches) {
    const std::string path = WriteTemp("holes.asc",
                                       "ncols 4\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 10\n"
                                       "NODATA_value -9999\n"
                                       "1 2 3 4\n5 -9999 7 8\n9 10 11 12\n");
    const GridReadResult r = ReadAsciiGrid(path);
    ASSERT_TRUE(r.ok()) << r.error;
    EXPECT_TRUE(std::isnan(r.grid.at(1, 1)));
    EXPECT_DOUBLE_EQ(r.grid.x0, 5);   // cell centres
    EXPECT_DOUBLE_EQ(r.grid.y0, 25);  // row 0 is the northern row
    const MeshInput in = TriangulateGrid(r.grid);
    const uint32_t hole = 1 * 4 + 1;
    for (const auto& t : in.triangles)
        for (uint32_t v : t) EXPECT_NE(v, hole);
    // 12 triangles in a full 3 x 2-cell grid; the hole's sample is a corner of 6 of them (2 + 1
    // + 1 + 2 of its 4 cells by the diagonal rule), and the two cells whose diagonal it is keep
    // the triangle of their other three corners: every valid sample stays on a triangle.
    EXPECT_EQ(in.triangles.size(), 12u - 6u + 2u);
    const BuildResult built = BuildMesh(in);
    ASSERT_TRUE(built.ok()) << built.message;
    EXPECT_TRUE(FindLoneSamples(r.grid).samples.empty());
    const TriangleMesh& mesh = built.mesh;
    EXPECT_EQ(mesh.triangle_count(), 8u);
}

// A grid of `columns` x `rows` samples 10 apart (x0 = 100, y0 = 200, dy = -10), heights
// 1000 + index, nodata where `voids` has a '#' (row by row).
HeightGrid GridWithVoids(uint32_t columns, uint32_t rows, const std::string& voids) {
    HeightGrid grid{columns, rows, 100, 200, 10, -10, {}};
    for (uint32_t i = 0; i < columns * rows; ++i)
        grid.heights.push_back(voids[i] == '#' ? NAN : 1000.0f + float(i));
    return grid;
}

TEST(HeightGrid, EveryValidSampleIsOnATriangleOrALoneSample) {
    // Isolated samples (1, 1) and (3, 3), a pair (5, 1)-(5, 2) with voids all round, a sample
    // (0, 4) on the edge whose only cell has two voids, and a 2 x 2 block that makes triangles.
    const std::string voids =
        "#######"
        "#.###.#"
        "#####.#"
        "###.###"
        ".######"
        "####..#"
        "####..#";
    const HeightGrid grid = GridWithVoids(7, 7, voids);
    const MeshInput in = TriangulateGrid(grid);
    EXPECT_EQ(in.triangles.size(), 2u);  // the 2 x 2 block's cell
    std::vector<bool> on_triangle(grid.heights.size(), false);
    for (const auto& t : in.triangles)
        for (uint32_t v : t) on_triangle[v] = true;
    const LoneSamples lone = FindLoneSamples(grid);
    EXPECT_TRUE(lone.WellFormed());
    std::vector<uint32_t> lone_ids;
    for (const LoneSamples::Sample& s : lone.samples) lone_ids.push_back(s.row * 7 + s.column);
    EXPECT_EQ(lone_ids, (std::vector<uint32_t>{8, 12, 19, 24, 28}));
    for (uint32_t i = 0; i < grid.heights.size(); ++i) {
        const bool valid = voids[i] == '.';
        const bool is_lone = std::find(lone_ids.begin(), lone_ids.end(), i) != lone_ids.end();
        EXPECT_EQ(valid, on_triangle[i] || is_lone) << i;
        EXPECT_FALSE(on_triangle[i] && is_lone) << i;
    }
    // Found at their own position (as a client computes it), nowhere else.
    for (const LoneSamples::Sample& s : lone.samples) {
        const Vec2 at{grid.x0 + s.column * grid.dx, grid.y0 + s.row * grid.dy};
        EXPECT_EQ(lone.HeightAt(at), grid.at(s.column, s.row));
        EXPECT_EQ(lone.HeightAt({at.x + 1e-7, at.y - 1e-7}), grid.at(s.column, s.row));
        EXPECT_FALSE(lone.HeightAt({at.x + 0.01, at.y}).has_value());
        EXPECT_FALSE(lone.HeightAt({at.x, at.y + 5}).has_value());
    }
    EXPECT_FALSE(lone.HeightAt({grid.x0 + 30, grid.y0 - 10}).has_value());  // a void
    EXPECT_FALSE(lone.HeightAt({grid.x0 - 10, grid.y0}).has_value());       // beyond the grid
    EXPECT_FALSE(lone.HeightAt({NAN, grid.y0}).has_value());
    EXPECT_FALSE(lone.HeightAt({1e300, -1e300}).has_value());
}

TEST(HeightGrid, ACellWithOneVoidKeepsTheTriangleOfItsOtherThree) {
    // One cell, each corner void in turn: one triangle of the other three, counter-clockwise.
    for (uint32_t hole = 0; hole < 4; ++hole) {
        std::string voids = "....";
        voids[hole] = '#';
        for (const double dy : {-10.0, 10.0}) {
            HeightGrid grid = GridWithVoids(2, 2, voids);
            grid.dy = dy;
            const MeshInput in = TriangulateGrid(grid);
            ASSERT_EQ(in.triangles.size(), 1u) << hole;
            const auto& t = in.triangles[0];
            for (uint32_t v : t) EXPECT_NE(v, hole);
            const Vec3 a = in.points[t[0]], b = in.points[t[1]], c = in.points[t[2]];
            EXPECT_GT((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x), 0) << hole;
            EXPECT_TRUE(FindLoneSamples(grid).samples.empty());
        }
    }
}

TEST(HeightGrid, ReaderNamesTheFault) {
    EXPECT_NE(ReadAsciiGrid("/nonexistent/x.asc").error.find("cannot open"), std::string::npos);
    const auto short_file = WriteTemp(
        "short.asc", "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4\n");
    EXPECT_NE(ReadAsciiGrid(short_file).error.find("ends early"), std::string::npos);
    const auto bad_value =
        WriteTemp("bad.asc", "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 x\n");
    EXPECT_NE(ReadAsciiGrid(bad_value).error.find("non-number"), std::string::npos);
    const auto no_size =
        WriteTemp("nosize.asc", "ncols 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n");
    EXPECT_NE(ReadAsciiGrid(no_size).error.find("header needs"), std::string::npos);
    const auto unknown = WriteTemp("unknown.asc", "ncols 2\nbogus 3\n");
    EXPECT_NE(ReadAsciiGrid(unknown).error.find("unknown header key 'bogus'"), std::string::npos);
    const auto extra =
        WriteTemp("extra.asc", "ncols 1\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n");
    EXPECT_NE(ReadAsciiGrid(extra).error.find("more values"), std::string::npos);
}

TEST(HeightGrid, AHeaderDeclaringMoreValuesThanTheFileHoldsIsRefusedBeforeAllocating) {
    // 10^12 floats would be 4 TB: refused from the file's size, not by running out of memory.
    const auto huge = WriteTemp("huge.asc",
                                "ncols 1000000\nnrows 1000000\nxllcorner 0\nyllcorner 0\n"
                                "cellsize 1\n1 2 3\n");
    const GridReadResult r = ReadAsciiGrid(huge);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error.find("declares 1000000 x 1000000 values, more than the file's"),
              std::string::npos)
        << r.error;
}

TEST(HeightGrid, AFifoIsRefusedWithoutBlocking) {
    const std::string path = ::testing::TempDir() + "/grid-fifo.asc";
    std::remove(path.c_str());
    ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
    auto read = std::async(std::launch::async, [&] { return ReadAsciiGrid(path); });
    if (read.wait_for(std::chrono::seconds(5)) != std::future_status::ready) {
        // Open and close the other end, so that the blocked reader (and the test) can finish.
        const int writer = ::open(path.c_str(), O_WRONLY | O_NONBLOCK);
        if (writer >= 0) ::close(writer);
        ADD_FAILURE() << "ReadAsciiGrid blocked on a FIFO";
    }
    EXPECT_NE(read.get().error.find("not a regular file"), std::string::npos);
    std::remove(path.c_str());
}

TEST(HeightGrid, MessagesQuotingTheFileAreEscaped) {
    const auto bad = WriteTemp("escape.asc", "ncols 2\nnrows 2\nkey\x1b[2J 4\n");
    const GridReadResult r = ReadAsciiGrid(bad);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error.find("unknown header key 'key\\x1B[2j'"), std::string::npos) << r.error;
    EXPECT_EQ(r.error.find('\x1b'), std::string::npos) << r.error;
}

}  // namespace
}  // namespace terrain
