// Conformance: the Vulkan backend against the CPU reference, on lavapipe, with the validation
// layer on. Both run the same shared code (shaders/shared/) on bit-identical inputs; lavapipe has
// no FMA and rounds division and sqrt correctly, and the CPU side is built with
// -ffp-contract=off, so the claim tested is bit-identity of the float output (REFERENCE.md §3).
#include <doctest/doctest.h>

#include <string>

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

void conform(Scheme scheme, int res, int w, int h)
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    auto vol = synthMarschnerLobb(schemeGrid(scheme), res);
    REQUIRE(vol.ok());
    const TransferFunction tf = TransferFunction::defaultPreset();
    for (const View& v : kViews) {
        CAPTURE(v.name);
        RenderSettings rs;
        rs.width = w;
        rs.height = h;
        rs.step = 0.5;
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
        REQUIRE(frame.ok());
        const RenderOutput cpu = renderCpu(*vol, *frame, scheme);
        auto gpu = renderVulkan(*vk, *vol, *frame, scheme);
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

TEST_CASE("conformance: cc trilinear, vulkan == cpu")
{
    conform(Scheme::CCTrilinear, 24, 64, 64);
}

TEST_CASE("conformance: bcc sheared, vulkan == cpu")
{
    conform(Scheme::BCCSheared, 24, 64, 64);
}

TEST_CASE("conformance: non-square image and odd size")
{
    // 8x8 workgroups do not divide 77x45: out-of-image invocations must write nothing.
    conform(Scheme::BCCSheared, 16, 77, 45);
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
    const RenderOutput cpu = renderCpu(*vol, *frame, Scheme::CCTrilinear);
    auto gpu = renderVulkan(*vk, *vol, *frame, Scheme::CCTrilinear);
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
