// The tf-pack command as a user runs it: exit codes (0 done, 1 a fault, 2 a usage error), every
// option there, messages escaped, and no hang on a FIFO.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct Outcome {
    int code = -1;
    std::string out, err;
};

std::string Quote(const std::string& arg) {
    std::string q = "'";
    for (char c : arg) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

std::string Temp(const std::string& name) {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    return (fs::path(::testing::TempDir()) / (std::string("tf_pack.") + test->name() + "." + name))
        .string();
}

// Runs tf-pack with `args` under timeout(1), so that a hang fails instead of blocking.
Outcome TfPack(const std::vector<std::string>& args) {
    const std::string err_path = Temp("stderr");
    std::string command = "timeout 30 " + Quote(TF_PACK);
    for (const std::string& a : args) command += " " + Quote(a);
    command += " 2>" + Quote(err_path);
    Outcome run;
    FILE* pipe = popen(command.c_str(), "r");
    if (pipe == nullptr) return run;
    char buffer[4096];
    for (size_t n; (n = fread(buffer, 1, sizeof buffer, pipe)) > 0;) run.out.append(buffer, n);
    const int status = pclose(pipe);
    run.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::ifstream err(err_path, std::ios::binary);
    std::stringstream text;
    text << err.rdbuf();
    run.err = text.str();
    return run;
}

bool Contains(const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
}

TEST(TfPack, AMosaicOfTilesThatDoNotExistFailsNamingTheFirst) {
    // Several inputs are one mosaic (tests/loader/mosaic_test.cpp builds real ones).
    const Outcome run = TfPack({"build", "a.tif", "b.tif", "-o", "x.pack"});
    EXPECT_EQ(run.code, 1) << run.err;
    EXPECT_TRUE(Contains(run.err, "a.tif: no such file (a mosaic tile)")) << run.err;
}

TEST(TfPack, UsageErrorsExit2WithAMessage) {
    const std::vector<std::vector<std::string>> cases = {
        {},
        {"frobnicate"},
        {"build", "dem.tif"},
        {"build", "dem.tif", "-o", "x.pack", "--band", "0"},
        {"build", "dem.tif", "-o", "x.pack", "--tin-error", "nan"},
        {"build", "dem.tif", "-o", "x.pack", "--shard-size", "-1"},
        {"build", "dem.tif", "-o", "x.pack", "--max-memory", "12X"},
        {"build", "dem.tif", "-o", "x.pack", "--bogus"},
        {"info"},
        {"verify", "a.pack", "b.pack"},
    };
    for (const auto& args : cases) {
        const Outcome run = TfPack(args);
        std::string joined;
        for (const std::string& a : args) joined += a + " ";
        EXPECT_EQ(run.code, 2) << joined << "\n" << run.err;
        EXPECT_TRUE(Contains(run.err, "tf-pack")) << joined << "\n" << run.err;
        EXPECT_TRUE(run.out.empty()) << joined << "\n" << run.out;
    }
    EXPECT_TRUE(Contains(TfPack({"frobnicate"}).err, "unknown command 'frobnicate'"));
    EXPECT_TRUE(Contains(TfPack({"build", "dem.tif"}).err, "--output is required"));
}

TEST(TfPack, HelpExits0AndListsEveryOption) {
    const Outcome top = TfPack({"--help"});
    EXPECT_EQ(top.code, 0);
    for (const char* command : {"build", "info", "verify"})
        EXPECT_TRUE(Contains(top.out, command)) << top.out;
    const Outcome build = TfPack({"build", "--help"});
    EXPECT_EQ(build.code, 0);
    for (const char* option : {"--output", "--band", "--tin-error", "--tin-triangles", "--blocked",
                               "--blocked-mask", "--materials", "--shard-size", "--max-memory"})
        EXPECT_TRUE(Contains(build.out, option)) << option << "\n" << build.out;
    EXPECT_EQ(TfPack({"verify", "--help"}).code, 0);
}

TEST(TfPack, BuildInfoVerifyWithEveryOptionAndFaultsExit1) {
    const std::string pack = Temp("grid.pack");
    fs::remove_all(pack);
    const Outcome build =
        TfPack({"build", TERRAIN_DEFAULT_GRID, "-o", pack, "--band", "1", "--tin-triangles", "500",
                "--shard-size", "2000", "--max-memory", "1G"});
    ASSERT_EQ(build.code, 0) << build.err;
    EXPECT_TRUE(Contains(build.out, ": 49") || Contains(build.out, "triangles")) << build.out;
    const Outcome info = TfPack({"info", pack});
    EXPECT_EQ(info.code, 0) << info.err;
    EXPECT_TRUE(Contains(info.out, "tin_triangles=500")) << info.out;
    EXPECT_EQ(TfPack({"verify", pack}).code, 0);

    const Outcome missing = TfPack({"build", "/nonexistent/dem.tif", "-o", Temp("x.pack")});
    EXPECT_EQ(missing.code, 1);
    EXPECT_TRUE(Contains(missing.err, "/nonexistent/dem.tif")) << missing.err;
    EXPECT_EQ(TfPack({"info", "/nonexistent.pack"}).code, 1);
}

TEST(TfPack, MaxMemoryRefusesAnInputFromItsDeclaredSize) {
    // The bundled 237 x 188 grid needs about 16 MiB to build.
    const Outcome run =
        TfPack({"build", TERRAIN_DEFAULT_GRID, "-o", Temp("x.pack"), "--max-memory", "4M"});
    EXPECT_EQ(run.code, 1);
    EXPECT_TRUE(Contains(run.err,
                         "237 x 188 samples (4.46e+04) would need about 16.1 MiB to "
                         "build, over the memory budget of 4 MiB (--max-memory)"))
        << run.err;
}

TEST(TfPack, MessagesFromFilesAndArgumentsArePrintedEscaped) {
    const std::string obj = Temp("escape.obj");
    std::ofstream(obj) << "v 0 0 0\nv 1 0 \x1B[2J\n";
    const Outcome bad_line = TfPack({"build", obj, "-o", Temp("x.pack")});
    EXPECT_EQ(bad_line.code, 1);
    EXPECT_TRUE(Contains(bad_line.err, ":2: '\\x1B[2J' is not a finite number")) << bad_line.err;
    EXPECT_EQ(bad_line.err.find('\x1B'), std::string::npos);

    const Outcome bad_name =
        TfPack({"build", "/nonexistent/\x1B]0;x\x07.tif", "-o", Temp("x.pack")});
    EXPECT_EQ(bad_name.code, 1);
    EXPECT_TRUE(Contains(bad_name.err, "/nonexistent/\\x1B]0;x\\x07.tif")) << bad_name.err;
    EXPECT_EQ(bad_name.err.find('\x1B'), std::string::npos);

    const Outcome bad_option = TfPack({"build", "a.tif", "-o", "x.pack", "--\x1B[2J"});
    EXPECT_EQ(bad_option.code, 2);
    EXPECT_EQ(bad_option.err.find('\x1B'), std::string::npos) << bad_option.err;
    const Outcome bad_command = TfPack({"\x1B[2J"});
    EXPECT_EQ(bad_command.code, 2);
    EXPECT_TRUE(Contains(bad_command.err, "unknown command '\\x1B[2J'")) << bad_command.err;
}

TEST(TfPack, VerifyAndInfoOfAPackWithAFifoFailWithoutHanging) {
    const std::string pack = Temp("fifo.pack");
    fs::remove_all(pack);
    ASSERT_EQ(TfPack({"build", TERRAIN_DEFAULT_GRID, "-o", pack}).code, 0);
    const std::string manifest = (fs::path(pack) / "manifest.tfp").string();
    fs::remove(manifest);
    ASSERT_EQ(mkfifo(manifest.c_str(), 0600), 0);
    for (const char* command : {"verify", "info"}) {
        const Outcome run = TfPack({command, pack});
        EXPECT_EQ(run.code, 1) << command << " (124: timed out)\n" << run.err;
        EXPECT_TRUE(Contains(run.err, manifest + " is not a regular file (a FIFO)")) << run.err;
    }
}

TEST(TfPack, ABlockedMaskOverPartOfTheTerrainIsAWarning) {
    // The bundled grid's ESRI header, cut to its western columns: covers part of the terrain.
    std::ifstream in(TERRAIN_DEFAULT_GRID);
    std::string line, mask_text;
    int columns = 0;
    for (int i = 0; i < 6 && std::getline(in, line); ++i) {
        if (line.rfind("ncols", 0) == 0) {
            columns = std::stoi(line.substr(5));
            line = "ncols " + std::to_string(columns / 2);
        }
        mask_text += line + "\n";
    }
    ASSERT_GT(columns, 0);
    while (std::getline(in, line)) {
        std::istringstream values(line);
        std::string v;
        for (int c = 0; c < columns / 2 && values >> v; ++c) mask_text += "1 ";
        mask_text += "\n";
    }
    const std::string mask = Temp("mask.asc");
    std::ofstream(mask) << mask_text;
    const Outcome run =
        TfPack({"build", TERRAIN_DEFAULT_GRID, "-o", Temp("mask.pack"), "--blocked-mask", mask});
    EXPECT_EQ(run.code, 0) << run.err;
    EXPECT_TRUE(Contains(run.err, "tf-pack: warning: " + mask + " covers ")) << run.err;
    EXPECT_TRUE(Contains(run.err, "the others stay as they were (not blocked)")) << run.err;
}

}  // namespace
