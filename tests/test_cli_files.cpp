// The `bccray` command and files: scene files (--save-scene, --scene), volume files (NRRD, raw,
// NIfTI, non-finite samples, non-UTF-8 names), resample and bench --volume. The rest: test_cli.cpp.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "resample.hpp"
#include "support.hpp"

namespace fs = std::filesystem;
using namespace bccray::cli_test;

namespace {

std::string readFile(const std::string& path)
{
    std::string s;
    if (FILE* f = std::fopen(path.c_str(), "rb")) {
        std::array<char, 4096> buf{};
        std::size_t n;
        while ((n = std::fread(buf.data(), 1, buf.size(), f)) > 0)
            s.append(buf.data(), n);
        std::fclose(f);
    }
    return s;
}

void writeBytes(const std::string& path, const std::string& text)
{
    FILE* f = std::fopen(path.c_str(), "wb");
    REQUIRE(f != nullptr);
    REQUIRE(std::fwrite(text.data(), 1, text.size(), f) == text.size());
    std::fclose(f);
}

} // namespace

TEST_CASE("cli: --save-scene writes the effective scene, and --scene renders it identically")
{
    const std::string dir = bccray::test::scratchDir("cli-scene");
    const std::string common = "render --backend cpu ";
    Run r = runBccray(common + "--res 16 --grid cc --size 24x20 --mode iso --iso 0.45 --iso-color 0.9,0.5,0.2 "
                               "--azimuth 40 --elevation 20 --specular 0.6 --shininess 12 --background 0.1,0.1,0.2 "
                               "-o '" + dir + "/a.png' --save-scene '" + dir + "/scene.json'",
                      dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    const auto scene = nlohmann::json::parse(readFile(dir + "/scene.json"));
    CHECK(scene.at("mode") == "iso");
    CHECK(scene.at("iso") == 0.45);
    CHECK(scene.at("grid") == "cc");
    CHECK(scene.at("size") == nlohmann::json::array({24, 20}));
    CHECK(scene.at("camera").at("azimuth") == 40.0);
    CHECK(scene.at("shading").at("shininess") == 12);
    CHECK(scene.at("volume").at("res") == 16);
    CHECK(scene.at("transfer_function").is_array());
    r = runBccray(common + "--scene '" + dir + "/scene.json' -o '" + dir + "/b.png'", dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    CHECK(readFile(dir + "/a.png") == readFile(dir + "/b.png"));
    // A flag given on the command line overrides the scene.
    r = runBccray(common + "--scene '" + dir + "/scene.json' --size 12x10 --mode dvr --stats -o '" + dir +
                      "/c.png' --save-scene '" + dir + "/c.json'",
                  dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    const auto stats = nlohmann::json::parse(r.out);
    CHECK(stats.at("width") == 12);
    CHECK(stats.at("mode") == "dvr");
    const auto c = nlohmann::json::parse(readFile(dir + "/c.json"));
    CHECK(c.at("size") == nlohmann::json::array({12, 10}));
    CHECK(c.at("iso") == 0.45); // the rest comes from the scene
    // Another grid on the command line takes its default scheme; jitter can be switched off for a
    // plane-locked scheme; the scene and the image cannot be one file.
    r = runBccray(common + "--scene '" + dir + "/scene.json' --grid bcc --jitter 5 --stats -o '" + dir + "/d.png'", dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    CHECK(nlohmann::json::parse(r.out).at("interp") == "sheared");
    r = runBccray(common + "--scene '" + dir + "/scene.json' --jitter 5 --save-scene '" + dir + "/j.json' -o '" + dir +
                      "/e.png'",
                  dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    r = runBccray(common + "--scene '" + dir + "/j.json' --interp bilinear --mode dvr -o '" + dir + "/f.png'", dir);
    CHECK(r.code == 2); // jitter from the scene with a plane-locked scheme
    r = runBccray(common + "--scene '" + dir + "/j.json' --interp bilinear --mode dvr --jitter off -o '" + dir + "/f.png'",
                  dir);
    CHECK_MESSAGE(r.code == 0, r.err);
    r = runBccray(common + "--scene '" + dir + "/scene.json' -o '" + dir + "/g.png' --save-scene '" + dir + "/g.png'", dir);
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
}

TEST_CASE("cli: --clip-box and --clip-planes clip, and their scene keys reproduce the image")
{
    const std::string dir = bccray::test::scratchDir("cli-clip");
    const std::string common = "render --backend cpu --res 16 --size 24x20 ";
    Run r = runBccray(common + "-o '" + dir + "/whole.png' --stats", dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    const auto whole = nlohmann::json::parse(r.out);
    r = runBccray(common + "--clip-box -0.5,-1,-1,1,0.4,1 --clip-planes=-1,0,0.3,0.5 --stats -o '" + dir +
                      "/a.png' --save-scene '" + dir + "/clip.json'",
                  dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    CHECK(nlohmann::json::parse(r.out).at("samples") < whole.at("samples"));
    const auto scene = nlohmann::json::parse(readFile(dir + "/clip.json"));
    CHECK(scene.at("clip").at("box") == nlohmann::json::array({-0.5, -1.0, -1.0, 1.0, 0.4, 1.0}));
    CHECK(scene.at("clip").at("planes") == nlohmann::json::array({nlohmann::json::array({-1.0, 0.0, 0.3, 0.5})}));
    r = runBccray("render --backend cpu --scene '" + dir + "/clip.json' -o '" + dir + "/b.png'", dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    CHECK(readFile(dir + "/a.png") == readFile(dir + "/b.png"));
    CHECK(readFile(dir + "/a.png") != readFile(dir + "/whole.png"));
    for (const char* bad : {"--clip-box 1,2,3", "--clip-box 1,0,0,0,1,1", "--clip-planes 1,0,0", "--clip-planes=0,0,0,1",
                            "--clip-planes '1,0,0,0;1,0,0,0;1,0,0,0;1,0,0,0;1,0,0,0;1,0,0,0;1,0,0,0'"}) {
        CAPTURE(bad);
        r = runBccray(common + bad + " -o '" + dir + "/bad.png'", dir);
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
        CHECK(!fs::exists(dir + "/bad.png"));
    }
    writeBytes(dir + "/s.json", R"({"clip": {"planes": [[1, 0, 0]]}})");
    r = runBccray("render --backend cpu --scene '" + dir + "/s.json' -o '" + dir + "/bad.png'", dir);
    CHECK(r.code == 2);
    CHECK(r.err.find("'clip.planes'") != std::string::npos);
}

TEST_CASE("cli: scene files with unknown keys or wrong types are refused, naming the key")
{
    const std::string dir = bccray::test::scratchDir("cli-scene-bad");
    const struct
    {
        const char* json;
        const char* mentions;
    } cases[] = {
        {R"({"sise": [8, 8]})", "'sise'"},
        {R"({"camera": {"azimut": 3}})", "'camera.azimut'"},
        {R"({"camera": {"azimuth": "north"}})", "'camera.azimuth' must be a number"},
        {R"({"size": [8]})", "'size'"},
        {R"({"size": "8x8"})", "'size'"},
        {R"({"shading": {"shininess": 2.5}})", "'shading.shininess' must be an integer"},
        {R"({"shading": "phong"})", "'shading' must be an object"},
        {R"({"background": [0, 0, "black"]})", "'background'"},
        {R"({"jitter": "seven"})", "'jitter'"},
        {R"({"volume": {"res": 16, "fil": "x"}})", "'volume.fil'"},
        {R"({"mode": "mipp"})", "mode must be dvr, mip or iso"},
        {R"([1, 2])", "JSON object"},
        {R"({"size": [8, 8],)", "not valid JSON"},
        {R"({"transfer_function": 3})", "'transfer_function'"},
        {R"({"camera": {"eye": [3, 0, 0], "azimuth": 10}})", "camera.eye excludes"},
        {R"({"camera": {"up": [0, 0, 1]}})", "need camera.eye"},
        {R"({"volume": {"file": "x.nrrd", "res": 8}})", "volume.file excludes"},
        {R"({"volume": {"res": 18446744073709551611}})", "'volume.res' must be an integer"},
        {R"({"jitter": 4294967296})", "'jitter'"},
    };
    for (const auto& c : cases) {
        CAPTURE(c.json);
        writeBytes(dir + "/s.json", c.json);
        Run r = runBccray("render --backend cpu --scene '" + dir + "/s.json' -o '" + dir + "/out.png'", dir);
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
        CHECK_MESSAGE(r.err.find(c.mentions) != std::string::npos, r.err);
        CHECK(!fs::exists(dir + "/out.png"));
    }
}

TEST_CASE("cli: resample writes a BCC NRRD that render reads, and --stats reports the error against ML")
{
    const std::string dir = bccray::test::scratchDir("cli-resample");
    Run r = runBccray("resample --synth ml --res 24 -o '" + dir + "/ml.nrrd' --stats", dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    const auto j = nlohmann::json::parse(r.out);
    CHECK(j.at("filter") == "bspline3");
    CHECK(j.at("sample_ratio").get<double>() == doctest::Approx(0.707).epsilon(0.05));
    CHECK(j.at("ml_points").get<int>() > 1000);
    // The error the engine computes for the same resampling (test_resample checks its values and
    // convergence order); at N = 24 the rings are barely resolved, hence 0.07.
    auto cc = bccray::synthMarschnerLobb(bccray::Grid::CC, 24);
    REQUIRE(cc.ok());
    auto lattice = bccray::bccLatticeFor(cc->lattice);
    REQUIRE(lattice.ok());
    auto e = bccray::resampleErrorOnMarschnerLobb(*cc, *lattice, bccray::ResampleFilter::CubicBSpline);
    REQUIRE(e.ok());
    CHECK(j.at("ml_points").get<std::size_t>() == e->points);
    CHECK(j.at("ml_rms").get<double>() == doctest::Approx(e->rms).epsilon(1e-6));
    CHECK(j.at("ml_max").get<double>() == doctest::Approx(e->max).epsilon(1e-6));
    r = runBccray("render --backend cpu --volume '" + dir + "/ml.nrrd' --size 16x16 --stats -o '" + dir + "/a.png'", dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    const auto s = nlohmann::json::parse(r.out);
    CHECK(s.at("grid") == "bcc");
    CHECK(s.at("interp") == "sheared");
    // A BCC file cannot be rendered on cc (bccray resamples CC to BCC only).
    r = runBccray("render --backend cpu --volume '" + dir + "/ml.nrrd' --grid cc -o '" + dir + "/b.png'", dir);
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
}

TEST_CASE("cli: a raw uint16 volume renders, in its own type, on cc and resampled to bcc")
{
    const std::string dir = bccray::test::scratchDir("cli-raw");
    std::string bytes;
    const int n = 20;
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const double d = std::sqrt(double((i - 10) * (i - 10) + (j - 10) * (j - 10) + (k - 10) * (k - 10)));
                const int v = std::max(0, 4000 - int(400.0 * d));
                bytes.push_back(char(v >> 8)); // big endian
                bytes.push_back(char(v & 255));
            }
    writeBytes(dir + "/ball.raw", bytes);
    writeBytes(dir + "/tf.json", "[[0,0,0,0,0],[1000,1,0.5,0.2,0.05],[4000,1,1,1,0.8]]");
    const std::string raw = "--volume '" + dir + "/ball.raw' --raw-dims 20,20,20 --raw-type uint16 --raw-endian big "
                            "--raw-spacing 1,1,2 --tf '" + dir + "/tf.json' --size 16x16 --stats ";
    Run r = runBccray("render --backend cpu " + raw + "-o '" + dir + "/cc.png'", dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    auto s = nlohmann::json::parse(r.out);
    CHECK(s.at("grid") == "cc");
    CHECK(s.at("voxel_type") == "uint16");
    CHECK(s.at("upload_bytes") == 2 * n * n * n);
    r = runBccray("render --backend cpu --grid bcc " + raw + "-o '" + dir + "/bcc.png'", dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    CHECK(r.err.find("resampled CC 20x20x20 to BCC") != std::string::npos);
    s = nlohmann::json::parse(r.out);
    CHECK(s.at("grid") == "bcc");
    CHECK(s.at("voxel_type") == "uint16");
    CHECK(s.at("lattice_samples").get<double>() == doctest::Approx(0.707 * n * n * n).epsilon(0.1));
}

TEST_CASE("cli: bench --volume times every scheme on a file and its BCC resampling, image error against CC")
{
    const std::string dir = bccray::test::scratchDir("cli-bench-volume");
    // A hand-written attached NRRD: a soft ball, uint8, 14^3.
    std::string nrrd = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 14 14 14\nspacings: 1 1 1.5\nencoding: raw\n\n";
    for (int k = 0; k < 14; ++k)
        for (int j = 0; j < 14; ++j)
            for (int i = 0; i < 14; ++i) {
                const double d = std::sqrt(double((i - 7) * (i - 7) + (j - 7) * (j - 7) + (k - 7) * (k - 7)));
                nrrd.push_back(char(std::max(0, 250 - int(35.0 * d))));
            }
    writeBytes(dir + "/ball.nrrd", nrrd);
    const bool vk = bccray::test::vulkan() != nullptr;
    const std::string backend = vk ? "both --validate" : "cpu";
    Run r = runBccray("bench --quick --volume '" + dir + "/ball.nrrd' --size 20x20 --repeat 1 --backend " + backend +
                          " --out '" + dir + "/b'",
                      dir);
    REQUIRE_MESSAGE(r.code == 0, r.err);
    for (const char* f : {"results.csv", "results.json", "tables.md", "time_vs_error.png"})
        CHECK_MESSAGE(fs::exists(dir + "/b/" + f), f);
    const auto j = nlohmann::json::parse(readFile(dir + "/b/results.json"));
    CHECK(j["meta"]["volume"] == "ball.nrrd");
    // CC: 6 schemes, BCC: 9, one step each in --quick; per backend.
    REQUIRE(j["rows"].size() == std::size_t((6 + 9) * (vk ? 2 : 1)));
    std::size_t ccSamples = 0, bccSamples = 0;
    for (const auto& row : j["rows"]) {
        CAPTURE(row.dump());
        CHECK(row["res"] == 0);
        CHECK(row["samples"].get<long long>() > 0);
        CHECK(row["cc_trilinear_ms"].get<double>() > 0.0);
        (row["lattice"] == "cc-volume" ? ccSamples : bccSamples) = row["stored_samples"].get<std::size_t>();
        // Every image differs from the fine CC trilinear reference, but not wildly.
        CHECK(row["image_rmse"].get<double>() > 0.0);
        CHECK(row["image_rmse"].get<double>() < 0.2);
    }
    CHECK(ccSamples == 14 * 14 * 14);
    CHECK(double(bccSamples) / double(ccSamples) == doctest::Approx(0.707).epsilon(0.1));
    const std::string tables = readFile(dir + "/b/tables.md");
    CHECK(tables.find("bench --volume") != std::string::npos);
    CHECK(tables.find("ball.nrrd") != std::string::npos);
    // A BCC volume or a missing file is refused.
    r = runBccray("bench --volume '" + dir + "/none.nrrd' --out '" + dir + "/c'", dir);
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
}

TEST_CASE("cli: NaN or Inf samples in a float volume are refused, naming the first, unless --non-finite zero")
{
    const std::string dir = bccray::test::scratchDir("cli-nonfinite");
    std::vector<float> v(6 * 5 * 4, 0.25f);
    v[3 + 6 * (2 + 5 * 1)] = std::numeric_limits<float>::quiet_NaN(); // index (3, 2, 1) = 45
    v[100] = std::numeric_limits<float>::infinity();
    writeBytes(dir + "/v.raw", std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float)));
    const std::string raw = "--volume '" + dir + "/v.raw' --raw-dims 6,5,4 --raw-type float32 --size 8x8 ";
    Run r = runBccray("render --backend cpu " + raw + "-o '" + dir + "/a.png'", dir);
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    CHECK_MESSAGE(r.err.find("sample 45 (index 3,2,1) is NaN") != std::string::npos, r.err);
    CHECK(!fs::exists(dir + "/a.png"));
    r = runBccray("render --backend cpu " + raw + "--non-finite zero -o '" + dir + "/a.png'", dir);
    CHECK_MESSAGE(r.code == 0, r.err);
    CHECK(r.err.find("replaced 2 non-finite samples by 0") != std::string::npos);
    CHECK(fs::exists(dir + "/a.png"));
    r = runBccray("render --backend cpu " + raw + "--non-finite keep -o '" + dir + "/b.png'", dir);
    CHECK(r.code == 2);
}

TEST_CASE("cli: resample refuses an output it cannot write before resampling")
{
    const std::string dir = bccray::test::scratchDir("cli-resample-bad");
    fs::create_directory(dir + "/dir.nrrd");
    for (const std::string& out : {dir + "/out.png", dir + "/dir.nrrd", dir + "/no/such/dir/out.nrrd"}) {
        CAPTURE(out);
        Run r = runBccray("resample --synth ml --res 8 -o '" + out + "'", dir);
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
        CHECK(!fs::exists(dir + "/out.png"));
        CHECK(fs::is_empty(dir + "/dir.nrrd"));
    }
}

TEST_CASE("cli: a volume path that is not UTF-8: --save-scene refused before rendering, --stats replaces the bytes")
{
    const std::string dir = bccray::test::scratchDir("cli-non-utf8");
    const std::string vol = dir + "/v\xff.raw"; // Linux allows any bytes in a name, JSON only UTF-8
    writeFile(vol, std::string(8, '\x40'));
    const std::string in = "render --backend cpu --size 8x8 --volume '" + vol + "' --raw-dims 2,2,2 --raw-type uint8 ";
    Run r = runBccray(in + "--save-scene '" + dir + "/s.json' -o '" + dir + "/o.png'", dir);
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    CHECK(!fs::exists(dir + "/o.png"));
    CHECK(!fs::exists(dir + "/s.json"));
    r = runBccray(in + "--stats -o '" + dir + "/o.png'", dir);
    CHECK(r.code == 0);
    CHECK(nlohmann::json::parse(r.out, nullptr, false).is_object());
    CHECK(fs::exists(dir + "/o.png"));
}

TEST_CASE("cli: a NIfTI file nifticlib would print about (unknown datatype, short header) gives one line")
{
    const std::string dir = bccray::test::scratchDir("cli-nifti-bad");
    // A NIfTI-1 .nii: 2x2x2 samples of datatype 9999 (none), then the same header cut short.
    std::string nii(352 + 8, '\0');
    auto put16 = [&](std::size_t at, std::int16_t v) { std::memcpy(&nii[at], &v, 2); };
    const std::int32_t headerSize = 348;
    std::memcpy(&nii[0], &headerSize, 4);
    for (int i = 0; i < 4; ++i)
        put16(40 + 2 * std::size_t(i), std::int16_t(i == 0 ? 3 : 2));
    put16(70, 9999);
    put16(72, 8);
    const float one = 1.0f, offset = 352.0f;
    for (int i = 0; i < 4; ++i)
        std::memcpy(&nii[76 + 4 * std::size_t(i)], &one, 4);
    std::memcpy(&nii[108], &offset, 4);
    std::memcpy(&nii[344], "n+1", 4);
    writeFile(dir + "/dt.nii", nii);
    writeFile(dir + "/short.nii", nii.substr(0, 200));
    for (const char* name : {"/dt.nii", "/short.nii"}) {
        CAPTURE(name);
        Run r = runBccray("render --backend cpu --size 8x8 --volume '" + dir + name + "' -o '" + dir + "/o.png'", dir);
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
        CHECK(r.err.rfind("bccray: error: ", 0) == 0);
        CHECK(!fs::exists(dir + "/o.png"));
    }
}
