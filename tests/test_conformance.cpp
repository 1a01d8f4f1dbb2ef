// Conformance: the Vulkan backend against the CPU reference, on lavapipe, with the validation
// layer on. Both run the same shared code (shaders/shared/) on bit-identical inputs; lavapipe has
// no FMA and rounds division and sqrt correctly, and the CPU side is built with
// -ffp-contract=off, so the claim tested is bit-identity of the float output (docs/reference.md#floating-point).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "image.hpp"
#include "prefilter.hpp"
#include "support.hpp"

using namespace bccray;

namespace {

struct View
{
    const char* name;
    bool orbit;
    double az, el;      // orbit
    glm::dvec3 eye;     // explicit, looking at the centre
    glm::dvec3 up;
};

// Axis-aligned views give zero direction components along the central ray (the slab test's
// special case) and ties in the shear-frame choice; the others are generic and diagonal.
const View kViews[] = {
    {"axis+x", false, 0, 0, {3.5, 0.0, 0.0}, {0, 0, 1}},
    {"axis-y", false, 0, 0, {0.0, -3.5, 0.0}, {0, 0, 1}},
    {"axis+z", false, 0, 0, {0.0, 0.0, 3.5}, {0, 1, 0}},
    {"diagonal", false, 0, 0, {2.0, 2.0, 2.0}, {0, 0, 1}},
    {"orbit-30-35", true, 30, 35, {}, {}},
    {"orbit-200--50", true, 200, -50, {}, {}},
};

void conform(Scheme scheme, int res, int w, int h, const RenderSettings& base = {})
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    auto vol = synthMarschnerLobb(schemeGrid(scheme), res);
    REQUIRE(vol.ok());
    vol = prefilterFor(*vol, scheme); // CC bspline: the coefficient volume it renders
    REQUIRE(vol.ok());
    const TransferFunction tf = TransferFunction::defaultPreset();
    for (const View& v : kViews) {
        CAPTURE(v.name);
        RenderSettings rs = base;
        rs.width = w;
        rs.height = h;
        if (v.orbit) {
            OrbitView ov;
            ov.azimuthDeg = v.az;
            ov.elevationDeg = v.el;
            rs.camera = orbitCamera(*vol, ov);
        } else {
            rs.camera.eye = v.eye;
            rs.camera.center = glm::dvec3(0.0);
            rs.camera.up = v.up;
        }
        auto frame = prepareFrame(*vol, tf, rs, scheme);
        REQUIRE_MESSAGE(frame.ok(), frame.error());
        const RenderOutput cpu = renderCpu(*vol, *frame);
        auto gpu = renderVulkan(*vk, *vol, *frame);
        REQUIRE_MESSAGE(gpu.ok(), gpu.error());
        test::checkValidationClean();
        const test::ImageDiff d = test::compareImages(gpu->output, cpu);
        const std::string tag = std::string(gridName(schemeGrid(scheme))) + "_" + std::string(interpName(scheme)) + "_" + v.name;
        MESSAGE(tag << ": max 8-bit diff " << d.max8 << ", max float diff " << d.maxFloat << ", samples "
                    << cpu.totalSamples());
        if (d.max8 != 0 || d.maxFloat != 0.0f || !d.samplesEqual)
            MESSAGE("difference image: " << test::writeDiffImage(tag, gpu->output, cpu) << " first differing pixel ("
                                         << d.firstX << ", " << d.firstY << ")");
        CHECK(d.max8 == 0);
        CHECK(d.maxFloat == 0.0f); // bit-identity is the claim (see the file comment)
        CHECK(d.samplesEqual);
        CHECK(cpu.totalSamples() > 0);
    }
}

} // namespace

void conformGrid(Grid grid, const RenderSettings& base = {})
{
    for (Scheme scheme : allSchemes()) {
        if (schemeGrid(scheme) != grid)
            continue;
        CAPTURE(interpName(scheme));
        conform(scheme, 24, 64, 64, base);
    }
}

TEST_CASE("conformance: every cc scheme, vulkan == cpu")
{
    conformGrid(Grid::CC);
}

TEST_CASE("conformance: every bcc scheme, vulkan == cpu")
{
    conformGrid(Grid::BCC);
}

TEST_CASE("conformance: adaptive depth sampling, vulkan == cpu")
{
    RenderSettings rs;
    rs.adaptiveThreshold = 0.02;
    rs.adaptiveDepth = 3;
    rs.step = 1.0;
    for (Scheme scheme : {Scheme::CCTrilinear, Scheme::CCBilinear, Scheme::BCCSheared, Scheme::BCCBilinearMid,
                          Scheme::BCCBarycentric}) {
        CAPTURE(interpName(scheme));
        conform(scheme, 20, 48, 48, rs);
    }
}

TEST_CASE("conformance: forced shear axis and signs, vulkan == cpu")
{
    RenderSettings rs;
    rs.shearAxis = 0;
    rs.shearSigns = glm::ivec2(-1, 1);
    conform(Scheme::BCCSheared, 20, 48, 48, rs);
}

TEST_CASE("conformance: non-square image and odd size")
{
    // 8x8 workgroups do not divide 77x45: out-of-image invocations must write nothing.
    conform(Scheme::BCCSheared, 16, 77, 45);
    conform(Scheme::CCBilinearMid, 16, 77, 45);
}

TEST_CASE("conformance: early ray termination off and a background")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    auto vol = synthMarschnerLobb(Grid::CC, 20);
    REQUIRE(vol.ok());
    RenderSettings rs;
    rs.width = 48;
    rs.height = 40;
    rs.ert = 1.0;
    rs.step = 0.3;
    rs.background = glm::dvec3(0.2, 0.4, 0.6);
    rs.camera = orbitCamera(*vol, OrbitView{});
    auto frame = prepareFrame(*vol, TransferFunction::defaultPreset(), rs, Scheme::CCTrilinear);
    REQUIRE(frame.ok());
    const RenderOutput cpu = renderCpu(*vol, *frame);
    auto gpu = renderVulkan(*vk, *vol, *frame);
    REQUIRE(gpu.ok());
    test::checkValidationClean();
    const test::ImageDiff d = test::compareImages(gpu->output, cpu);
    CHECK(d.max8 == 0);
    CHECK(d.maxFloat == 0.0f);
    // A corner pixel misses the box: exactly the background, no samples.
    CHECK(cpu.samples[0] == 0u);
    CHECK(cpu.pixels[0].r == float(0.2)); // 0 + (1 - 0) * bg is exact
    CHECK(cpu.pixels[0].b == float(0.6));
}

TEST_CASE("validation layer is live: a deliberate misuse is reported")
{
    // Guards the guard: if the layer or the messenger were not active, every "validation clean"
    // check above would pass vacuously.
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    test::checkValidationClean();
    VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bci.size = 0; // VUID-VkBufferCreateInfo-size-00912: size must be greater than 0
    bci.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
    VkBuffer buf = VK_NULL_HANDLE;
    (void)vkCreateBuffer(vk->context->device(), &bci, nullptr, &buf);
    if (buf)
        vkDestroyBuffer(vk->context->device(), buf, nullptr);
    const auto msgs = test::takeValidationMessages();
    REQUIRE(!msgs.empty());
    CHECK(msgs.front().find("size") != std::string::npos);
}

TEST_CASE("conformance: probe, vulkan == cpu bit for bit")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    for (Scheme scheme : allSchemes()) {
        if (planeLocked(scheme))
            continue;
        CAPTURE(interpName(scheme));
        auto vol = synthMarschnerLobb(schemeGrid(scheme), 20);
        REQUIRE(vol.ok());
        vol = prefilterFor(*vol, scheme);
        REQUIRE(vol.ok());
        // Random points, every stored sample's own position, and points one float ulp beside them.
        std::vector<glm::vec3> pts;
        std::uint32_t state = 12345u;
        auto rnd = [&] {
            state = state * 1664525u + 1013904223u;
            return float(state >> 8) / float(1u << 24) * 2.0f - 1.0f;
        };
        for (int i = 0; i < 20000; ++i)
            pts.emplace_back(rnd(), rnd(), rnd());
        for (std::size_t i = 0; i < vol->lattice.sampleCount(); i += 7) {
            const glm::vec3 p(vol->lattice.position(vol->lattice.indexOf(i)));
            pts.push_back(p);
            pts.emplace_back(std::nextafter(p.x, 2.0f), std::nextafter(p.y, -2.0f), p.z);
        }
        const auto params = probeFrame(*vol, shearFrameFor(glm::dvec3(0.3, -0.2, 0.9)));
        const auto cpu = probeCpu(*vol, params, scheme, pts);
        auto gpu = probeVulkan(*vk, *vol, params, scheme, pts);
        REQUIRE_MESSAGE(gpu.ok(), gpu.error());
        test::checkValidationClean();
        std::size_t differing = 0;
        float maxDiff = 0.0f;
        for (std::size_t i = 0; i < pts.size(); ++i) {
            if ((*gpu)[i] != cpu[i])
                ++differing;
            maxDiff = std::max(maxDiff, std::abs((*gpu)[i] - cpu[i]));
        }
        MESSAGE(interpName(scheme) << " on " << gridName(schemeGrid(scheme)) << ": " << pts.size() << " points, "
                                   << differing << " differ, max diff " << maxDiff);
        CHECK(differing == 0); // bit-identity is the claim
    }
}

TEST_CASE("a volume beyond one texel buffer is split into bricks, beyond the bricks refused with the limit named")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    const VkDeviceSize limit = vk->context->properties().limits.maxTexelBufferElements;
    if (limit >= (VkDeviceSize(1) << 28)) {
        MESSAGE("SKIPPED: maxTexelBufferElements is " << limit << "; the test volume would be too large");
        return;
    }
    // uint8, so that a volume just beyond the limit stays small (136 MB on lavapipe).
    Volume vol;
    vol.lattice.grid = Grid::CC;
    const int n = int(std::cbrt(double(limit))) + 2;
    vol.lattice.dims = glm::ivec3(n);
    vol.allocate(VoxelType::UInt8);
    auto gv = vk->renderer->createVolume(vol);
    REQUIRE_MESSAGE(gv.ok(), gv.error());
    CHECK(vk->renderer->volumeInfo(*gv)->bricks == 2);
    vk->renderer->destroyVolume(*gv);
    auto refused = vk->renderer->createVolume(vol, {.maxBrickSamples = vol.sampleCount() / (BCC_MAX_BRICKS + 1)});
    REQUIRE_FALSE(refused.ok());
    CHECK(refused.error().find("maxTexelBufferElements") != std::string::npos);
    MESSAGE(refused.error());
    test::checkValidationClean();
}

TEST_CASE("adaptive refinement at the deepest level bisects every interval fully")
{
    // A threshold no pair of samples stays under: every interval between two samples is bisected
    // BCC_MAX_REFINE_DEPTH times, so a ray of n samples takes 2^D (n - 1) + 1. This fills the
    // refinement stack to its last slot.
    auto vol = synthMarschnerLobb(Grid::BCC, 16);
    REQUIRE(vol.ok());
    RenderSettings rs;
    rs.width = 24;
    rs.height = 20;
    rs.step = 1.0;
    rs.ert = 1.0; // every ray runs to the end of the box
    rs.camera = orbitCamera(*vol, OrbitView{});
    const TransferFunction tf = TransferFunction::defaultPreset();
    auto plain = prepareFrame(*vol, tf, rs, Scheme::BCCSheared);
    REQUIRE(plain.ok());
    rs.adaptiveThreshold = 1e-30;
    rs.adaptiveDepth = BCC_MAX_REFINE_DEPTH;
    auto deep = prepareFrame(*vol, tf, rs, Scheme::BCCSheared);
    REQUIRE(deep.ok());
    const RenderOutput a = renderCpu(*vol, *plain);
    const RenderOutput b = renderCpu(*vol, *deep);
    std::size_t checked = 0;
    for (std::size_t i = 0; i < a.samples.size(); ++i) {
        if (a.samples[i] < 2)
            continue;
        CAPTURE(i);
        CHECK(b.samples[i] == (1u << BCC_MAX_REFINE_DEPTH) * (a.samples[i] - 1u) + 1u);
        ++checked;
    }
    CHECK(checked > 100);
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    auto gpu = renderVulkan(*vk, *vol, *deep);
    REQUIRE(gpu.ok());
    test::checkValidationClean();
    const test::ImageDiff d = test::compareImages(gpu->output, b);
    CHECK(d.maxFloat == 0.0f);
    CHECK(d.samplesEqual);
}

TEST_CASE("a distant camera loses no precision: 10^6 bounding radii frames like 10^3")
{
    // Rays start on a plane just in front of the volume, so float positions stay small. The two
    // framings differ only by the remaining perspective (1e-3 of the view angle); before rays were
    // restarted the 1e6 view differed by a mean of ~20 in 8 bits, at 1e3 by ~1.
    auto vol = synthMarschnerLobb(Grid::BCC, 20);
    REQUIRE(vol.ok());
    const TransferFunction tf = TransferFunction::defaultPreset();
    RenderOutput img[2];
    const double dist[2] = {1e3, 1e6};
    for (int i = 0; i < 2; ++i) {
        OrbitView ov;
        ov.distance = dist[i];
        ov.fovDeg = 2.0 * std::atan(std::tan(15.0 * 3.14159265358979323846 / 180.0) * 3.0 / dist[i]) * 180.0 /
                    3.14159265358979323846;
        RenderSettings rs;
        rs.width = rs.height = 48;
        rs.camera = orbitCamera(*vol, ov);
        auto frame = prepareFrame(*vol, tf, rs, Scheme::BCCSheared);
        REQUIRE_MESSAGE(frame.ok(), frame.error());
        img[i] = renderCpu(*vol, *frame);
        if (VulkanSession* vk = test::vulkan(); vk && i == 1) {
            auto gpu = renderVulkan(*vk, *vol, *frame);
            REQUIRE(gpu.ok());
            test::checkValidationClean();
            CHECK(test::compareImages(gpu->output, img[i]).maxFloat == 0.0f);
        }
    }
    const auto a = toRgba8(img[0].pixels), b = toRgba8(img[1].pixels);
    double sum = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i)
        sum += std::abs(int(a[i]) - int(b[i]));
    const double mean = sum / double(a.size());
    MESSAGE("mean 8-bit difference between 1e3 and 1e6 bounding radii: " << mean);
    CHECK(mean < 2.0);
}
