// What the readers do with hostile input: messages that echo a file's bytes or name show control
// characters escaped, and inputs that are not files (FIFOs, sockets, devices) are refused before
// anything opens them, never blocking.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <future>
#include <random>
#include <thread>

#include "readers_test_support.h"
#include "terrain/blocked_areas.h"
#include "terrain/landxml_reader.h"
#include "terrain/obj_reader.h"
#include "terrain/ogr_tin_reader.h"
#include "terrain/ply_reader.h"
#include "terrain/raster_reader.h"
#include "terrain/terrain_reader.h"
#include "terrain/text_safety.h"

namespace terrain {
namespace {

namespace fs = std::filesystem;

// The message has the escaped form of an ESC and no ESC byte.
void ExpectEscaped(const std::string& message, const std::string& escaped) {
    EXPECT_TRUE(Contains(message, escaped)) << message;
    EXPECT_EQ(message.find('\x1B'), std::string::npos) << message;
    EXPECT_TRUE(IsValidUtf8(message)) << message;
}

TEST(ReaderMessages, ObjLineWithATerminalEscapeIsShownEscaped) {
    const std::string message = ErrorAfterPath("escape.obj", "v 0 0 0\nv 1 0 \x1B[2J\n",
                                               [](const std::string& p) { (void)ReadObj(p); });
    ExpectEscaped(message, ":2: '\\x1B[2J' is not a finite number");
}

TEST(ReaderMessages, PlyLineWithATerminalEscapeIsShownEscaped) {
    const std::string ply =
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
        "property float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n"
        "1 2 \x1B]0;owned\x07\n";
    const std::string message =
        ErrorAfterPath("escape.ply", ply, [](const std::string& p) { (void)ReadPly(p); });
    ExpectEscaped(message, "'\\x1B]0;owned\\x07' is not a number ('z')");
    // A header line too.
    const std::string header =
        ErrorAfterPath("escape_header.ply", "ply\nformat ascii 1.0\n\x1B[31mred\n",
                       [](const std::string& p) { (void)ReadPly(p); });
    ExpectEscaped(header, "'\\x1B[31mred' is not a PLY header keyword");
}

TEST(ReaderMessages, LandXmlTextWithAC1ControlIsShownEscaped) {
    // XML 1.0 forbids C0 controls, but allows C1 ones such as U+009B, the 8-bit CSI, which a
    // terminal in 8-bit mode reads as ESC [.
    const std::string xml =
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<LandXML><Surfaces><Surface name=\"g\">"
        "<Definition surfType=\"TIN\"><Pnts>\n<P id=\"1\">1 2 \xC2\x9B"
        "2J</P>\n"
        "</Pnts><Faces/></Definition></Surface></Surfaces></LandXML>\n";
    const std::string message =
        ErrorAfterPath("escape.xml", xml, [](const std::string& p) { (void)ReadLandXml(p); });
    EXPECT_TRUE(Contains(message, "'\\xC2\\x9B2J' is not a finite number")) << message;
    EXPECT_EQ(message.find("\xC2\x9B"), std::string::npos) << message;
}

TEST(ReaderMessages, AFileNameWithAnEscapeSequenceIsShownEscaped) {
    const std::string path = ::testing::TempDir() + "bad\x1B[2Jname.obj";
    const std::string message = LoadErrorOf([&] { (void)ReadObj(path); });
    ExpectEscaped(message, "bad\\x1B[2Jname.obj");
    const std::string raster = LoadErrorOf([] { (void)ReadRaster("/nonexistent/\x1B[2J.tif"); });
    ExpectEscaped(raster, "/nonexistent/\\x1B[2J.tif: GDAL cannot open it");
}

TEST(ReaderMessages, LatinOneFileNamesAreValidUtf8InMessages) {
    const std::string path = WriteTemp("h\xE4me.obj", "v 0 0 0\nv 1 0 x\n");
    const std::string message = LoadErrorOf([&] { (void)ReadObj(path); });
    EXPECT_TRUE(Contains(message, "h\\xE4me.obj:2: 'x' is not a finite number")) << message;
    EXPECT_TRUE(IsValidUtf8(message));
}

// Runs `read` on a thread and returns its LoadError's message; fails the test when it has not
// returned within a few seconds, then opens `fifo` for writing and closes it, so that a reader
// blocked in open() gets an empty file and the thread ends.
std::string ErrorWithin(const std::string& fifo, const std::function<void()>& read) {
    std::packaged_task<std::string()> task([&] {
        try {
            read();
        } catch (const LoadError& e) {
            return std::string(e.what());
        }
        return std::string("read");
    });
    std::future<std::string> result = task.get_future();
    std::thread thread(std::move(task));
    if (result.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
        ADD_FAILURE() << "the reader blocked on the FIFO " << fifo;
        for (int i = 0; i < 4; ++i) {  // GDAL may open it more than once
            const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
            if (fd >= 0) ::close(fd);
            if (result.wait_for(std::chrono::seconds(1)) == std::future_status::ready) break;
        }
    }
    thread.join();
    return result.get();
}

std::string MakeFifo(const std::string& name) {
    const std::string path = ::testing::TempDir() + name;
    fs::remove(path);
    EXPECT_EQ(mkfifo(path.c_str(), 0600), 0) << path;
    return path;
}

TEST(ReaderInputs, FifosAreRefusedByEveryReaderWithoutBlocking) {
    MeshInput mesh;
    mesh.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    mesh.triangles = {{0, 1, 2}};
    const std::pair<std::string, std::function<void(const std::string&)>> readers[] = {
        {"fifo.obj", [](const std::string& p) { (void)ReadObj(p); }},
        {"fifo.ply", [](const std::string& p) { (void)ReadPly(p); }},
        {"fifo.xml", [](const std::string& p) { (void)ReadLandXml(p); }},
        {"fifo.tif", [](const std::string& p) { (void)ReadRaster(p); }},
        {"fifo.gpkg", [](const std::string& p) { (void)ReadOgrTin(p); }},
        {"fifo.asc", [](const std::string& p) { (void)ReadTerrain(p); }},
        {"fifo_mask.tif", [&](const std::string& p) { MarkBlockedByMask(mesh, p); }},
        {"fifo_classes.tif", [&](const std::string& p) { SetMaterialsFromRaster(mesh, p); }},
        {"fifo_areas.gpkg", [&](const std::string& p) { MarkBlockedByPolygons(mesh, p); }},
    };
    for (const auto& [name, read] : readers) {
        const std::string path = MakeFifo(name);
        const std::string message = ErrorWithin(path, [&] { read(path); });
        EXPECT_TRUE(Contains(message, path + ": not a regular file")) << name << ": " << message;
        EXPECT_TRUE(Contains(message, "(a FIFO)")) << name << ": " << message;
    }
}

TEST(ReaderInputs, SocketsAndDevicesAreRefused) {
    const std::string socket_path = ::testing::TempDir() + "terrain.sock";
    fs::remove(socket_path);
    const int fd = socket(AF_UNIX, SOCK_STREAM, 0);
    ASSERT_GE(fd, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    socket_path.copy(address.sun_path, sizeof(address.sun_path) - 1);
    ASSERT_EQ(bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address), 0);
    EXPECT_TRUE(Contains(LoadErrorOf([&] { (void)ReadTerrain(socket_path); }),
                         socket_path + ": not a regular file or a folder (a socket)"));
    close(fd);
    // /dev/zero would be read for ever (OBJ: one endless line); /dev/null is the same kind.
    EXPECT_TRUE(Contains(LoadErrorOf([] { (void)ReadObj("/dev/null"); }),
                         "/dev/null: not a regular file (a character device)"));
    EXPECT_TRUE(Contains(LoadErrorOf([] { (void)ReadRaster("/dev/zero"); }),
                         "/dev/zero: not a regular file or a folder (a character device)"));
}

TEST(ReaderInputs, FoldersAreRefusedByTheTextReadersButLeftToGdal) {
    const std::string dir = ::testing::TempDir() + "folder.obj";
    fs::create_directories(dir);
    EXPECT_TRUE(Contains(LoadErrorOf([&] { (void)ReadObj(dir); }),
                         dir + ": not a regular file (a folder)"));
    EXPECT_TRUE(Contains(LoadErrorOf([&] { (void)ReadPly(dir); }), "(a folder)"));
    EXPECT_TRUE(Contains(LoadErrorOf([&] { (void)ReadLandXml(dir); }), "(a folder)"));
    // Some GDAL drivers read folders: GDAL decides, and says why it cannot.
    const std::string gdal = LoadErrorOf([&] { (void)ReadRaster(dir); });
    EXPECT_TRUE(Contains(gdal, "GDAL cannot open it")) << gdal;
    // And GDAL's virtual paths pass to GDAL untouched.
    const std::string vsi = LoadErrorOf([] { (void)ReadRaster("/vsimem/none.tif"); });
    EXPECT_TRUE(Contains(vsi, "/vsimem/none.tif: GDAL cannot open it")) << vsi;
}

// What a fuzzer does to the hand-parsed formats: random damage to valid files gives a terrain or
// a LoadError, never a crash, a hang or another exception (run under TERRAIN_SANITIZE to see
// reads out of bounds).
TEST(ReaderInputs, RandomDamageToTextFormatsIsALoadErrorOrATerrain) {
    const std::string ply_ascii =
        "ply\nformat ascii 1.0\ncomment x\nelement vertex 4\nproperty float x\nproperty float y\n"
        "property double z\nproperty uchar red\nelement face 2\nproperty list uchar int "
        "vertex_indices\nelement edge 1\nproperty list ushort uint pair\nend_header\n"
        "0 0 1 9\n10 0 2 9\n10 10 3 9\n0 10 4 9\n3 0 1 2\n4 0 2 3 1\n2 0 1\n";
    std::string ply_binary =
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
        "property float y\nproperty float z\nelement face 1\nproperty list uchar uint "
        "vertex_indices\nend_header\n";
    for (const float v : {0.f, 0.f, 1.f, 10.f, 0.f, 2.f, 0.f, 10.f, 3.f})
        ply_binary.append(reinterpret_cast<const char*>(&v), 4);
    ply_binary += '\x03';
    for (const uint32_t i : {0u, 1u, 2u}) ply_binary.append(reinterpret_cast<const char*>(&i), 4);
    const std::string obj =
        "o ground\nv 0 0 1\nv 10 0 2\nv 10 10 3\nv 0 10 4\nvt 0 0\nf 1/1 2/1 3/1\n"
        "f -4//1 -2//1 \\\n -1//1\n";
    const std::string xml =
        "<?xml version=\"1.0\"?>\n<LandXML><Units><Metric linearUnit=\"meter\"/></Units>"
        "<CoordinateSystem epsgCode=\"3067\"/><Surfaces><Surface name=\"g\"><Definition "
        "surfType=\"TIN\"><Pnts><P id=\"1\">0 0 1</P><P id=\"2\">0 10 2</P><P id=\"3\">10 10 "
        "3</P><P id=\"4\">10 0 4</P></Pnts><Faces><F>1 2 3</F><F i=\"1\">1 3 4</F><F>1 3 4 "
        "2</F></Faces></Definition></Surface></Surfaces></LandXML>\n";
    struct Format {
        const char* name;
        const std::string* text;
        std::function<void(const std::string&)> read;
    };
    const Format formats[] = {
        {"fuzz.ply", &ply_ascii, [](const std::string& p) { (void)ReadPly(p); }},
        {"fuzz_binary.ply", &ply_binary, [](const std::string& p) { (void)ReadPly(p); }},
        {"fuzz.obj", &obj, [](const std::string& p) { (void)ReadObj(p); }},
        {"fuzz.xml", &xml, [](const std::string& p) { (void)ReadLandXml(p); }},
    };
    const char* tokens[] = {"-1",       "4294967295", "99999999999999999999",
                            "nan",      "1e999",      " ",
                            "\n",       "\\",         "/",
                            "<",        "&#0;",       "\x80",
                            "\xFF\xFE", "0"};
    std::mt19937_64 rng(7);
    for (const Format& f : formats) {
        for (int round = 0; round < 300; ++round) {
            std::string text = *f.text;
            const int edits = 1 + int(rng() % 3);
            for (int i = 0; i < edits; ++i) {
                const size_t at = rng() % text.size();
                switch (rng() % 4) {
                    case 0:
                        text[at] = static_cast<char>(rng());
                        break;
                    case 1:
                        text.erase(at, 1 + rng() % 8);
                        break;
                    case 2:
                        text.insert(at, tokens[rng() % std::size(tokens)]);
                        break;
                    default:
                        text.resize(at);
                }
                if (text.empty()) text = "x";
            }
            const std::string path = WriteTemp(f.name, text);
            try {
                f.read(path);
            } catch (const LoadError&) {
            } catch (const std::exception& e) {
                ADD_FAILURE() << f.name << " round " << round << ": not a LoadError: " << e.what();
            }
        }
    }
}

}  // namespace
}  // namespace terrain
