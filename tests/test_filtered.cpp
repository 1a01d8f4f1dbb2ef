// Hardware filtering (VolumeUpload::hardwareFiltering, `--fetch hardware`): CC trilinear and BCC
// sheared reconstruct through the device's linear filtering of 3D images (shaders/filtered.glsl).
// The values are not the CPU's bit for bit, so each is held to the error bound derived in
// docs/design.md#hardware-filtering (hardwareFilteringErrorBound) against the exact path, with the
// range and magnitude of the samples around the point: every voxel type the images take, every
// stack axis and sign pair of the shear, points beyond every border (the images' clamp must be the
// exact path's constant extension, the cosets' padding planes included), smooth and random data.
// The bound carries over to mip images with a linear grey ramp; dvr and iso images are compared for the
// record. What has no filtered path (other schemes, pre-classification, the lattice gradients'
// channels) renders exactly; what the images cannot take is refused with nothing left behind.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "support.hpp"

using namespace bccray;

namespace {

// ML (smooth) or uniform noise (the largest ranges next to each other) on `grid` in type t,
// integers over their whole range.
Volume testVolume(Grid grid, int N, VoxelType t, bool noise)
{
    auto ml = synthMarschnerLobb(grid, N);
    REQUIRE(ml.ok());
    Volume v = *ml;
    test::Lcg rng{noise ? 977u : 0u};
    const double scale = t == VoxelType::UInt8 ? 255.0 : t == VoxelType::UInt16 ? 65535.0 : 1.0;
    v.allocate(t);
    for (std::size_t i = 0; i < v.sampleCount(); ++i) {
        const double f = noise ? rng.uniform01() : double(ml->floats()[i]);
        switch (t) {
        case VoxelType::UInt8: std::get<std::vector<std::uint8_t>>(v.samples)[i] = std::uint8_t(std::lround(f * scale)); break;
        case VoxelType::UInt16: std::get<std::vector<std::uint16_t>>(v.samples)[i] = std::uint16_t(std::lround(f * scale)); break;
        case VoxelType::Float32: v.floats()[i] = float(noise ? 4.0 * f - 1.5 : f); break;
        default: break;
        }
    }
    v.updateRange();
    return v;
}

int subTexelBits(VulkanSession& vk)
{
    VkPhysicalDeviceProperties p{};
    vkGetPhysicalDeviceProperties(vk.context->physicalDevice(), &p);
    return int(p.limits.subTexelPrecisionBits);
}

// Range and magnitude of the samples the scheme may read at lattice coordinates q (a superset:
// CC the 4x4x4 samples around floor(q), BCC every point within 3 half units per axis), each index
// clamped as the exact path clamps it.
struct Around
{
    double range = 0.0, magnitude = 0.0;
};

Around samplesAround(const Volume& vol, glm::dvec3 q)
{
    const Lattice& l = vol.lattice;
    double lo = INFINITY, hi = -INFINITY, mag = 0.0;
    auto take = [&](int i, int j, int k) {
        const double v = vol.value(l.linearIndex(glm::ivec3(std::clamp(i, 0, l.dims.x - 1), std::clamp(j, 0, l.dims.y - 1),
                                                            std::clamp(k, 0, l.dims.z - 1))));
        lo = std::min(lo, v);
        hi = std::max(hi, v);
        mag = std::max(mag, std::abs(v));
    };
    if (l.grid == Grid::CC) {
        const glm::ivec3 c(glm::floor(q));
        for (int k = c.z - 1; k <= c.z + 2; ++k)
            for (int j = c.y - 1; j <= c.y + 2; ++j)
                for (int i = c.x - 1; i <= c.x + 2; ++i)
                    take(i, j, k);
    } else {
        for (int k = int(std::floor(q.z)) - 3; k <= int(std::ceil(q.z)) + 3; ++k) {
            const int p = k & 1;
            for (int j = int(std::floor((q.y - 3.0 - p) / 2.0)); j <= int(std::ceil((q.y + 3.0 - p) / 2.0)); ++j)
                for (int i = int(std::floor((q.x - 3.0 - p) / 2.0)); i <= int(std::ceil((q.x + 3.0 - p) / 2.0)); ++i)
                    take(i, j, k);
        }
    }
    return {hi - lo, mag};
}

// World points over the rendered box and two cubes (voxels) beyond it on every side.
std::vector<glm::vec3> pointsAround(const Volume& vol, int count, std::uint32_t seed)
{
    test::Lcg rng{seed};
    const glm::dvec3 lo = vol.lattice.boundsMin() - 2.0 * vol.lattice.spacing;
    const glm::dvec3 hi = vol.lattice.boundsMax() + 2.0 * vol.lattice.spacing;
    std::vector<glm::vec3> pts;
    for (int n = 0; n < count; ++n)
        pts.emplace_back(glm::vec3(lo + (hi - lo) * glm::dvec3(rng.uniform01(), rng.uniform01(), rng.uniform01())));
    // Lattice points themselves (the filter's weights are exact there) and the box's corners.
    for (int i = 0; i < 8; ++i)
        pts.emplace_back(glm::vec3((i & 1) ? lo.x : hi.x, (i & 2) ? lo.y : hi.y, (i & 4) ? lo.z : hi.z));
    for (int k = 0; k < 16; ++k)
        pts.emplace_back(glm::vec3(vol.lattice.position(glm::ivec3(k % vol.lattice.dims.x, (3 * k) % vol.lattice.dims.y,
                                                                      (5 * k) % vol.lattice.dims.z))));
    return pts;
}

int largestImageDimension(const Volume& vol)
{
    return std::max({vol.lattice.dims.x, vol.lattice.dims.y, vol.lattice.dims.z}) + 2;
}

// A linear grey ramp over the volume's range, opaque: a mip pixel is then its maximum's position
// on the ramp.
TransferFunction greyRamp(const Volume& v)
{
    TransferFunction tf;
    tf.points = {{double(v.minValue), {0.0, 0.0, 0.0, 1.0}}, {double(v.maxValue), {1.0, 1.0, 1.0, 1.0}}};
    REQUIRE(tf.validate().ok());
    return tf;
}

struct FilteredOn
{
    VulkanSession& vk;
    bool before;
    explicit FilteredOn(VulkanSession& s) : vk(s), before(s.hardwareFiltering) { vk.hardwareFiltering = true; }
    ~FilteredOn() { vk.hardwareFiltering = before; }
};

} // namespace

TEST_CASE("filtered: probed values stay within the derived bound of the exact ones")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    const int bits = subTexelBits(*vk);
    REQUIRE(bits >= 4); // the Vulkan minimum
    for (Scheme s : {Scheme::CCTrilinear, Scheme::BCCSheared}) {
        CHECK(schemeHasHardwareFiltering(s));
        const Grid grid = schemeGrid(s);
        for (VoxelType t : {VoxelType::UInt8, VoxelType::UInt16, VoxelType::Float32})
            for (bool noise : {false, true}) {
                CAPTURE(std::string(interpName(s)));
                CAPTURE(std::string(voxelTypeName(t)));
                CAPTURE(noise);
                // Odd and even plane counts (the cosets' padding differs).
                const Volume vol = testVolume(grid, noise ? 11 : 16, t, noise);
                const std::vector<glm::vec3> pts = pointsAround(vol, 3000, 11u + unsigned(t));
                std::vector<ShearFrame> shears = {ShearFrame{}};
                if (grid == Grid::BCC)
                    shears = {{0, 1, 1}, {0, -1, 1}, {1, 1, -1}, {1, -1, -1}, {2, 1, 1}, {2, -1, 1}, {2, 1, -1}};
                for (const ShearFrame& sh : shears) {
                    CAPTURE(sh.axis);
                    CAPTURE(sh.signB);
                    CAPTURE(sh.signC);
                    const ProbeFrame at = probeFrame(vol, sh);
                    const std::vector<float> exact = probeCpu(vol, at, s, pts);
                    std::vector<float> filtered;
                    {
                        FilteredOn on(*vk);
                        auto got = probeVulkan(*vk, vol, at, s, pts);
                        REQUIRE_MESSAGE(got.ok(), got.error());
                        filtered = std::move(*got);
                    }
                    test::checkValidationClean();
                    const glm::dvec3 scale = vol.lattice.latticeScale();
                    double worst = 0.0, largest = 0.0;
                    int outside = 0;
                    for (std::size_t i = 0; i < pts.size(); ++i) {
                        const glm::dvec3 q = (glm::dvec3(pts[i]) - vol.lattice.origin) * scale;
                        const Around a = samplesAround(vol, q);
                        const double bound =
                            hardwareFilteringErrorBound(s, bits, largestImageDimension(vol), t, a.range, a.magnitude);
                        const double err = std::abs(double(filtered[i]) - double(exact[i]));
                        largest = std::max(largest, err);
                        if (bound > 0.0)
                            worst = std::max(worst, err / bound);
                        if (!(err <= bound)) {
                            ++outside;
                            if (outside <= 3)
                                MESSAGE("point " << i << " q " << q.x << "," << q.y << "," << q.z << ": filtered "
                                                 << filtered[i] << " exact " << exact[i] << " bound " << bound);
                        }
                    }
                    CHECK(outside == 0);
                    // The filtered path is what ran: its fixed-point weights differ from the
                    // exact ones somewhere.
                    CHECK(largest > 0.0);
                    MESSAGE(std::string(interpName(s)) << " " << std::string(voxelTypeName(t)) << std::string(noise ? " noise" : " ML") << " axis " << sh.axis
                                          << ": largest difference " << largest << ", at most " << worst
                                          << " of the bound");
                }
            }
    }
}

TEST_CASE("filtered: mip images stay within the bound, dvr images close to the exact path")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    const int bits = subTexelBits(*vk);
    for (Scheme s : {Scheme::CCTrilinear, Scheme::BCCSheared}) {
        CAPTURE(std::string(interpName(s)));
        const Volume vol = testVolume(schemeGrid(s), 24, VoxelType::UInt8, false);
        // mip from views along each axis (BCC: each stack axis, a specialisation constant of the
        // render pipeline, where the probe takes it at run time); dvr from the orbit.
        const OrbitView views[] = {OrbitView{}, OrbitView{5.0, 10.0}, OrbitView{95.0, 10.0}, OrbitView{20.0, 80.0}};
        int axesSeen = 0;
        for (RenderMode mode : {RenderMode::MIP, RenderMode::DVR, RenderMode::ISO})
            for (bool shading : {false, true})
                for (int view = 0; view < 4; ++view) {
                    if ((mode == RenderMode::MIP && shading) || (mode != RenderMode::MIP && view > 0))
                        continue;
                    CAPTURE(int(mode));
                    CAPTURE(shading);
                    CAPTURE(view);
                    RenderSettings rs;
                    rs.width = 64;
                    rs.height = 48;
                    rs.camera = orbitCamera(vol, views[view]);
                    rs.mode = mode;
                    rs.shading.enabled = shading;
                    rs.isoValue = 0.5 * (double(vol.minValue) + double(vol.maxValue));
                    const TransferFunction tf = mode == RenderMode::MIP ? greyRamp(vol) : test::rampFor(vol);
                    auto frame = prepareFrame(vol, tf, rs, s);
                    REQUIRE_MESSAGE(frame.ok(), frame.error());
                    axesSeen |= 1 << frame->shear.axis;
                    auto exact = renderVulkan(*vk, vol, *frame);
                    REQUIRE(exact.ok());
                    CHECK_FALSE(exact->filtered);
                    Result<VulkanRender> filtered = fail("not rendered");
                    {
                        FilteredOn on(*vk);
                        filtered = renderVulkan(*vk, vol, *frame);
                    }
                    REQUIRE_MESSAGE(filtered.ok(), filtered.error());
                    CHECK(filtered->filtered);
                    test::checkValidationClean();
                    const test::ImageDiff d = test::compareImages(filtered->output, exact->output);
                    const char* what = mode == RenderMode::MIP ? " mip"
                                       : mode == RenderMode::ISO ? (shading ? " iso shaded" : " iso")
                                                                 : (shading ? " dvr shaded" : " dvr");
                    MESSAGE(std::string(interpName(s)) << std::string(what)
                                          << ": largest difference " << d.maxFloat << " (8 bit: " << d.max8 << ", "
                                          << d.pixels8 << " pixels)");
                    if (mode == RenderMode::MIP) {
                        // A pixel is its ray's maximum on the ramp; each sample moves by at most the
                        // bound over the whole volume's range, and so does the maximum. The table adds
                        // its float rounding.
                        const double range = double(vol.maxValue) - double(vol.minValue);
                        const double bound = hardwareFilteringErrorBound(s, bits, largestImageDimension(vol), vol.type(), range,
                                                                         std::max(std::abs(double(vol.minValue)),
                                                                                  std::abs(double(vol.maxValue))));
                        CHECK(double(d.maxFloat) <= bound / range + 1e-5);
                    } else if (mode == RenderMode::ISO) {
                        // The crossing moves with the values: the same surface, hit by the same rays
                        // but for a few at its silhouette (the record: pixels8 counts them with the
                        // shading's changes).
                        CHECK(d.pixels8 <= std::size_t(rs.width * rs.height) / (shading ? 2 : 20));
                    } else {
                        // No bound is derived through compositing: the record, and a check that the
                        // image is the same picture. Unshaded, a few 8-bit levels (1-2 measured on
                        // lavapipe); shaded, the central differences of six filtered values amplify
                        // their rounding (lavapipe's filter rounds 8-bit texels to their step: 11-14
                        // levels measured where ML's gradients are small).
                        CHECK(d.max8 <= (shading ? 32 : 4));
                    }
                }
        CHECK(axesSeen == 7);
    }
}

TEST_CASE("filtered: what has no filtered path renders exactly from a filtered volume")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    struct Case
    {
        Scheme scheme;
        bool preclassify, lattice;
    };
    for (const Case& c : {Case{Scheme::CCCatmullRom, false, false}, Case{Scheme::BCCBarycentric, false, false},
                          Case{Scheme::CCTrilinear, true, false}, Case{Scheme::BCCSheared, true, false}}) {
        CAPTURE(std::string(interpName(c.scheme)));
        CAPTURE(c.preclassify);
        const Volume vol = testVolume(schemeGrid(c.scheme), 12, VoxelType::UInt8, false);
        RenderSettings rs;
        rs.width = rs.height = 24;
        rs.camera = orbitCamera(vol, OrbitView{});
        rs.preclassify = c.preclassify;
        rs.shading.enabled = true;
        auto frame = prepareFrame(vol, test::rampFor(vol), rs, c.scheme);
        REQUIRE_MESSAGE(frame.ok(), frame.error());
        Result<VulkanRender> gpu = fail("not rendered");
        {
            FilteredOn on(*vk);
            gpu = renderVulkan(*vk, vol, *frame);
        }
        REQUIRE_MESSAGE(gpu.ok(), gpu.error());
        CHECK_FALSE(gpu->filtered);
        CHECK(test::compareImages(gpu->output, renderCpu(vol, *frame)).maxFloat == 0.0f);
        test::checkValidationClean();
    }
}

TEST_CASE("filtered: shading from the lattice gradients reads them exactly beside the filtered value")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    for (Scheme s : {Scheme::CCTrilinear, Scheme::BCCSheared}) {
        CAPTURE(std::string(interpName(s)));
        const Volume vol = testVolume(schemeGrid(s), 16, VoxelType::UInt8, false);
        RenderSettings rs;
        rs.width = 48;
        rs.height = 40;
        rs.camera = orbitCamera(vol, OrbitView{});
        rs.shading.enabled = true;
        rs.shading.gradients = Gradients::Lattice;
        auto frame = prepareFrame(vol, test::rampFor(vol), rs, s);
        REQUIRE_MESSAGE(frame.ok(), frame.error());
        Result<VulkanRender> gpu = fail("not rendered");
        {
            FilteredOn on(*vk);
            gpu = renderVulkan(*vk, vol, *frame);
        }
        REQUIRE_MESSAGE(gpu.ok(), gpu.error());
        CHECK(gpu->filtered);
        test::checkValidationClean();
        const test::ImageDiff d = test::compareImages(gpu->output, renderCpu(vol, *frame));
        MESSAGE(std::string(interpName(s)) << " lattice gradients: largest difference " << d.maxFloat);
        CHECK(d.max8 <= 4);
    }
}

TEST_CASE("filtered: uploads recorded into the application's command buffer on a staged renderer")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    DeviceHandles h{vk->context->instance(), vk->context->physicalDevice(), vk->context->device(),
                    vk->context->queueFamily()};
    h.setObjectName = vk->context->nameFunction();
    for (bool staged : {false, true}) {
        CAPTURE(staged);
        RendererOptions ro;
        ro.stageUploads = staged;
        auto made = Renderer::create(h, ro);
        REQUIRE_MESSAGE(made.ok(), made.error());
        Renderer& r = **made;
        for (Scheme s : {Scheme::CCTrilinear, Scheme::BCCSheared}) {
            CAPTURE(std::string(interpName(s)));
            const Volume vol = testVolume(schemeGrid(s), 12, VoxelType::UInt16, true);
            RenderSettings rs;
            rs.width = 32;
            rs.height = 24;
            rs.camera = orbitCamera(vol, OrbitView{});
            auto frame = prepareFrame(vol, test::rampFor(vol), rs, s);
            REQUIRE(frame.ok());
            // Images are written by the device: without a way to upload, refused.
            auto nowhere = r.createVolume(vol, {.hardwareFiltering = true});
            REQUIRE_FALSE(nowhere.ok());
            CHECK(nowhere.error().find("VolumeUpload") != std::string::npos);
            CHECK(test::liveObjects(r) == 0);
            Result<GpuVolume> gv = fail("not made");
            Result<GpuFrame> gf = fail("not made");
            auto run = vk->submitter->run([&](VkCommandBuffer cmd) {
                gv = r.createVolume(vol, {.commands = cmd, .hardwareFiltering = true});
                if (!gv)
                    return;
                gf = r.createFrame(*gv, *frame);
                if (gf)
                    REQUIRE(r.recordRender(cmd, *gf).ok());
            });
            REQUIRE(run.ok());
            REQUIRE_MESSAGE(gv.ok(), gv.error());
            REQUIRE_MESSAGE(gf.ok(), gf.error());
            CHECK(r.volumeInfo(*gv)->hardwareFiltering);
            CHECK(r.volumeInfo(*gv)->uploadPending);
            CHECK(r.frameInfo(*gf)->hardwareFiltering);
            REQUIRE(r.finishUpload(*gv).ok());
            CHECK_FALSE(r.volumeInfo(*gv)->uploadPending);
            auto recorded = r.readback(*gf);
            REQUIRE(recorded.ok());
            // The same images as the session's helper upload renders.
            Result<VulkanRender> helper = fail("not rendered");
            {
                FilteredOn on(*vk);
                helper = renderVulkan(*vk, vol, *frame);
            }
            REQUIRE(helper.ok());
            CHECK(test::compareImages(*recorded, helper->output).maxFloat == 0.0f);
            r.destroyFrame(*gf);
            r.destroyVolume(*gv);
            CHECK(test::liveObjects(r) == 0);
        }
        CHECK(r.stats().allocations == 0);
        test::checkValidationClean();
    }
}

TEST_CASE("filtered: what the images cannot take is refused, nothing left behind")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    Renderer& r = *vk->renderer;
    const RendererStats before = r.stats();
    auto refused = [&](const Volume& vol, const std::string& says) {
        auto gv = r.createVolume(vol, {.queue = vk->context->queue(), .hardwareFiltering = true});
        REQUIRE_FALSE(gv.ok());
        CHECK(gv.failure().code == ErrorCode::unsupported);
        CHECK_MESSAGE(gv.error().find(says) != std::string::npos, gv.error());
        CHECK(gv.error().find('\n') == std::string::npos);
        const RendererStats now = r.stats();
        CHECK(now.volumes == before.volumes);
        CHECK(now.ownedHandles == before.ownedHandles);
        CHECK(now.allocations == before.allocations);
    };
    // int16 (R16_SNORM would take -32768 for -32767).
    refused(testVolume(Grid::CC, 8, VoxelType::Int16, false), "int16");
    // Deeper than a 3D image may be.
    VkPhysicalDeviceProperties p{};
    vkGetPhysicalDeviceProperties(vk->context->physicalDevice(), &p);
    Volume deep;
    deep.lattice.grid = Grid::CC;
    deep.lattice.dims = glm::ivec3(1, 1, int(p.limits.maxImageDimension3D) + 1);
    deep.allocate(VoxelType::UInt8);
    deep.updateRange();
    refused(deep, "maxImageDimension3D");
    test::checkValidationClean();
}
