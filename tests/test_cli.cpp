// The `bccray` command from outside: exit codes, one-line errors, no partial output, --stats.
#include <doctest/doctest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include "support.hpp"

namespace fs = std::filesystem;

namespace {

struct Run
{
    int code = -1;
    std::string out, err;
};

// Runs bccray with `args` (shell words), capturing stdout and stderr.
Run runBccray(const std::string& args, const std::string& dir)
{
    const std::string errFile = dir + "/stderr.txt";
    const std::string cmd = std::string("'") + BCCRAY_EXE + "' " + args + " 2>'" + errFile + "'";
    Run r;
    FILE* p = popen(cmd.c_str(), "r");
    REQUIRE(p != nullptr);
    std::array<char, 4096> buf{};
    std::size_t n;
    while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0)
        r.out.append(buf.data(), n);
    const int status = pclose(p);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (FILE* e = std::fopen(errFile.c_str(), "r")) {
        while ((n = std::fread(buf.data(), 1, buf.size(), e)) > 0)
            r.err.append(buf.data(), n);
        std::fclose(e);
    }
    return r;
}

int lines(const std::string& s)
{
    int n = 0;
    for (char c : s)
        n += c == '\n';
    return n;
}

bool onlyExpectedFiles(const std::string& dir)
{
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().filename() != "stderr.txt")
            return false;
    return true;
}

} // namespace

TEST_CASE("cli: help exits 0")
{
    const std::string dir = bccray::test::scratchDir("cli-help");
    Run r = runBccray("--help", dir);
    CHECK(r.code == 0);
    CHECK(r.out.find("render") != std::string::npos);
    r = runBccray("render --help", dir);
    CHECK(r.code == 0);
    CHECK(r.out.find("--interp") != std::string::npos);
}

TEST_CASE("cli: bad input gives one line on stderr, exit 2, no output file")
{
    const std::string dir = bccray::test::scratchDir("cli-bad");
    const std::string out = "-o '" + dir + "/out.png' --size 16x16";
    const char* bad[] = {
        "render --no-such-flag",
        "render --grid fcc",
        "render --grid bcc --interp tricubic",
        "render --grid cc --interp sheared",
        "render --shear-axis w",
        "render --shear-sign +",
        "render --adaptive -0.1",
        "render --adaptive 0.1 --adaptive-depth 9",
        "render --grid cc --interp bilinear --eye 3,0,0 --shear-axis y",
        "render --size 0x10",
        "render --size 10",
        "render --step -1",
        "render --step nan",
        "render --res 1",
        "render --background 1,2",
        "render --background 0,0,5",
        "render --eye 1,1 ",
        "render --eye 0,0,0 --center 0,0,0",
        "render --eye 0,0,3 --up 0,0,1",
        "render --eye 3,0,0 --azimuth 10",
        "render --fov 180",
        "render --tf /nonexistent/tf.json",
        "render --backend opencl",
        "bogus-subcommand",
    };
    for (const char* args : bad) {
        CAPTURE(args);
        Run r = runBccray(std::string(args) + " " + out, dir);
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
        CHECK(r.err.rfind("bccray: error: ", 0) == 0);
        CHECK(onlyExpectedFiles(dir));
    }
}

TEST_CASE("cli: malformed transfer function files")
{
    const std::string dir = bccray::test::scratchDir("cli-tf");
    const char* bodies[] = {"", "[", "{}", "[]", "[[0,1,1,1]]", "[[0,1,1,1,2]]", "[[1,0,0,0,0],[0,0,0,0,0]]",
                            "[[0,\"a\",0,0,0]]"};
    int i = 0;
    for (const char* body : bodies) {
        CAPTURE(body);
        const std::string tf = dir + "/tf" + std::to_string(i++) + ".json";
        FILE* f = std::fopen(tf.c_str(), "w");
        REQUIRE(f);
        std::fputs(body, f);
        std::fclose(f);
        Run r = runBccray("render --backend cpu --size 8x8 --tf '" + tf + "' -o '" + dir + "/x.png'", dir);
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
        CHECK(!fs::exists(dir + "/x.png"));
    }
}

TEST_CASE("cli: unwritable output fails before rendering and leaves nothing")
{
    const std::string dir = bccray::test::scratchDir("cli-unwritable");
    Run r = runBccray("render --backend cpu --size 8x8 -o '" + dir + "/no/such/dir/out.png'", dir);
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    CHECK(onlyExpectedFiles(dir));
}

TEST_CASE("cli: render on both backends with --stats, identical PNGs")
{
    const std::string dir = bccray::test::scratchDir("cli-render");
    for (const char* grid : {"cc", "bcc"}) {
        CAPTURE(grid);
        const std::string common = std::string("render --stats --res 24 --size 64x48 --grid ") + grid;
        Run cpu = runBccray(common + " --backend cpu -o '" + dir + "/cpu.png'", dir);
        REQUIRE(cpu.code == 0);
        auto j = nlohmann::json::parse(cpu.out);
        for (const char* key : {"backend", "device", "grid", "interp", "width", "height", "step", "samples",
                                "upload_ms", "render_ms", "total_ms"})
            CHECK_MESSAGE(j.contains(key), key);
        CHECK(j["backend"] == "cpu");
        CHECK(j["grid"] == grid);
        CHECK(j["width"] == 64);
        CHECK(j["height"] == 48);
        CHECK(j["samples"].get<long long>() > 0);

        if (!bccray::test::vulkan())
            continue;
        Run gpu = runBccray(common + " --backend vulkan --validate -o '" + dir + "/gpu.png'", dir);
        REQUIRE_MESSAGE(gpu.code == 0, gpu.err);
        CHECK(gpu.err.empty());
        auto g = nlohmann::json::parse(gpu.out);
        CHECK(g["backend"] == "vulkan");
        CHECK(g["samples"] == j["samples"]);
        // Same bytes: the PNG encoder is deterministic and the images are bit-identical.
        const auto size = fs::file_size(dir + "/cpu.png");
        CHECK(size == fs::file_size(dir + "/gpu.png"));
        FILE* a = std::fopen((dir + "/cpu.png").c_str(), "rb");
        FILE* b = std::fopen((dir + "/gpu.png").c_str(), "rb");
        std::string ba(size, '\0'), bb(size, '\0');
        CHECK(std::fread(ba.data(), 1, size, a) == size);
        CHECK(std::fread(bb.data(), 1, size, b) == size);
        std::fclose(a);
        std::fclose(b);
        CHECK(ba == bb);
    }
}

TEST_CASE("cli: unknown device is a one-line error")
{
    if (!bccray::test::vulkan())
        return;
    const std::string dir = bccray::test::scratchDir("cli-device");
    Run r = runBccray("render --size 8x8 --device no-such-gpu -o '" + dir + "/x.png'", dir);
    CHECK(r.code == 1);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find("no-such-gpu") != std::string::npos);
    CHECK(onlyExpectedFiles(dir));
}
