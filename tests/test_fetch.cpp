// Packed neighbours (VolumeUpload::packedNeighbours, `--fetch packed`): CC trilinear reads each
// plane's 2x2 corners from one texel. The values are the samples themselves, so the images must
// equal the texel path's and the CPU's bit for bit: every voxel type (word widths 1, 2, 4), every
// render mode and feature that reconstructs through trilinear, views that clamp at every border
// (a camera inside the volume, along an axis, far away), and volumes split into bricks.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "support.hpp"

using namespace bccray;

namespace {

// ML on CC in voxel type t: floats as they are, integers scaled to their range.
Volume mlOfType(int N, VoxelType t)
{
    auto ml = synthMarschnerLobb(Grid::CC, N);
    REQUIRE(ml.ok());
    if (t == VoxelType::Float32)
        return *ml;
    Volume v = *ml;
    v.allocate(t);
    for (std::size_t i = 0; i < v.sampleCount(); ++i) {
        const double f = ml->floats()[i];
        switch (t) {
        case VoxelType::UInt8: std::get<std::vector<std::uint8_t>>(v.samples)[i] = std::uint8_t(std::lround(f * 255.0)); break;
        case VoxelType::UInt16: std::get<std::vector<std::uint16_t>>(v.samples)[i] = std::uint16_t(std::lround(f * 65535.0)); break;
        case VoxelType::Int16: std::get<std::vector<std::int16_t>>(v.samples)[i] = std::int16_t(std::lround(f * 60000.0 - 30000.0)); break;
        default: break;
        }
    }
    v.updateRange();
    return v;
}

// A ramp over the volume's range, opaque enough to show structure.
TransferFunction rampFor(const Volume& v)
{
    const double lo = v.minValue, hi = v.maxValue;
    TransferFunction tf;
    tf.points = {{lo, {0.1, 0.2, 0.8, 0.0}},
                 {lo + 0.45 * (hi - lo), {0.9, 0.6, 0.2, 0.05}},
                 {lo + 0.6 * (hi - lo), {1.0, 0.9, 0.7, 0.4}},
                 {hi, {1.0, 1.0, 1.0, 0.8}}};
    REQUIRE(tf.validate().ok());
    return tf;
}

} // namespace

TEST_CASE("fetch: packed neighbours render CC trilinear exactly as the texel path and the CPU")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    struct Setting
    {
        const char* name;
        RenderMode mode;
        bool shading, preclassify, lattice;
    };
    const Setting settings[] = {
        {"dvr", RenderMode::DVR, false, false, false},
        {"dvr-shaded", RenderMode::DVR, true, false, false},
        {"dvr-lattice-gradients", RenderMode::DVR, true, false, true},
        {"preclass-shaded", RenderMode::DVR, true, true, false},
        {"mip", RenderMode::MIP, false, false, false},
        {"iso-shaded", RenderMode::ISO, true, false, false},
    };
    struct View
    {
        const char* name;
        glm::dvec3 eye, up;
    };
    const View views[] = {
        {"orbit", glm::dvec3(2.2, -1.7, 1.4), glm::dvec3(0, 0, 1)},
        {"axis-x", glm::dvec3(-3.0, 0.0, 0.0), glm::dvec3(0, 0, 1)},
        {"inside", glm::dvec3(0.31, -0.23, 0.17), glm::dvec3(0, 0, 1)}, // clamps below 0 on every axis
        {"far", glm::dvec3(4.0e5, 3.0e5, 2.0e5), glm::dvec3(0, 0, 1)},
    };
    const bool before = vk->packedNeighbours;
    const std::uint64_t bricksBefore = vk->maxBrickSamples;
    for (VoxelType t : {VoxelType::UInt8, VoxelType::UInt16, VoxelType::Int16, VoxelType::Float32}) {
        CAPTURE(std::string(voxelTypeName(t)));
        const Volume vol = mlOfType(16, t);
        const TransferFunction tf = rampFor(vol);
        for (const Setting& st : settings)
            for (const View& v : views) {
                // Every setting and view on uint8; the other word widths on the plain and shaded
                // dvr from outside and inside (the decoding and the clamps are what differ).
                const bool wide = t != VoxelType::UInt8;
                if (wide && (st.mode != RenderMode::DVR || st.lattice || st.preclassify ||
                             !(std::string(v.name) == "orbit" || std::string(v.name) == "inside")))
                    continue;
                CAPTURE(std::string(st.name));
                CAPTURE(std::string(v.name));
                RenderSettings rs;
                rs.width = 33;
                rs.height = 27;
                rs.camera.eye = v.eye;
                rs.camera.up = v.up;
                rs.mode = st.mode;
                rs.shading.enabled = st.shading;
                rs.shading.gradients = st.lattice ? Gradients::Lattice : Gradients::Reconstruction;
                rs.preclassify = st.preclassify;
                rs.isoValue = 0.5 * (vol.minValue + vol.maxValue);
                auto frame = prepareFrame(vol, tf, rs, Scheme::CCTrilinear);
                REQUIRE_MESSAGE(frame.ok(), frame.error());
                const RenderOutput cpu = renderCpu(vol, *frame, Scheme::CCTrilinear);
                vk->packedNeighbours = false;
                auto texel = renderVulkan(*vk, vol, *frame);
                vk->packedNeighbours = true;
                // Bricks split the texel path's volume; the packed copy stays one texel buffer.
                vk->maxBrickSamples = t == VoxelType::UInt16 ? 2048 : 0; // 8 bricks
                auto packed = renderVulkan(*vk, vol, *frame);
                vk->packedNeighbours = before;
                vk->maxBrickSamples = bricksBefore;
                REQUIRE_MESSAGE(texel.ok(), texel.error());
                REQUIRE_MESSAGE(packed.ok(), packed.error());
                CHECK_FALSE(texel->packed);
                CHECK(packed->packed);
                test::checkValidationClean();
                const test::ImageDiff a = test::compareImages(packed->output, texel->output);
                const test::ImageDiff b = test::compareImages(packed->output, cpu);
                CHECK(a.maxFloat == 0.0f);
                CHECK(a.samplesEqual);
                CHECK(b.maxFloat == 0.0f);
                CHECK(b.samplesEqual);
            }
    }
}

TEST_CASE("fetch: packed neighbours are ignored on BCC and by the other CC schemes")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    const bool before = vk->packedNeighbours;
    for (Scheme s : {Scheme::CCCatmullRom, Scheme::CCNearest, Scheme::BCCSheared}) {
        CAPTURE(interpName(s));
        auto vol = synthMarschnerLobb(schemeGrid(s), 12);
        REQUIRE(vol.ok());
        RenderSettings rs;
        rs.width = rs.height = 24;
        rs.camera = orbitCamera(*vol, OrbitView{});
        auto frame = prepareFrame(*vol, TransferFunction::defaultPreset(), rs, s);
        REQUIRE(frame.ok());
        vk->packedNeighbours = true;
        auto gpu = renderVulkan(*vk, *vol, *frame);
        vk->packedNeighbours = before;
        REQUIRE_MESSAGE(gpu.ok(), gpu.error());
        CHECK(gpu->packed == (schemeGrid(s) == Grid::CC)); // uploaded for CC, read by trilinear only
        const test::ImageDiff d = test::compareImages(gpu->output, renderCpu(*vol, *frame, s));
        CHECK(d.maxFloat == 0.0f);
        test::checkValidationClean();
    }
}
