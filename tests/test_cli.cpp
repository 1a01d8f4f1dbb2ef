// The `bccray` command from outside: exit codes, one-line errors, no partial output, --stats, probe,
// bench, skipping. Scene and volume files: test_cli_files.cpp.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "support.hpp"

namespace fs = std::filesystem;
using namespace bccray::cli_test;

namespace {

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

TEST_CASE("cli: --version prints the project version and exits 0")
{
    // The version is project(VERSION) in CMakeLists.txt; this pins the release (CHANGELOG.md).
    const std::string dir = bccray::test::scratchDir("cli-version");
    Run r = runBccray("--version", dir);
    CHECK(r.code == 0);
    CHECK(r.out == "bccray 0.2.0\n");
    CHECK(r.err.empty());
    // Without a subcommand or --version, one is still required.
    r = runBccray("", dir);
    CHECK(r.code == 2);
    CHECK(r.err.find("subcommand") != std::string::npos);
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
        "render --step 1e40",
        "render --backend cpu --size 16384x16384",
        "render --step 1e-30",
        "render --threads 100000",
        "render --res 2048",
        "render --distance 1e300",
        "render --backend cpu --validate",
        "render --grid bcc --interp bilinear --eye 0,0,4 --up 0,1,0 --shear-axis x",
        "probe --backend cpu --validate --points /dev/null",
        "accuracy --res 40,1",
        "accuracy --points 0",
        "bench --res 1",
        "render --mode mip --classification pre",
        "render --mode iso --adaptive 0.1",
        "render --mode cube",
        "render --shading gouraud",
        "render --shininess 0",
        "render --ambient -1",
        "render --jitter x",
        "render --jitter -1",
        "render --jitter 3 --grid cc --interp bilinear",
        "render --iso-color 2,0,0",
        "render --scene /nonexistent/scene.json",
        "render --volume /nonexistent/volume.nrrd",
        "render --volume /etc/hostname",
        "render --raw-dims 4,4,4 --raw-type uint8",
        "render --volume /etc/hostname --raw-dims 4,4 --raw-type uint8",
        "render --volume /etc/hostname --raw-dims 4,4,4",
        "render --filter sinc",
        "render --center 0,0,0",
        "resample --synth ml --res 8 --grid cc",
        "resample /nonexistent.nii.gz",
        "resample --synth ml --res 8 --type double",
        // A raw layout without its dimensions, and a device for the CPU backend: ignored, they
        // would do something else than the user said.
        "render --raw-type uint8",
        "render --raw-endian big",
        "render --raw-spacing 1,1,2",
        "render --volume /etc/hostname --raw-type uint8",
        "render --backend cpu --device 0",
        "probe --backend cpu --device 0 --points /dev/null",
        "render --backend cpu --fetch hardware",
        "bench --backend both --fetch hardware",
        "bench --skipping --fetch hardware",
        "render --fetch trilinear",
        "render --tf /",
        "probe --backend cpu --points /",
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

TEST_CASE("cli: --fetch hardware renders the schemes that have it through it, the others exactly with a note")
{
    const std::string dir = bccray::test::scratchDir("cli-fetch-hardware");
    const std::string out = " -o '" + dir + "/out.png' --size 24x24 --res 12 --stats";
    struct Case
    {
        const char* args;
        const char* fetch;
        bool note;
    };
    for (const Case& c : {Case{"--grid cc --interp trilinear", "hardware", false},
                          Case{"--grid bcc --interp sheared", "hardware", false},
                          Case{"--grid bcc --interp barycentric", "texel", true},
                          Case{"--grid cc --interp trilinear --classification pre", "texel", true}}) {
        CAPTURE(c.args);
        Run r = runBccray(std::string("render --validate --fetch hardware ") + c.args + out, dir);
        REQUIRE(r.code == 0);
        CHECK(r.out.find(std::string("\"fetch\":\"") + c.fetch + "\"") != std::string::npos);
        CHECK((r.err.find("--fetch hardware:") != std::string::npos) == c.note);
        CHECK(lines(r.err) == (c.note ? 1 : 0));
    }
    // probe: the same values within the bound is test_filtered's; here the note.
    writeFile(dir + "/points.txt", "0.5 0.5 0.5\n");
    Run p = runBccray("probe --validate --fetch hardware --synth ml --res 8 --grid bcc --interp barycentric --points '" +
                          dir + "/points.txt'",
                      dir);
    CHECK(p.code == 0);
    CHECK(lines(p.out) == 1);
    CHECK(p.err.find("is evaluated exactly") != std::string::npos);
}

TEST_CASE("cli: a directory as output is refused before rendering")
{
    const std::string dir = bccray::test::scratchDir("cli-outdir");
    fs::create_directory(dir + "/out.png");
    Run r = runBccray("render --backend cpu --size 8x8 -o '" + dir + "/out.png'", dir);
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    CHECK(fs::is_directory(dir + "/out.png"));
    for (const auto& e : fs::directory_iterator(dir))
        CHECK_MESSAGE(e.path().filename().string().find(".tmp") == std::string::npos, e.path());
}

TEST_CASE("cli: accuracy checks its arguments before printing anything")
{
    const std::string dir = bccray::test::scratchDir("cli-accuracy");
    Run r = runBccray("accuracy --backend cpu --res 40,1", dir);
    CHECK(r.code == 2);
    CHECK(r.out.empty());
}

TEST_CASE("cli: malformed transfer function files")
{
    const std::string dir = bccray::test::scratchDir("cli-tf");
    const char* bodies[] = {"", "[", "{}", "[]", "[[0,1,1,1]]", "[[0,1,1,1,2]]", "[[1,0,0,0,0],[0,0,0,0,0]]",
                            "[[0,\"a\",0,0,0]]", "[[-1e300,1,1,1,0.5],[1e300,1,1,1,0.5]]",
                            "[[0,1,1,1,0.5],[1e-30,1,1,1,0.5]]", "[[1e999,1,1,1,0.5]]"};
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


TEST_CASE("cli: probe prints one value per point, in order, with 9 significant digits")
{
    const std::string dir = bccray::test::scratchDir("cli-probe");
    const std::string pts = dir + "/pts.txt";
    // The origin of the CC lattice at N = 8 is a lattice point: ML(0,0,0) = 0.6 exactly in double,
    // stored as float(0.6) = 0.60000002384 (9 digits: 0.600000024).
    writeFile(pts, "0 0 0\n0.25 -0.5 0.125\n  1e-1\t0.2 -0.3 \n0 0 0\n");
    for (const char* backend : {"cpu", "vulkan"}) {
        CAPTURE(backend);
        if (std::string(backend) == "vulkan" && !bccray::test::vulkan())
            continue;
        Run r = runBccray(std::string("probe --grid cc --interp trilinear --res 8 --backend ") + backend +
                              " --points '" + pts + "'",
                          dir);
        REQUIRE_MESSAGE(r.code == 0, r.err);
        CHECK(lines(r.out) == 4);
        CHECK(r.out.rfind("0.600000024\n", 0) == 0);
        const std::size_t last = r.out.rfind("0.600000024\n");
        CHECK(last == r.out.size() - 12);
    }
    // stdin works the same way; blank lines at the end are fine.
    writeFile(pts, "0 0 0\n0.25 -0.5 0.125\n  1e-1\t0.2 -0.3 \n0 0 0\n\n  \n");
    Run r = runBccray("probe --grid bcc --interp barycentric --res 8 --backend cpu < '" + pts + "'", dir);
    CHECK(r.code == 0);
    CHECK(lines(r.out) == 4);
    // Points far outside the lattice give finite border values, not garbage.
    writeFile(pts, "1e30 0 0\n-3e9 0 0\n0 0 1e20\n");
    r = runBccray("probe --grid bcc --interp sheared --res 8 --backend cpu --points '" + pts + "'", dir);
    CHECK(r.code == 0);
    CHECK(r.out.find("nan") == std::string::npos);
    CHECK(r.out.find("inf") == std::string::npos);
}

TEST_CASE("cli: probe rejects malformed points with the line number, and plane-locked schemes")
{
    const std::string dir = bccray::test::scratchDir("cli-probe-bad");
    const char* bodies[] = {"0 0 0\n1 2\n", "0 0 0\n0 0 0\n1 2 3 4\n", "x y z\n", "0 0 nan\n", "0 0 0\n\n1 1 1\n",
                            "0,0,0\n", "1e39 0 0\n"};
    const char* lineNo[] = {":2:", ":3:", ":1:", ":1:", ":2:", ":1:", ":1:"};
    for (int i = 0; i < 7; ++i) {
        CAPTURE(bodies[i]);
        const std::string pts = dir + "/p" + std::to_string(i) + ".txt";
        writeFile(pts, bodies[i]);
        Run r = runBccray("probe --backend cpu --points '" + pts + "'", dir);
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
        CHECK(r.err.find(lineNo[i]) != std::string::npos);
        CHECK(r.out.empty());
    }
    Run r = runBccray("probe --backend cpu --grid bcc --interp bilinear --points /dev/null", dir);
    CHECK(r.code == 2);
    CHECK(r.err.find("plane-locked") != std::string::npos);
    r = runBccray("probe --backend cpu --points /nonexistent", dir);
    CHECK(r.code == 2);
    r = runBccray("probe --backend cpu --view-dir 0,0,0 --points /dev/null", dir);
    CHECK(r.code == 2);
}

TEST_CASE("cli: plane-locked render reports the step it used and notes an ignored --step")
{
    const std::string dir = bccray::test::scratchDir("cli-planes");
    // Looking down -z at cos(theta) = 1: the BCC plane spacing a/2 = T/sqrt(2) is the step,
    // 0.7071 equivalent CC voxels; with intermediate planes half that.
    Run r = runBccray("render --backend cpu --stats --size 16x16 --grid bcc --interp bilinear --eye 0,0,4 --up 0,1,0 "
                      "--step 0.3 -o '" + dir + "/a.png'", dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    auto j = nlohmann::json::parse(r.out);
    CHECK(j["step"].get<double>() == doctest::Approx(std::sqrt(0.5)).epsilon(1e-9));
    CHECK(r.err.find("--step is ignored") != std::string::npos);
    r = runBccray("render --backend cpu --stats --size 16x16 --grid bcc --interp bilinear-mid --eye 0,0,4 --up 0,1,0 "
                  "-o '" + dir + "/b.png'", dir);
    REQUIRE(r.code == 0);
    CHECK(r.err.empty());
    j = nlohmann::json::parse(r.out);
    CHECK(j["step"].get<double>() == doctest::Approx(std::sqrt(0.125)).epsilon(1e-9));
}

TEST_CASE("cli: bench writes every output with the required columns, and --report-from rewrites them")
{
    const std::string dir = bccray::test::scratchDir("cli-bench");
    const bool vk = bccray::test::vulkan() != nullptr;
    const std::string backend = vk ? "both --validate" : "cpu";
    Run r = runBccray("bench --quick --res 8 --size 24x24 --repeat 1 --points 2000 --backend " + backend + " --out '" +
                          dir + "/b'",
                      dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    for (const char* f : {"results.csv", "results.json", "tables.md", "time_vs_error.png"})
        CHECK_MESSAGE(fs::exists(dir + "/b/" + f), f);
    std::FILE* f = std::fopen((dir + "/b/results.json").c_str(), "r");
    REQUIRE(f);
    std::string text;
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0)
        text.append(buf, n);
    std::fclose(f);
    const auto j = nlohmann::json::parse(text);
    // 3 lattices: CC 6 schemes, BCC 9 schemes twice; one step each in --quick; per backend.
    CHECK(j["rows"].size() == std::size_t((6 + 9 + 9) * (vk ? 2 : 1)));
    for (const auto& row : j["rows"]) {
        for (const char* key : {"grid", "interp", "res", "lattice_samples", "step", "backend", "device", "render_ms",
                                "render_ms_min", "render_ms_max", "samples", "msamples_per_s", "rms", "max_err",
                                "image_rmse", "image_psnr"})
            CHECK_MESSAGE(row.contains(key), key);
        CHECK(row["rms"].get<double>() > 0.0);
        CHECK(row["image_rmse"].get<double>() > 0.0);
        CHECK(row["samples"].get<long long>() > 0);
    }
    Run again = runBccray("bench --report-from '" + dir + "/b/results.json' --out '" + dir + "/c'", dir);
    REQUIRE_MESSAGE(again.code == 0, again.err);
    CHECK(fs::exists(dir + "/c/time_vs_error.png"));
    CHECK(fs::file_size(dir + "/c/results.csv") == fs::file_size(dir + "/b/results.csv"));
}

TEST_CASE("cli: --stats reports rays, samples and macrocells leapt, and --no-skip gives the same PNG")
{
    const std::string dir = bccray::test::scratchDir("cli-skip");
    const std::string tf = dir + "/air.json";
    {
        FILE* f = std::fopen(tf.c_str(), "w");
        REQUIRE(f != nullptr);
        std::fputs("[[0.0, 0,0,0,0], [0.45, 0,0,0,0], [0.6, 1,0.8,0.5,0.4], [1.0, 1,1,1,0.8]]\n", f);
        std::fclose(f);
    }
    for (const char* backend : {"cpu", "vulkan"}) {
        CAPTURE(backend);
        if (std::string(backend) == "vulkan" && !bccray::test::vulkan())
            continue;
        const std::string common =
            std::string("render --stats --res 32 --size 48x48 --tf '") + tf + "' --backend " + backend;
        Run on = runBccray(common + " -o '" + dir + "/on.png'", dir);
        REQUIRE_MESSAGE(on.code == 0, on.err);
        Run off = runBccray(common + " --no-skip -o '" + dir + "/off.png'", dir);
        REQUIRE_MESSAGE(off.code == 0, off.err);
        auto a = nlohmann::json::parse(on.out);
        auto b = nlohmann::json::parse(off.out);
        for (const char* key : {"rays", "rays_in_volume", "samples", "skipping", "macrocells", "macrocells_skippable",
                                "macrocells_leapt"})
            CHECK_MESSAGE(a.contains(key), key);
        CHECK(a["rays"] == 48 * 48);
        CHECK(a["skipping"] == true);
        CHECK(b["skipping"] == false);
        CHECK(a["macrocells_leapt"].get<long long>() > 0);
        CHECK(b["macrocells_leapt"] == 0);
        CHECK(a["samples"].get<long long>() < b["samples"].get<long long>());
        // Rays that miss the box of the occupied cells take no sample with skipping.
        CHECK(a["rays_in_volume"].get<long long>() < b["rays_in_volume"].get<long long>());
        CHECK(fs::file_size(dir + "/on.png") == fs::file_size(dir + "/off.png"));
    }
    if (!bccray::test::vulkan())
        return;
    // The pipeline cache: written to $XDG_CACHE_HOME/bccray, left alone by --no-cache. (ctest runs
    // each test case in a process of its own, so the variable reaches this case's runs only.)
    const std::string cache = dir + "/cache";
    REQUIRE(setenv("XDG_CACHE_HOME", cache.c_str(), 1) == 0);
    Run r = runBccray("render --res 16 --size 16x16 --no-cache -o '" + dir + "/c.png'", dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    CHECK_FALSE(fs::exists(cache + "/bccray"));
    r = runBccray("render --res 16 --size 16x16 -o '" + dir + "/c.png'", dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    bool written = false;
    for (const auto& e : fs::directory_iterator(cache + "/bccray"))
        written = written || (e.path().extension() == ".bin" && fs::file_size(e.path()) > 0);
    CHECK(written);
}

TEST_CASE("cli: bench --skipping reports both grids, the speed-up and an unchanged image")
{
    if (!bccray::test::vulkan())
        return;
    const std::string dir = bccray::test::scratchDir("cli-bench-skip");
    Run r = runBccray("bench --skipping --res 24 --size 32x32 --repeat 1 --validate --out '" + dir + "/b'", dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    for (const char* f : {"skipping.json", "skipping.md"})
        CHECK_MESSAGE(fs::exists(dir + "/b/" + f), f);
    std::FILE* f = std::fopen((dir + "/b/skipping.json").c_str(), "r");
    REQUIRE(f != nullptr);
    std::string text;
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof(buf), f)) > 0;)
        text.append(buf, n);
    std::fclose(f);
    auto j = nlohmann::json::parse(text);
    REQUIRE(j["rows"].size() == 4); // both grids, shaded and not
    for (const auto& row : j["rows"]) {
        CHECK(row["max_float_diff"] == 0.0);
        CHECK(row["speedup"].get<double>() > 0.0);
        CHECK(row["samples_skip"].get<long long>() <= row["samples_no_skip"].get<long long>());
    }
    CHECK(j["rows"][0]["grid"] == "cc");
    CHECK(j["rows"][2]["grid"] == "bcc");
}
