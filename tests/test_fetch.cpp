// Packed neighbours (VolumeUpload::packedNeighbours, `--fetch packed`): CC trilinear, BCC sheared
// trilinear and the BCC plane schemes read each 2x2 quad of a plane from one texel (BCC: from the
// copy for the view's stack axis). The values are the samples themselves, so the images must equal
// the CPU's (and so the texel path's) bit for bit: every voxel type (word widths 1, 2, 4), every
// render mode and feature that reconstructs through the quads, views with each stack axis and
// views that clamp at every border (a rendered box beyond the samples, a camera inside the volume,
// along an axis, far away: on BCC a quad from just below the first plane, whose step of two planes
// the border cuts short, reads the texel of the copy's plane below the lattice), and volumes split
// into bricks.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "support.hpp"

using namespace bccray;

namespace {

// ML on `grid` in voxel type t: floats as they are, integers scaled to their range.
Volume mlOfType(Grid grid, int N, VoxelType t)
{
    auto ml = synthMarschnerLobb(grid, N);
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

} // namespace

TEST_CASE("fetch: packed neighbours render every scheme that reads quads exactly as the CPU")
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
    // Each stack axis (the axis closest to the view direction), a camera inside that sees every
    // border below the first sample, and one so far away that positions round coarsely.
    const View views[] = {
        {"orbit", glm::dvec3(2.2, -1.7, 1.4), glm::dvec3(0, 0, 1)},
        {"axis-x", glm::dvec3(-3.0, 0.0, 0.0), glm::dvec3(0, 0, 1)},
        {"axis-y", glm::dvec3(0.3, 3.0, -0.4), glm::dvec3(0, 0, 1)},
        {"axis-z", glm::dvec3(0.2, -0.4, -3.0), glm::dvec3(0, 1, 0)},
        {"inside", glm::dvec3(0.31, -0.23, 0.17), glm::dvec3(0, 0, 1)}, // clamps below 0 on every axis
        {"far", glm::dvec3(4.0e5, 3.0e5, 2.0e5), glm::dvec3(0, 0, 1)},
    };
    const bool before = vk->packedNeighbours;
    const std::uint64_t bricksBefore = vk->maxBrickSamples;
    for (Scheme s : {Scheme::CCTrilinear, Scheme::BCCSheared, Scheme::BCCBilinear, Scheme::BCCBilinearMid}) {
        CAPTURE(std::string(interpName(s)));
        CHECK(schemeReadsPackedNeighbours(s));
        const Grid grid = schemeGrid(s);
        // CC trilinear in every voxel type, BCC sheared in one of each word width (uint16 split
        // into bricks), the plane schemes on uint8.
        const bool gridDefault = s == defaultScheme(grid);
        for (VoxelType t : {VoxelType::UInt8, VoxelType::UInt16, VoxelType::Int16, VoxelType::Float32}) {
            if ((!gridDefault && t != VoxelType::UInt8) || (grid == Grid::BCC && t == VoxelType::Int16))
                continue;
            CAPTURE(std::string(voxelTypeName(t)));
            Volume vol = mlOfType(grid, 16, t);
            // The rendered box a cube side (CC: a voxel) beyond the samples on every side, so that
            // rays also sample where every border clamps: on BCC the points just below the first
            // plane (ML's own box lies inside its lattice).
            vol.boxMin = vol.lattice.position(glm::ivec3(0)) - vol.lattice.spacing;
            vol.boxMax = vol.lattice.position(vol.lattice.dims - 1) + vol.lattice.spacing;
            const TransferFunction tf = test::rampFor(vol);
            for (const Setting& st : settings)
                for (const View& v : views) {
                    const std::string view = v.name;
                    // What differs between the cases is what each covers (pipelines are most of
                    // the test's time): on uint8, every setting of each grid's default scheme
                    // from outside, along an axis and inside, and the plain dvr from every view
                    // (CC's packing does not depend on the stack axis: its views are the orbit,
                    // along x, inside and far); the other word widths on the plain and shaded
                    // dvr from outside and inside (the decoding and the clamps are what
                    // differ); the plane schemes on the plain dvr from outside, along y and
                    // inside.
                    const bool plain = st.mode == RenderMode::DVR && !st.shading;
                    const bool shadedDvr = st.mode == RenderMode::DVR && st.shading && !st.lattice && !st.preclassify;
                    const bool axisView = grid == Grid::CC ? view == "axis-x" : view == "axis-z";
                    if (grid == Grid::CC && (view == "axis-y" || view == "axis-z"))
                        continue;
                    if (t != VoxelType::UInt8 && !((plain || shadedDvr) && (view == "orbit" || view == "inside")))
                        continue;
                    if (gridDefault && !plain && !(view == "orbit" || view == "inside" || axisView))
                        continue;
                    if (!gridDefault && !(plain && (view == "orbit" || view == "axis-y" || view == "inside")))
                        continue;
                    CAPTURE(std::string(st.name));
                    CAPTURE(view);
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
                    auto frame = prepareFrame(vol, tf, rs, s);
                    REQUIRE_MESSAGE(frame.ok(), frame.error());
                    const RenderOutput cpu = renderCpu(vol, *frame);
                    vk->packedNeighbours = true;
                    // Bricks split the volume (what pre-classification and the lattice gradients
                    // read); the packed copies stay one texel buffer.
                    vk->maxBrickSamples = t == VoxelType::UInt16 ? 2048 : 0; // bricks of 2048 samples
                    auto packed = renderVulkan(*vk, vol, *frame);
                    vk->packedNeighbours = before;
                    vk->maxBrickSamples = bricksBefore;
                    REQUIRE_MESSAGE(packed.ok(), packed.error());
                    CHECK(packed->packed);
                    test::checkValidationClean();
                    // The CPU reads every sample one by one: equal to it bit for bit, the packed
                    // path equals the texel path too (test_conformance and test_features hold that
                    // one to the CPU).
                    const test::ImageDiff d = test::compareImages(packed->output, cpu);
                    CHECK(d.maxFloat == 0.0f);
                    CHECK(d.samplesEqual);
                }
        }
    }
}

TEST_CASE("fetch: the schemes that read no quads render packed volumes as the CPU does")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    const bool before = vk->packedNeighbours;
    for (Scheme s : {Scheme::CCCatmullRom, Scheme::CCNearest, Scheme::CCBilinear, Scheme::BCCBarycentric,
                     Scheme::BCCTrilinear}) {
        CAPTURE(interpName(s));
        CHECK_FALSE(schemeReadsPackedNeighbours(s));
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
        CHECK(gpu->packed); // uploaded, and not read
        const test::ImageDiff d = test::compareImages(gpu->output, renderCpu(*vol, *frame));
        CHECK(d.maxFloat == 0.0f);
        test::checkValidationClean();
    }
}

TEST_CASE("fetch: packedNeighbourBytes is what the upload adds")
{
    auto cc = synthMarschnerLobb(Grid::CC, 8);
    auto bcc = synthMarschnerLobb(Grid::BCC, 8);
    REQUIRE(cc.ok());
    REQUIRE(bcc.ok());
    // float32 samples: 4 words of 4 bytes per texel; BCC 3 copies of one plane more.
    const glm::ivec3 n = bcc->lattice.dims;
    CHECK(packedNeighbourBytes(*cc) == 4 * cc->byteSize());
    CHECK(packedNeighbourBytes(*bcc) == std::uint64_t(3 * 16 * n.x * n.y * (n.z + 1)));
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    for (const Volume* v : {&*cc, &*bcc}) {
        CAPTURE(int(v->lattice.grid));
        VolumeUpload plain{.queue = vk->context->queue()};
        VolumeUpload packed{.queue = vk->context->queue(), .packedNeighbours = true};
        auto a = vk->renderer->createVolume(*v, plain);
        auto b = vk->renderer->createVolume(*v, packed);
        REQUIRE_MESSAGE(a.ok(), a.error());
        REQUIRE_MESSAGE(b.ok(), b.error());
        auto ia = vk->renderer->volumeInfo(*a);
        auto ib = vk->renderer->volumeInfo(*b);
        REQUIRE(ia.ok());
        REQUIRE(ib.ok());
        // Allocations round up to the device's alignment.
        CHECK(ib->deviceBytes >= ia->deviceBytes + packedNeighbourBytes(*v));
        CHECK(ib->deviceBytes <= ia->deviceBytes + packedNeighbourBytes(*v) + 4096);
        vk->renderer->destroyVolume(*a);
        vk->renderer->destroyVolume(*b);
    }
    test::checkValidationClean();
}
