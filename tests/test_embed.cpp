// An application that embeds bccray on its own Vulkan objects (tests/embed/embed_example.cpp),
// built against the installed package and as a subdirectory (tests/CMakeLists.txt, label embed),
// renders the same pixels as `bccray render`, with the validation layer reporting nothing.
#include <doctest/doctest.h>

#include <array>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>
#include <sys/wait.h>

#define STB_IMAGE_IMPLEMENTATION
#define STB_IMAGE_STATIC
#include <stb/stb_image.h>

#include "support.hpp"

namespace {

// Runs a shell command line; returns its exit code, stderr in `err`.
int run(const std::string& cmd, const std::string& dir, std::string& err)
{
    const std::string errFile = dir + "/stderr.txt";
    const int status = std::system((cmd + " >/dev/null 2>'" + errFile + "'").c_str());
    err.clear();
    if (FILE* e = std::fopen(errFile.c_str(), "r")) {
        std::array<char, 4096> buf{};
        std::size_t n;
        while ((n = std::fread(buf.data(), 1, buf.size(), e)) > 0)
            err.append(buf.data(), n);
        std::fclose(e);
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct Png
{
    int width = 0, height = 0;
    std::vector<unsigned char> rgba;
};

Png load(const std::string& path)
{
    Png p;
    int channels = 0;
    unsigned char* data = stbi_load(path.c_str(), &p.width, &p.height, &channels, 4);
    REQUIRE_MESSAGE(data != nullptr, "cannot decode " << path);
    p.rgba.assign(data, data + std::size_t(p.width) * std::size_t(p.height) * 4);
    stbi_image_free(data);
    return p;
}

// The example's image and `bccray render`'s for one scene, decoded and compared byte for byte.
void checkSameImage(const std::string& example, const std::string& name, const std::string& env, const char* grid,
                    int n, int width, int height, const std::string& interp)
{
    if (!bccray::test::vulkan())
        return;
    REQUIRE_MESSAGE(std::filesystem::exists(example), example << " was not built (embed/build_* tests)");
    const std::string dir = bccray::test::scratchDir(name);
    const std::string size = std::to_string(width) + "x" + std::to_string(height);
    std::string err;
    const std::string embedded = dir + "/embed.png", command = dir + "/render.png";
    int code = run(env + " BCCRAY_EMBED_VALIDATE=1 '" + example + "' '" + embedded + "' " + grid + " " +
                       std::to_string(n) + " " + size + " " + interp,
                   dir, err);
    INFO("embed_example stderr: " << err);
    REQUIRE(code == 0);
    CHECK(err.empty());
    code = run(std::string("'") + BCCRAY_EXE + "' render --validate --grid " + grid + " --res " + std::to_string(n) +
                   " --size " + size + (interp.empty() ? "" : " --interp " + interp) + " -o '" + command + "'",
               dir, err);
    INFO("bccray render stderr: " << err);
    REQUIRE(code == 0);

    const Png a = load(embedded), b = load(command);
    REQUIRE(a.width == width);
    REQUIRE(a.height == height);
    REQUIRE(b.width == width);
    REQUIRE(b.height == height);
    std::size_t differing = 0, first = a.rgba.size();
    for (std::size_t i = 0; i < a.rgba.size(); ++i)
        if (a.rgba[i] != b.rgba[i]) {
            ++differing;
            first = std::min(first, i);
        }
    INFO("first difference at pixel (" << (first / 4) % std::size_t(width) << ", " << (first / 4) / std::size_t(width)
                                       << ")");
    CHECK(differing == 0);
    // Not all background: the scene is in view.
    std::size_t lit = 0;
    for (std::size_t i = 0; i < a.rgba.size(); i += 4)
        lit += (a.rgba[i] | a.rgba[i + 1] | a.rgba[i + 2]) != 0;
    CHECK(lit > a.rgba.size() / 4 / 10);
}

} // namespace

// Staged uploads: the volume goes through the copies recorded into the application's command
// buffer, as on a discrete GPU.
TEST_CASE("embed: the installed package's example renders what bccray render does (bcc, staged upload)")
{
    checkSameImage(BCCRAY_EMBED_INSTALLED_EXE, "embed-installed", "BCCRAY_EMBED_STAGE_UPLOADS=1", "bcc", 32, 96, 72, "");
}

TEST_CASE("embed: the subdirectory build's example renders what bccray render does (cc)")
{
    checkSameImage(BCCRAY_EMBED_SUBDIRECTORY_EXE, "embed-subdirectory", "", "cc", 24, 64, 48, "trilinear");
}
