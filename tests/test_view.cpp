// `bccray view` in a window on an X server of its own (xvfb-run), presenting through lavapipe:
// the image at rest is `bccray render`'s byte for byte, scripted input changes the view and the
// saved scene reproduces it, a resize keeps rendering, the panel draws, the validation layer stays
// silent through teardown (--validate: exit 3 otherwise), and without a display the command says so.
#include <doctest/doctest.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "scratch.hpp"

namespace fs = std::filesystem;
using namespace bccray::cli_test;

namespace {

// Runs `bccray view ARGS` under xvfb-run (a server per run, -a picks a free display number).
Run view(const std::string& args, const std::string& dir)
{
    return runBccray("view " + args, dir, std::string("'") + BCCRAY_XVFB_RUN + "' -a -s '-screen 0 640x480x24'");
}

std::vector<char> bytes(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return std::vector<char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// A PNG's width and height (its IHDR chunk).
std::pair<int, int> pngSize(const std::string& path)
{
    const std::vector<char> b = bytes(path);
    REQUIRE(b.size() > 24);
    auto be = [&](std::size_t i) {
        return int(std::uint8_t(b[i])) << 24 | int(std::uint8_t(b[i + 1])) << 16 | int(std::uint8_t(b[i + 2])) << 8 |
               int(std::uint8_t(b[i + 3]));
    };
    return {be(16), be(20)};
}

} // namespace

TEST_CASE("view: at rest, without the panel, the presented image is bccray render's byte for byte")
{
    const std::string dir = bccray::test::scratchDir("view-rest");
    const char* scenes[] = {
        "--synth ml --res 24 --grid cc --interp trilinear --size 80x56",
        "--synth ml --res 24 --interp sheared --size 72x64 --azimuth 120 --elevation -20",
        "--synth ml --res 24 --grid cc --interp catmull-rom --size 64x64 --mode iso --iso 0.5",
        "--synth ml --res 24 --interp barycentric --size 64x48 --mode mip --shading none",
    };
    int i = 0;
    for (const std::string scene : scenes) {
        CAPTURE(scene);
        const std::string rendered = dir + "/render" + std::to_string(i) + ".png";
        const std::string shown = dir + "/view" + std::to_string(i) + ".png";
        ++i;
        Run r = runBccray("render " + scene + " -o '" + rendered + "'", dir);
        CAPTURE(r.err);
        REQUIRE(r.code == 0);
        r = view(scene + " --no-panel --validate --frames 3 --screenshot '" + shown + "'", dir);
        CAPTURE(r.err);
        REQUIRE(r.code == 0);
        CHECK(bytes(shown) == bytes(rendered));
    }
}

TEST_CASE("view: a scripted drag changes the view, its saved scene renders it, a resize keeps rendering")
{
    const std::string dir = bccray::test::scratchDir("view-script");
    writeFile(dir + "/script.txt",
              "# orbit, zoom and pan, then a resize\n"
              "screenshot " + dir + "/before.png\n"
              "drag 50 30 70 34 200\n"
              "scroll 1\n"
              "drag 40 30 34 26 100 right\n"
              "screenshot " + dir + "/after.png\n"
              "save-scene " + dir + "/after.json\n"
              "resize 100 70\n"
              "wait 50\n"
              "screenshot " + dir + "/resized.png\n"
              "close\n");
    Run r = view("--synth ml --res 24 --size 80x60 --no-panel --validate --script '" + dir + "/script.txt'", dir);
    CAPTURE(r.err);
    REQUIRE(r.code == 0);
    CHECK(bytes(dir + "/before.png") != bytes(dir + "/after.png"));
    CHECK(pngSize(dir + "/after.png") == std::pair(80, 60));
    CHECK(pngSize(dir + "/resized.png") == std::pair(100, 70));
    // The saved scene reproduces the view exactly.
    r = runBccray("render --scene '" + dir + "/after.json' -o '" + dir + "/after-render.png'", dir);
    REQUIRE(r.code == 0);
    CHECK(bytes(dir + "/after-render.png") == bytes(dir + "/after.png"));
}

// The default scene is BCC sheared, whose macrocells the viewer keeps per stack axis (their
// margins differ, and prepareFrame refuses a grid built for another axis): a view turned from stack
// axis x (azimuth 30, elevation 35) to z (elevation 51) still renders, equal to its saved scene.
TEST_CASE("view: a view turned onto another stack axis skips with that axis's macrocells")
{
    const std::string dir = bccray::test::scratchDir("view-axis");
    writeFile(dir + "/script.txt",
              "drag 40 10 40 50 200\n" // 40 pixels up: 16 degrees of elevation
              "screenshot " + dir + "/turned.png\n"
              "save-scene " + dir + "/turned.json\n"
              "close\n");
    Run r = view("--synth ml --res 24 --size 80x60 --no-panel --validate --script '" + dir + "/script.txt'", dir);
    CAPTURE(r.err);
    REQUIRE(r.code == 0);
    // The view did turn (a refused frame would have put the last one back).
    const nlohmann::json scene = nlohmann::json::parse(std::ifstream(dir + "/turned.json"));
    CHECK(scene["camera"]["elevation"].get<double>() > 47.0);
    r = runBccray("render --scene '" + dir + "/turned.json' --stats -o '" + dir + "/turned-render.png'", dir);
    REQUIRE(r.code == 0);
    CHECK(r.out.find("\"skipping\":true") != std::string::npos);
    CHECK(bytes(dir + "/turned-render.png") == bytes(dir + "/turned.png"));
}

TEST_CASE("view: switching grid, scheme and mode reloads, and the view still equals its saved scene's render")
{
    const std::string dir = bccray::test::scratchDir("view-switch");
    writeFile(dir + "/script.txt",
              "scene {\"grid\": \"cc\", \"interp\": \"catmull-rom\"}\n"
              "screenshot " + dir + "/cc.png\n"
              "save-scene " + dir + "/cc.json\n"
              "scene {\"grid\": \"bcc\", \"interp\": \"box-spline\", \"mode\": \"mip\", \"clip\": {\"box\": [-1, -1, -1, 0.5, 0.5, 1]}}\n"
              "screenshot " + dir + "/bcc.png\n"
              "save-scene " + dir + "/bcc.json\n"
              "scene {\"interp\": \"nosuch\"}\n" // refused: the view stays as it is
              "screenshot " + dir + "/same.png\n"
              "close\n");
    Run r = view("--synth ml --res 20 --size 64x48 --no-panel --validate --script '" + dir + "/script.txt'", dir);
    CAPTURE(r.err);
    REQUIRE(r.code == 0);
    for (const char* name : {"cc", "bcc"}) {
        CAPTURE(name);
        const std::string base = dir + "/" + name;
        r = runBccray("render --scene '" + base + ".json' -o '" + base + "-render.png'", dir);
        REQUIRE(r.code == 0);
        CHECK(bytes(base + "-render.png") == bytes(base + ".png"));
    }
    CHECK(bytes(dir + "/cc.png") != bytes(dir + "/bcc.png"));
    CHECK(bytes(dir + "/same.png") == bytes(dir + "/bcc.png"));
}

TEST_CASE("view: the panel draws over the image, and closing leaves nothing behind")
{
    const std::string dir = bccray::test::scratchDir("view-panel");
    Run r = runBccray("render --synth ml --res 24 --size 400x300 -o '" + dir + "/render.png'", dir);
    REQUIRE(r.code == 0);
    r = view("--synth ml --res 24 --size 400x300 --validate --frames 2 --screenshot '" + dir + "/panel.png'", dir);
    CAPTURE(r.err);
    REQUIRE(r.code == 0);
    CHECK(pngSize(dir + "/panel.png") == std::pair(400, 300));
    CHECK(bytes(dir + "/panel.png") != bytes(dir + "/render.png"));
    CHECK(r.err.empty());
}

TEST_CASE("view: refused input and a missing display give one line and a non-zero exit")
{
    const std::string dir = bccray::test::scratchDir("view-errors");
    writeFile(dir + "/bad.txt", "wait 10\ndrag 1 2 3\n");
    Run r = view("--synth ml --res 16 --script '" + dir + "/bad.txt'", dir);
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find("bad.txt:2") != std::string::npos);
    r = view("--synth ml --res 16 --screenshot '" + dir + "/x.png'", dir);
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    CHECK_FALSE(fs::exists(dir + "/x.png"));
    // No X server: GLFW cannot start, and the command says why.
    const std::string cmd = std::string("env -u DISPLAY -u WAYLAND_DISPLAY '") + BCCRAY_EXE +
                            "' view --synth ml --res 16 --frames 1 2>'" + dir + "/stderr.txt'";
    const int status = std::system(cmd.c_str());
    CHECK(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 1);
    std::ifstream e(dir + "/stderr.txt");
    const std::string err((std::istreambuf_iterator<char>(e)), std::istreambuf_iterator<char>());
    CHECK(lines(err) == 1);
    CHECK(err.find("display") != std::string::npos);
}
