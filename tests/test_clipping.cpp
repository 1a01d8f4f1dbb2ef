// Clipping (RenderSettings::clipBox, clipPlanes): a clipped render takes exactly the samples of
// the unclipped one that lie in the clipped region, the same on both backends and with or without
// skipping, in every mode; what clips nothing changes nothing; what clips everything leaves the
// background; bad clips are refused.
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "macrocells.hpp"
#include "scenes.hpp"
#include "support.hpp"

using namespace bccray;

namespace {

RenderSettings clippedSettings(const Volume& vol, RenderMode mode)
{
    RenderSettings rs;
    rs.width = 48;
    rs.height = 40;
    rs.mode = mode;
    rs.isoValue = 0.3;
    OrbitView ov;
    ov.azimuthDeg = 40;
    ov.elevationDeg = 25;
    rs.camera = orbitCamera(vol, ov);
    // A box that cuts into the ball from one corner, and two oblique planes.
    rs.clipBox = std::pair(glm::dvec3(-0.8, -0.9, -0.2), glm::dvec3(0.9, 0.25, 0.8));
    rs.clipPlanes = {glm::dvec4(1.0, 0.5, 0.0, 0.1), glm::dvec4(-0.2, 0.0, -1.0, 0.45)};
    return rs;
}

} // namespace

TEST_CASE("clipping: the same image on both backends, with and without skipping, in every mode")
{
    VulkanSession* vk = test::vulkan();
    const TransferFunction tf = test::airTransparent();
    for (Grid grid : {Grid::CC, Grid::BCC}) {
        const Volume vol = test::ballVolume(grid, 24);
        const MacrocellGrid cells = buildMacrocells(vol);
        const Scheme scheme = defaultScheme(grid);
        for (RenderMode mode : {RenderMode::DVR, RenderMode::ISO, RenderMode::MIP}) {
            CAPTURE(gridName(grid));
            CAPTURE(modeName(mode));
            RenderSettings rs = clippedSettings(vol, mode);
            auto on = prepareFrame(vol, tf, rs, scheme, &cells);
            REQUIRE_MESSAGE(on.ok(), on.error());
            REQUIRE(on->skipping());
            rs.skipEmpty = false;
            auto off = prepareFrame(vol, tf, rs, scheme);
            REQUIRE(off.ok());
            const RenderOutput a = renderCpu(vol, *on);
            const RenderOutput b = renderCpu(vol, *off);
            const test::ImageDiff d = test::compareImages(a, b);
            CHECK_MESSAGE(d.maxFloat == 0.0f, "skipping changed the clipped image: " << d.maxFloat << " "
                                                  << test::writeDiffImage("clip_skip", a, b));
            // Clipping took samples away: fewer than the unclipped render's.
            rs.clipBox.reset();
            rs.clipPlanes.clear();
            auto whole = prepareFrame(vol, tf, rs, scheme);
            REQUIRE(whole.ok());
            const RenderOutput w = renderCpu(vol, *whole);
            CHECK(b.totalSamples() < w.totalSamples());
            CHECK(test::compareImages(b, w).maxFloat > 0.0f);
            if (!vk)
                continue;
            for (int skipping = 0; skipping < 2; ++skipping) {
                auto gpu = renderVulkan(*vk, vol, skipping ? *on : *off);
                REQUIRE_MESSAGE(gpu.ok(), gpu.error());
                test::checkValidationClean();
                const test::ImageDiff g = test::compareImages(gpu->output, skipping ? a : b);
                CHECK_MESSAGE(g.maxFloat == 0.0f, "vulkan != cpu when clipped: " << g.maxFloat);
                CHECK(g.samplesEqual);
            }
        }
    }
}

TEST_CASE("clipping: samples stay where they are, so clipping nothing changes nothing")
{
    const TransferFunction tf = test::airTransparent();
    const Volume vol = test::ballVolume(Grid::BCC, 20);
    RenderSettings rs = clippedSettings(vol, RenderMode::DVR);
    rs.clipBox.reset();
    rs.clipPlanes.clear();
    rs.skipEmpty = false;
    auto plain = prepareFrame(vol, tf, rs, Scheme::BCCSheared);
    REQUIRE(plain.ok());
    // A box around the whole volume and planes that keep all of it.
    rs.clipBox = std::pair(glm::dvec3(-5.0), glm::dvec3(5.0));
    rs.clipPlanes = {glm::dvec4(0.0, 0.0, 1.0, 10.0), glm::dvec4(1.0, 1.0, 1.0, 20.0)};
    auto loose = prepareFrame(vol, tf, rs, Scheme::BCCSheared);
    REQUIRE(loose.ok());
    const RenderOutput a = renderCpu(vol, *plain);
    const RenderOutput b = renderCpu(vol, *loose);
    const test::ImageDiff d = test::compareImages(a, b);
    CHECK(d.maxFloat == 0.0f);
    CHECK(d.samplesEqual);
    // A plane that keeps nothing: the background alone, no sample taken.
    rs.clipPlanes = {glm::dvec4(0.0, 0.0, 1.0, -10.0)};
    rs.background = glm::dvec3(0.25, 0.5, 0.75);
    auto none = prepareFrame(vol, tf, rs, Scheme::BCCSheared);
    REQUIRE(none.ok());
    const RenderOutput c = renderCpu(vol, *none);
    CHECK(c.totalSamples() == 0);
    for (const glm::vec4& px : c.pixels)
        CHECK((px.r == 0.25f && px.g == 0.5f && px.b == 0.75f && px.a == 0.0f));
}

TEST_CASE("clipping: a bad box or plane is refused")
{
    const TransferFunction tf = test::airTransparent();
    const Volume vol = test::ballVolume(Grid::CC, 12);
    auto refused = [&](const RenderSettings& rs, const char* what) {
        auto f = prepareFrame(vol, tf, rs, Scheme::CCTrilinear);
        REQUIRE_FALSE(f.ok());
        CHECK(f.failure().code == ErrorCode::invalid_argument);
        CHECK_MESSAGE(f.error().find(what) != std::string::npos, f.error());
    };
    RenderSettings rs;
    rs.width = rs.height = 8;
    rs.camera = orbitCamera(vol, OrbitView{});
    RenderSettings bad = rs;
    bad.clipBox = std::pair(glm::dvec3(0.5, 0.0, 0.0), glm::dvec3(0.4, 1.0, 1.0));
    refused(bad, "clip box");
    bad.clipBox = std::pair(glm::dvec3(0.0), glm::dvec3(std::nan(""), 1.0, 1.0));
    refused(bad, "clip box");
    bad = rs;
    bad.clipPlanes = {glm::dvec4(0.0, 0.0, 0.0, 1.0)};
    refused(bad, "clip plane 1");
    bad.clipPlanes = std::vector<glm::dvec4>(BCC_MAX_CLIP_PLANES + 1, glm::dvec4(1.0, 0.0, 0.0, 0.0));
    refused(bad, "at most");
}
