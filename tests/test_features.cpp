// Render features: modes (dvr, mip, iso), Blinn-Phong shading, pre-classification, jittered
// starts and voxel types. Each feature is checked twice: Vulkan against the CPU reference bit for
// bit (as in test_conformance.cpp: lavapipe, validation layer on), and the CPU reference against
// what the feature means (analytic gradients, a sphere's silhouette, the maximum along a ray, the
// identity of pre- and post-classification for a linear transfer function, ...).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "frame_access.hpp"
#include "image.hpp"
#include "prefilter.hpp"
#include "support.hpp"

using namespace bccray;

namespace {

constexpr double kPi = std::numbers::pi;

struct View
{
    const char* name;
    bool orbit;
    double az, el;  // orbit
    glm::dvec3 eye; // explicit, looking at the origin
    glm::dvec3 up;
};

// A generic view and one along an axis (zero direction components on the central ray, ties in
// the shear-frame choice).
const View kViews[] = {
    {"orbit-30-35", true, 30, 35, {}, {}},
    {"axis+z", false, 0, 0, {0.0, 0.0, 3.5}, {0, 1, 0}},
};

void applyView(RenderSettings& rs, const Volume& vol, const View& v)
{
    if (v.orbit) {
        OrbitView ov;
        ov.azimuthDeg = v.az;
        ov.elevationDeg = v.el;
        rs.camera = orbitCamera(vol, ov);
    } else {
        rs.camera.eye = v.eye;
        rs.camera.center = glm::dvec3(0.0);
        rs.camera.up = v.up;
    }
}

std::string tagOf(Scheme scheme, const std::string& what)
{
    return std::string(gridName(schemeGrid(scheme))) + "_" + std::string(interpName(scheme)) + "_" + what;
}

Frame frameFor(const Volume& vol, const TransferFunction& tf, const RenderSettings& rs, Scheme scheme)
{
    auto frame = prepareFrame(vol, tf, rs, scheme);
    REQUIRE_MESSAGE(frame.ok(), frame.error());
    return *frame;
}

// The Vulkan render of `frame`, checked bit for bit against the CPU's `cpu` (nothing when no device
// exists: test::vulkan() reports the skip). Returns the Vulkan output (or `cpu` without a device).
RenderOutput vulkanEqualsCpu(const Volume& vol, const Frame& frame, Scheme scheme, const RenderOutput& cpu,
                             const std::string& tag)
{
    REQUIRE(frame.scheme() == scheme); // the frame renders the scheme it was prepared for
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return cpu;
    auto gpu = renderVulkan(*vk, vol, frame);
    REQUIRE_MESSAGE(gpu.ok(), gpu.error());
    test::checkValidationClean();
    const test::ImageDiff d = test::compareImages(gpu->output, cpu);
    if (d.maxFloat != 0.0f || !d.samplesEqual)
        MESSAGE(tag << ": vulkan != cpu, max float diff " << d.maxFloat << ", first differing pixel (" << d.firstX
                    << ", " << d.firstY << "), difference image " << test::writeDiffImage(tag, gpu->output, cpu));
    CHECK(d.maxFloat == 0.0f); // bit-identity is the claim (test_conformance.cpp)
    CHECK(d.samplesEqual);
    return gpu->output;
}

float maxFloatDiff(const RenderOutput& a, const RenderOutput& b)
{
    REQUIRE(a.pixels.size() == b.pixels.size());
    float m = 0.0f;
    for (std::size_t i = 0; i < a.pixels.size(); ++i)
        for (int c = 0; c < 4; ++c)
            m = std::max(m, std::abs(a.pixels[i][c] - b.pixels[i][c]));
    return m;
}

bool bitIdentical(const RenderOutput& a, const RenderOutput& b)
{
    return test::compareImages(a, b).maxFloat == 0.0f && a.samples == b.samples;
}

} // namespace

// ---------------------------------------------------------------------------------------------
// 1. Every feature on every kind of scheme: Vulkan == CPU.

TEST_CASE("features: mode, shading, pre-classification and jitter matrix, vulkan == cpu")
{
    struct Setting
    {
        const char* name;
        RenderMode mode;
        bool shading;
        bool preclassify;
        bool jitter;
    };
    const Setting settings[] = {
        {"dvr", RenderMode::DVR, false, false, false},
        {"dvr-shaded", RenderMode::DVR, true, false, false},
        {"preclass", RenderMode::DVR, false, true, false},
        {"preclass-shaded", RenderMode::DVR, true, true, false},
        {"mip", RenderMode::MIP, false, false, false},
        {"iso", RenderMode::ISO, false, false, false},
        {"iso-shaded", RenderMode::ISO, true, false, false},
        {"dvr-jitter", RenderMode::DVR, true, false, true},
    };
    const TransferFunction tf = TransferFunction::defaultPreset();
    for (Scheme scheme : {Scheme::CCTrilinear, Scheme::CCBilinear, Scheme::BCCSheared, Scheme::BCCBarycentric,
                          Scheme::BCCBilinearMid}) {
        CAPTURE(interpName(scheme));
        auto vol = synthMarschnerLobb(schemeGrid(scheme), 20);
        REQUIRE(vol.ok());
        for (const Setting& st : settings) {
            CAPTURE(std::string(st.name));
            for (const View& v : kViews) {
                CAPTURE(std::string(v.name));
                RenderSettings rs;
                rs.width = rs.height = 40;
                applyView(rs, *vol, v);
                rs.mode = st.mode;
                rs.shading.enabled = st.shading;
                rs.preclassify = st.preclassify;
                rs.isoValue = 0.5;
                if (st.jitter)
                    rs.jitterSeed = 0xC0FFEEu;
                auto frame = prepareFrame(*vol, tf, rs, scheme);
                if (st.jitter && planeLocked(scheme)) {
                    // Plane-locked samples sit on the lattice's planes: there is nothing to jitter.
                    REQUIRE_FALSE(frame.ok());
                    CHECK(frame.error().find("jitter") != std::string::npos);
                    continue;
                }
                REQUIRE_MESSAGE(frame.ok(), frame.error());
                const RenderOutput cpu = renderCpu(*vol, *frame);
                CHECK(cpu.totalSamples() > 0);
                // Something is drawn: some pixel is not the (black) background.
                const bool drawn = std::any_of(cpu.pixels.begin(), cpu.pixels.end(),
                                               [](const glm::vec4& p) { return p.a > 0.0f; });
                CHECK(drawn);
                vulkanEqualsCpu(*vol, *frame, scheme, cpu, tagOf(scheme, std::string(st.name) + "_" + v.name));
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 2. Voxel types: decoded exactly on both backends.

TEST_CASE("features: uint8, uint16 and int16 volumes render as the same integers in float32")
{
    auto ml = synthMarschnerLobb(Grid::CC, 20);
    REQUIRE(ml.ok());
    struct Quant
    {
        VoxelType type;
        double scale, offset;
    };
    const Quant quants[] = {
        {VoxelType::UInt8, 200.0, 20.0},
        {VoxelType::UInt16, 40000.0, 1000.0},
        {VoxelType::Int16, 30000.0, -15000.0},
    };
    for (const Quant& qt : quants) {
        CAPTURE(voxelTypeName(qt.type));
        Volume typed;
        typed.lattice = ml->lattice;
        typed.boxMin = ml->boxMin;
        typed.boxMax = ml->boxMax;
        typed.allocate(qt.type);
        Volume asFloat = typed;
        asFloat.allocate(VoxelType::Float32);
        const std::vector<float>& src = ml->floats();
        std::visit(
            [&](auto& dst) {
                using T = typename std::decay_t<decltype(dst)>::value_type;
                for (std::size_t i = 0; i < src.size(); ++i) {
                    const double q = std::round(double(src[i]) * qt.scale + qt.offset);
                    dst[i] = T(q);
                    asFloat.floats()[i] = float(q);
                }
            },
            typed.samples);
        typed.updateRange();
        asFloat.updateRange();
        REQUIRE(typed.type() == qt.type);
        CHECK(typed.minValue == asFloat.minValue);
        CHECK(typed.maxValue == asFloat.maxValue);
        CHECK(typed.maxValue > typed.minValue);

        TransferFunction tf = TransferFunction::defaultPreset();
        for (TfPoint& p : tf.points)
            p.value = p.value * qt.scale + qt.offset;

        for (RenderMode mode : {RenderMode::DVR, RenderMode::MIP}) {
            CAPTURE(modeName(mode));
            RenderSettings rs;
            rs.width = rs.height = 40;
            rs.camera = orbitCamera(typed, OrbitView{});
            rs.mode = mode; // shading on (the default); mip has none
            const Frame fTyped = frameFor(typed, tf, rs, Scheme::CCTrilinear);
            const Frame fFloat = frameFor(asFloat, tf, rs, Scheme::CCTrilinear);
            CHECK(detail::paramsOf(fTyped).features.w == voxelCode(qt.type));
            CHECK(detail::paramsOf(fFloat).features.w == BCC_VOXEL_FLOAT32);
            const RenderOutput cpuTyped = renderCpu(typed, fTyped);
            const RenderOutput cpuFloat = renderCpu(asFloat, fFloat);
            CHECK(cpuTyped.totalSamples() > 0);
            CHECK(std::any_of(cpuTyped.pixels.begin(), cpuTyped.pixels.end(),
                              [](const glm::vec4& p) { return p.a > 0.01f; }));
            CHECK(bitIdentical(cpuTyped, cpuFloat));
            const std::string tag = std::string(voxelTypeName(qt.type)) + "_" + std::string(modeName(mode));
            const RenderOutput gpuTyped = vulkanEqualsCpu(typed, fTyped, Scheme::CCTrilinear, cpuTyped, tag);
            const RenderOutput gpuFloat =
                vulkanEqualsCpu(asFloat, fFloat, Scheme::CCTrilinear, cpuFloat, tag + "_float32");
            CHECK(bitIdentical(gpuTyped, gpuFloat));
        }

        if (VulkanSession* vk = test::vulkan()) {
            auto gv = vk->renderer->createVolume(typed);
            REQUIRE_MESSAGE(gv.ok(), gv.error());
            auto info = vk->renderer->volumeInfo(*gv);
            REQUIRE(info.ok());
            CHECK(info->type == qt.type);
            CHECK(info->bricks == 1);
            CHECK(info->bytes == VkDeviceSize(typed.sampleCount() * voxelBytes(qt.type)));
            CHECK(typed.byteSize() == typed.sampleCount() * voxelBytes(qt.type));
            vk->renderer->destroyVolume(*gv);
            test::checkValidationClean();
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 3. Shading normals: the central-difference gradient of each scheme against ML's own.

namespace {

test::AngleStats normalAngles(Scheme scheme, int N, const std::vector<glm::dvec3>& pts)
{
    auto samples = synthMarschnerLobb(schemeGrid(scheme), N);
    REQUIRE(samples.ok());
    auto vol = prefilterFor(*samples, scheme); // the box splines' coefficients
    REQUIRE(vol.ok());
    std::vector<double> deg;
    deg.reserve(pts.size());
    for (const glm::dvec3& p : pts) {
        const glm::dvec3 g(gradientCpu(*vol, scheme, glm::vec3(p)));
        const glm::dvec3 a = test::mlGradient(glm::dvec3(glm::vec3(p))); // at the float point probed
        REQUIRE(glm::length(g) > 0.0);
        const double c = glm::dot(g, a) / (glm::length(g) * glm::length(a));
        deg.push_back(std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / kPi);
    }
    return test::angleStats(std::move(deg));
}

} // namespace

TEST_CASE("features: shading normals follow ML's analytic gradient, better with resolution")
{
    // The analytic gradient itself, against central differences of marschnerLobb in double.
    test::Lcg rng{777u};
    for (int i = 0; i < 200; ++i) {
        const glm::dvec3 p(rng.uniform01() * 1.6 - 0.8, rng.uniform01() * 1.6 - 0.8, rng.uniform01() * 1.6 - 0.8);
        const double hd = 1e-6;
        const glm::dvec3 fd((marschnerLobb(p + glm::dvec3(hd, 0, 0)) - marschnerLobb(p - glm::dvec3(hd, 0, 0))) / (2 * hd),
                            (marschnerLobb(p + glm::dvec3(0, hd, 0)) - marschnerLobb(p - glm::dvec3(0, hd, 0))) / (2 * hd),
                            (marschnerLobb(p + glm::dvec3(0, 0, hd)) - marschnerLobb(p - glm::dvec3(0, 0, hd))) / (2 * hd));
        CHECK(glm::length(fd - test::mlGradient(p)) < 1e-6 * std::max(1.0, glm::length(fd)));
    }

    // 4000 random points in [-0.8, 0.8]^3; keep the 2000 of larger |grad f| (flat regions have no
    // meaningful normal, and shading there is faint anyway).
    rng = test::Lcg{2024u};
    std::vector<glm::dvec3> cand;
    for (int i = 0; i < 4000; ++i)
        cand.emplace_back(rng.uniform01() * 1.6 - 0.8, rng.uniform01() * 1.6 - 0.8, rng.uniform01() * 1.6 - 0.8);
    std::vector<double> mags;
    for (const auto& p : cand)
        mags.push_back(glm::length(test::mlGradient(p)));
    std::vector<double> sorted = mags;
    std::nth_element(sorted.begin(), sorted.begin() + 2000, sorted.end());
    const double median = sorted[2000];
    std::vector<glm::dvec3> pts;
    for (std::size_t i = 0; i < cand.size(); ++i)
        if (mags[i] > median)
            pts.push_back(cand[i]);
    REQUIRE(pts.size() >= 1990);

    struct Bound
    {
        Scheme scheme;
        double mean64, p95at64; // asserted bounds at N = 64 (measured values: see below)
    };
    // Measured at N = 64 (mean / 95th percentile, degrees): cc trilinear 6.88 / 11.87, bcc sheared
    // 11.39 / 25.08, bcc barycentric 4.19 / 9.50, bcc trilinear 4.49 / 9.33, bcc box-spline 0.58 / 1.51
    // and box-spline-qi 1.12 / 2.39 (analytic gradients of C^2 splines) (at N = 32, where ML is
    // badly undersampled, 45..70 / 99..131). Sheared trilinear trails because its cells are
    // 2 x 2 x 1 half units (in-plane spacing a = 1.41 T, coarser than CC's T): its value RMS error
    // at these points is twice the others' (0.024 against 0.012..0.014) and still falls 3.3x from
    // N = 64 to 128 (the others 3.8x), so second order, only with a larger constant. The points are
    // seeded and the reconstruction is deterministic, so the figures move only when a scheme or the
    // gradient changes; the bounds add about 25%, far below what a real fault gives (a gradient off
    // by a lattice unit or an axis costs tens of degrees, as N = 32 shows).
    const Bound bounds[] = {
        {Scheme::CCTrilinear, 8.5, 15.0},
        {Scheme::BCCSheared, 14.0, 31.0},
        {Scheme::BCCBarycentric, 5.5, 12.0},
        {Scheme::BCCTrilinear, 5.5, 12.0},
        {Scheme::BCCBoxSpline, 0.75, 1.9},
        {Scheme::BCCBoxSplineQI, 1.4, 3.0},
    };
    for (const Bound& b : bounds) {
        CAPTURE(interpName(b.scheme));
        const test::AngleStats s32 = normalAngles(b.scheme, 32, pts);
        const test::AngleStats s64 = normalAngles(b.scheme, 64, pts);
        MESSAGE(gridName(schemeGrid(b.scheme)) << " " << interpName(b.scheme) << ": normal angle error N=32 mean "
                                               << s32.mean << " deg, p95 " << s32.p95 << " deg; N=64 mean " << s64.mean
                                               << " deg, p95 " << s64.p95 << " deg");
        CHECK(s64.mean < b.mean64);
        CHECK(s64.p95 < b.p95at64);
        CHECK(s64.mean < s32.mean); // finer lattices give better normals
        CHECK(s64.p95 < s32.p95);
    }
}

// ---------------------------------------------------------------------------------------------
// 4, 5. iso and mip on volumes whose answer is known.

namespace {

// f(p) = g(|p|) on a CC lattice of 33^3 samples, spacing 1/16, over the box [-1, 1]^3.
Volume radialVolume(double (*g)(double))
{
    Volume vol;
    vol.lattice.grid = Grid::CC;
    vol.lattice.dims = glm::ivec3(33);
    vol.lattice.spacing = glm::dvec3(1.0 / 16.0);
    vol.lattice.origin = glm::dvec3(-1.0);
    vol.boxMin = glm::dvec3(-1.0);
    vol.boxMax = glm::dvec3(1.0);
    vol.allocate(VoxelType::Float32);
    for (std::size_t i = 0; i < vol.lattice.sampleCount(); ++i)
        vol.floats()[i] = float(g(glm::length(vol.lattice.position(vol.lattice.indexOf(i)))));
    vol.updateRange();
    return vol;
}

// Unit direction through the centre of pixel (x, y), as prepareFrame sets the rays up (in double).
glm::dvec3 pixelDir(const Camera& cam, int w, int h, int x, int y)
{
    const glm::dvec3 f = glm::normalize(cam.center - cam.eye);
    const glm::dvec3 r = glm::normalize(glm::cross(f, cam.up));
    const glm::dvec3 u = glm::cross(r, f);
    const double hh = std::tan(0.5 * cam.fovDeg * kPi / 180.0), hw = hh * w / h;
    return glm::normalize(f + (-hw + 2.0 * hw * (x + 0.5) / w) * r + (hh - 2.0 * hh * (y + 0.5) / h) * u);
}

} // namespace

TEST_CASE("features: iso finds the sphere |p| = 0.5, shaded facing the viewer, with its silhouette")
{
    const Volume vol = radialVolume([](double r) { return r; });
    RenderSettings rs;
    rs.width = rs.height = 65; // odd: the centre pixel's ray is the view axis
    rs.mode = RenderMode::ISO;
    rs.isoValue = 0.5;
    rs.background = glm::dvec3(0.1, 0.2, 0.3);
    rs.camera.eye = glm::dvec3(0.0, 0.0, 3.0);
    rs.camera.center = glm::dvec3(0.0);
    rs.camera.up = glm::dvec3(0.0, 1.0, 0.0);
    rs.camera.fovDeg = 24.0;
    REQUIRE(rs.shading.enabled);
    const Frame frame = frameFor(vol, TransferFunction::defaultPreset(), rs, Scheme::CCTrilinear);
    const RenderOutput cpu = renderCpu(vol, frame);
    vulkanEqualsCpu(vol, frame, Scheme::CCTrilinear, cpu, "iso_sphere");

    const int w = rs.width, c = w / 2;
    auto px = [&](int x, int y) { return cpu.pixels[std::size_t(y) * std::size_t(w) + std::size_t(x)]; };
    // Centre: the normal is the view axis (|n.l| = 1), so ambient + diffuse + the full highlight.
    const glm::vec4 centre = px(c, c);
    CHECK(centre.a == 1.0f);
    const Shading& s = rs.shading;
    for (int k = 0; k < 3; ++k) {
        CAPTURE(k);
        const double expected = rs.isoColor[k] * (s.ambient + s.diffuse) + s.specular;
        CHECK(std::abs(double(centre[k]) - expected) < 1e-2);
    }
    // A corner is far outside the disc: no crossing, the background, no opacity.
    for (glm::ivec2 q : {glm::ivec2(0, 0), glm::ivec2(w - 1, 0), glm::ivec2(3, w - 4)}) {
        CAPTURE(q.x);
        CAPTURE(q.y);
        const glm::vec4 p = px(q.x, q.y);
        CHECK(p.a == 0.0f);
        CHECK(p.r == float(rs.background.r));
        CHECK(p.g == float(rs.background.g));
        CHECK(p.b == float(rs.background.b));
    }
    // Every pixel is either a hit (opacity 1) or the background (opacity 0).
    std::size_t hits = 0;
    for (const glm::vec4& p : cpu.pixels) {
        CHECK((p.a == 0.0f || p.a == 1.0f));
        hits += p.a == 1.0f ? 1 : 0;
    }
    // Silhouette of a sphere of radius R at distance D: angular radius asin(R/D), i.e.
    // R/sqrt(D^2 - R^2) on the image plane at unit distance, whose half height is tan(fov/2).
    const double R = 0.5, D = 3.0;
    const double expectedPx = R / std::sqrt(D * D - R * R) / std::tan(0.5 * rs.camera.fovDeg * kPi / 180.0) * (0.5 * w);
    int left = c, right = c, top = c, bottom = c;
    while (left > 0 && px(left - 1, c).a == 1.0f)
        --left;
    while (right < w - 1 && px(right + 1, c).a == 1.0f)
        ++right;
    while (top > 0 && px(c, top - 1).a == 1.0f)
        --top;
    while (bottom < w - 1 && px(c, bottom + 1).a == 1.0f)
        ++bottom;
    const double rowRadius = 0.5 * (right - left + 1), colRadius = 0.5 * (bottom - top + 1);
    const double areaRadius = std::sqrt(double(hits) / kPi);
    MESSAGE("iso centre pixel " << centre.r << " " << centre.g << " " << centre.b << " (expected "
                                << rs.isoColor.r * (s.ambient + s.diffuse) + s.specular << " ...)");
    MESSAGE("iso silhouette radius: expected " << expectedPx << " px, row " << rowRadius << ", column " << colRadius
                                               << ", from the area " << areaRadius);
    CHECK(std::abs(rowRadius - expectedPx) <= 1.0);
    CHECK(std::abs(colRadius - expectedPx) <= 1.0);
    CHECK(std::abs(areaRadius - expectedPx) <= 1.0);
}

TEST_CASE("features: mip shows the maximum along each ray")
{
    // f(p) = 1 - |p|: along a ray passing the centre at distance d the maximum is 1 - d, and the
    // transfer function maps values linearly to grey, opaque.
    const Volume vol = radialVolume([](double r) { return 1.0 - r; });
    auto tf = TransferFunction::fromJson("[[0, 0, 0, 0, 1], [1, 1, 1, 1, 1]]");
    REQUIRE(tf.ok());
    RenderSettings rs;
    rs.width = rs.height = 65;
    rs.mode = RenderMode::MIP;
    rs.background = glm::dvec3(0.1, 0.2, 0.3);
    rs.camera.eye = glm::dvec3(0.0, 0.0, 3.0);
    rs.camera.center = glm::dvec3(0.0);
    rs.camera.up = glm::dvec3(0.0, 1.0, 0.0);
    rs.camera.fovDeg = 60.0; // wide enough that the corners miss the box
    const Frame frame = frameFor(vol, *tf, rs, Scheme::CCTrilinear);
    const RenderOutput cpu = renderCpu(vol, frame);
    vulkanEqualsCpu(vol, frame, Scheme::CCTrilinear, cpu, "mip_cone");

    const int w = rs.width;
    // The largest sample along a ray lies within half a step of the closest point (slope 1), and
    // trilinear interpolation of the convex |p| never undershoots it: 1 - d - dt/2 - e <= mip <= 1 - d,
    // with e the interpolation error of |p|, at most 0.26 h (the cell at the apex: the corner mean
    // h(3 + 3 sqrt2 + sqrt3)/8 against |centre| = h sqrt3/2).
    const double h = 1.0 / 16.0, dt = rs.step * h;
    const double slack = 0.5 * dt + 0.26 * h;
    double worstBelow = 0.0, worstAbove = -1.0;
    std::size_t checked = 0;
    for (int y = 0; y < w; ++y)
        for (int x = 0; x < w; ++x) {
            const glm::dvec3 dir = pixelDir(rs.camera, w, w, x, y);
            const double d = glm::length(glm::cross(rs.camera.eye, dir)); // distance of the ray from 0
            if (d > 0.8)
                continue; // the closest point is inside the box
            const glm::vec4 p = cpu.pixels[std::size_t(y) * std::size_t(w) + std::size_t(x)];
            CHECK(p.a == 1.0f);
            const double g = double(p.r);
            worstBelow = std::max(worstBelow, (1.0 - d) - g);
            worstAbove = std::max(worstAbove, g - (1.0 - d));
            ++checked;
        }
    const glm::vec4 centre = cpu.pixels[std::size_t(w / 2) * std::size_t(w) + std::size_t(w / 2)];
    MESSAGE("mip: " << checked << " rays, grey at most " << worstBelow << " below 1 - d and " << worstAbove
                    << " above it (bound " << slack << " below); centre " << centre.r);
    CHECK(checked > 500); // rays within 0.8 of the centre: ~18% of the image
    CHECK(worstBelow <= slack);
    CHECK(worstAbove <= 1e-5); // float rounding of the table lookup only
    CHECK(std::abs(double(centre.r) - 1.0) <= slack);
    CHECK(centre.a == 1.0f);
    // A corner ray misses the box: no samples, the background.
    for (glm::ivec2 q : {glm::ivec2(0, 0), glm::ivec2(w - 1, w - 1)}) {
        const std::size_t i = std::size_t(q.y) * std::size_t(w) + std::size_t(q.x);
        CHECK(cpu.samples[i] == 0u);
        CHECK(cpu.pixels[i].a == 0.0f);
        CHECK(cpu.pixels[i].r == float(rs.background.r));
        CHECK(cpu.pixels[i].g == float(rs.background.g));
        CHECK(cpu.pixels[i].b == float(rs.background.b));
    }
}

// ---------------------------------------------------------------------------------------------
// 6. Pre- against post-classification.

TEST_CASE("features: pre-classification equals post-classification for a linear transfer function")
{
    // Opacity affine in the value and a constant colour: every scheme's weights sum to one, so the
    // interpolated opacities are the opacity of the interpolated value, and the interpolated
    // opacity-weighted colour is the colour times it. A step of one unit keeps the table's
    // opacity correction 1 - (1 - a)^1 the identity, and without early ray termination both
    // composite the same samples.
    auto linear = TransferFunction::fromJson("[[0, 0.8, 0.6, 0.4, 0], [1, 0.8, 0.6, 0.4, 0.3]]");
    REQUIRE(linear.ok());
    const TransferFunction nonlinear = TransferFunction::defaultPreset();
    for (Scheme scheme : {Scheme::CCTrilinear, Scheme::BCCBarycentric, Scheme::BCCBilinearMid}) {
        CAPTURE(interpName(scheme));
        auto vol = synthMarschnerLobb(schemeGrid(scheme), 20);
        REQUIRE(vol.ok());
        for (bool shaded : {false, true}) {
            CAPTURE(shaded);
            RenderSettings rs;
            rs.width = rs.height = 40;
            rs.camera = orbitCamera(*vol, OrbitView{});
            rs.step = 1.0;
            rs.ert = 1.0;
            rs.shading.enabled = shaded;
            if (planeLocked(scheme)) {
                // Plane-locked schemes ignore the step: their step follows from the planes and the
                // view. Make that step the unit length, so that it is one unit again.
                rs.unitLength = frameFor(*vol, *linear, rs, scheme).stepWorld;
                CHECK(frameFor(*vol, *linear, rs, scheme).stepCC == 1.0);
            }
            RenderOutput img[2][2]; // [tf][pre]
            for (int t = 0; t < 2; ++t)
                for (int pre = 0; pre < 2; ++pre) {
                    rs.preclassify = pre == 1;
                    const Frame fr = frameFor(*vol, t == 0 ? *linear : nonlinear, rs, scheme);
                    img[t][pre] = renderCpu(*vol, fr);
                }
            const float linDiff = maxFloatDiff(img[0][0], img[0][1]);
            const float nonlinDiff = maxFloatDiff(img[1][0], img[1][1]);
            MESSAGE(tagOf(scheme, shaded ? "shaded" : "unshaded") << ": pre vs post max diff, linear tf " << linDiff
                                                                  << ", default tf " << nonlinDiff);
            CHECK(std::any_of(img[0][0].pixels.begin(), img[0][0].pixels.end(),
                              [](const glm::vec4& p) { return p.a > 0.1f; }));
            CHECK(linDiff < 1e-4f);
            CHECK(nonlinDiff > 1e-3f);
            CHECK(img[0][0].samples == img[0][1].samples);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 7. Jittered ray starts.

TEST_CASE("features: jittered starts are reproducible per seed and unbiased")
{
    const TransferFunction tf = TransferFunction::defaultPreset();
    for (Scheme scheme : {Scheme::CCTrilinear, Scheme::BCCSheared}) {
        CAPTURE(interpName(scheme));
        auto vol = synthMarschnerLobb(schemeGrid(scheme), 20);
        REQUIRE(vol.ok());
        RenderSettings rs;
        rs.width = rs.height = 48;
        rs.camera = orbitCamera(*vol, OrbitView{});
        rs.ert = 1.0; // every ray runs through the box: its sample count is the box's alone,
        rs.skipEmpty = false; // with nothing leapt (ML's clear bands have skippable cells)
        const Frame plainFrame = frameFor(*vol, tf, rs, scheme);
        rs.jitterSeed = 1u;
        const Frame seed1 = frameFor(*vol, tf, rs, scheme);
        rs.jitterSeed = 2u;
        const Frame seed2 = frameFor(*vol, tf, rs, scheme);
        const RenderOutput plain = renderCpu(*vol, plainFrame);
        const RenderOutput a = renderCpu(*vol, seed1);
        const RenderOutput a1 = renderCpu(*vol, seed1, 1); // another banding of the rows
        const RenderOutput b = renderCpu(*vol, seed2);
        CHECK(bitIdentical(a, a1));
        vulkanEqualsCpu(*vol, seed1, scheme, a, tagOf(scheme, "jitter1"));
        vulkanEqualsCpu(*vol, seed2, scheme, b, tagOf(scheme, "jitter2"));

        const test::ImageDiff ab = test::compareImages(a, b);
        const test::ImageDiff ap = test::compareImages(a, plain);
        std::size_t covered = 0; // pixels whose ray meets the box
        int maxCountDiff = 0;
        for (std::size_t i = 0; i < plain.samples.size(); ++i) {
            covered += plain.samples[i] > 0 ? 1 : 0;
            maxCountDiff = std::max(maxCountDiff, std::abs(int(a.samples[i]) - int(plain.samples[i])));
        }
        const auto a8 = toRgba8(a.pixels), p8 = toRgba8(plain.pixels);
        double sumAbs = 0.0, meanA = 0.0, meanP = 0.0;
        for (std::size_t i = 0; i < a8.size(); ++i) {
            sumAbs += std::abs(int(a8[i]) - int(p8[i]));
            meanA += a8[i];
            meanP += p8[i];
        }
        const double n = double(a8.size());
        MESSAGE(tagOf(scheme, "jitter") << ": " << ap.pixels8 << " of " << covered
                                        << " covered pixels differ from the unjittered render, mean |8-bit diff| "
                                        << sumAbs / n << ", image means " << meanA / n << " vs " << meanP / n
                                        << ", seeds 1 and 2 differ in " << ab.pixels8 << " pixels");
        CHECK(ab.pixels8 > covered / 2);
        CHECK(ap.pixels8 > covered / 2);
        CHECK(maxCountDiff <= 1);
        // Measured (48x48, ert off): about 65% of the covered pixels change, by a mean |8-bit diff|
        // of 2.14 (cc trilinear) and 2.28 (bcc sheared) over all channels of all pixels, while the
        // image means move by 0.07 and 0.01 (of ~79.5): the jitter redistributes the step's
        // sampling error without biasing it. The bounds leave ~30% on the mean difference and a
        // bias of 0.5 (0.6% of the mean) that a one-sided shift of the samples would exceed.
        CHECK(sumAbs / n < 3.0);
        CHECK(std::abs(meanA - meanP) / n < 0.5);
    }
}

// ---------------------------------------------------------------------------------------------
// 8. Refusals.

TEST_CASE("features: prepareFrame refuses inconsistent feature settings, naming the problem")
{
    auto cc = synthMarschnerLobb(Grid::CC, 8);
    auto bcc = synthMarschnerLobb(Grid::BCC, 8);
    REQUIRE(cc.ok());
    REQUIRE(bcc.ok());
    const TransferFunction tf = TransferFunction::defaultPreset();
    auto refused = [&](const Volume& vol, Scheme scheme, const RenderSettings& rs, const char* word) {
        auto fr = prepareFrame(vol, tf, rs, scheme);
        REQUIRE_FALSE(fr.ok());
        MESSAGE(fr.error());
        CHECK(fr.error().find(word) != std::string::npos);
    };
    RenderSettings base;
    base.width = base.height = 8;
    base.camera = orbitCamera(*cc, OrbitView{});
    REQUIRE(prepareFrame(*cc, tf, base, Scheme::CCTrilinear).ok());

    for (RenderMode m : {RenderMode::MIP, RenderMode::ISO}) {
        CAPTURE(modeName(m));
        RenderSettings rs = base;
        rs.mode = m;
        REQUIRE(prepareFrame(*cc, tf, rs, Scheme::CCTrilinear).ok());
        rs.preclassify = true;
        refused(*cc, Scheme::CCTrilinear, rs, "pre-classification");
        rs = base;
        rs.mode = m;
        rs.adaptiveThreshold = 0.01;
        refused(*cc, Scheme::CCTrilinear, rs, "adaptive");
    }
    for (int shininess : {0, 2000}) {
        RenderSettings rs = base;
        rs.shading.shininess = shininess;
        refused(*cc, Scheme::CCTrilinear, rs, "shininess");
    }
    {
        RenderSettings rs = base;
        rs.shading.ambient = -0.1;
        refused(*cc, Scheme::CCTrilinear, rs, "ambient");
    }
    for (Scheme s : {Scheme::CCBilinear, Scheme::CCBilinearMid}) {
        RenderSettings rs = base;
        rs.jitterSeed = 7u;
        REQUIRE(prepareFrame(*cc, tf, rs, Scheme::CCTrilinear).ok());
        refused(*cc, s, rs, "jitter");
    }
    for (Scheme s : {Scheme::BCCBilinear, Scheme::BCCBilinearMid}) {
        RenderSettings rs = base;
        rs.camera = orbitCamera(*bcc, OrbitView{});
        rs.jitterSeed = 7u;
        REQUIRE(prepareFrame(*bcc, tf, rs, Scheme::BCCSheared).ok());
        refused(*bcc, s, rs, "jitter");
    }
    for (glm::dvec3 colour : {glm::dvec3(1.5, 0.5, 0.5), glm::dvec3(0.5, -0.1, 0.5)}) {
        RenderSettings rs = base;
        rs.mode = RenderMode::ISO;
        rs.isoColor = colour;
        refused(*cc, Scheme::CCTrilinear, rs, "colour");
    }
}
