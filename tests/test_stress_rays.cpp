// test_stress_rays.cpp - adversarial numerics (issue 7, item 1), renders: every scheme on both
// backends along exactly axis-aligned and diagonal rays (through lattice points, along faces, in and
// one ulp beside the box's faces), from inside the box and from 10^6 bounding radii, with steps from
// 1e-3 to 10, 1x1x1, 2x2x2 and constant volumes, degenerate transfer functions and every mode; every
// frame prepareFrame accepts within its step budget; bad settings refused with an error. Claims: no
// NaN or Inf, Vulkan == CPU bit for bit with equal sample counts, no ray beyond its sample cap.
// Size: stress_support.hpp.
#include <doctest/doctest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "frame_access.hpp"
#include "image.hpp"
#include "stress_support.hpp"
#include "support.hpp"

using namespace bccray;
using namespace bccray::stress;

namespace {

// ---------------------------------------------------------------------------------------------
// Renders.

struct RenderTally
{
    std::size_t renders = 0, rays = 0, refused = 0;
    std::uint64_t samples = 0;
};

// The most samples a ray of `frame` may take: the step cap, times 2^depth with adaptive refinement
// (each interval adds at most 2^depth - 1 bisection samples), plus the isosurface refinement.
std::uint64_t sampleCap(const Frame& frame)
{
    const sh::RenderParams& P = detail::paramsOf(frame);
    std::uint64_t cap = std::uint64_t(P.image.z);
    if (P.sampling.x > 0.0f)
        cap <<= int(P.sampling.y);
    if (P.features.x == BCC_MODE_ISO)
        cap += BCC_ISO_BISECTIONS;
    return cap;
}

// Renders on both backends and checks: finite pixels with opacity in [0, 1] (up to rounding),
// Vulkan == CPU bit for bit with equal sample counts, and no ray beyond its sample cap. Returns the
// CPU image.
RenderOutput renderBoth(const Volume& vol, const TransferFunction& tf, const RenderSettings& rs, Scheme scheme,
                        const std::string& tag, RenderTally& tally)
{
    CAPTURE(tag);
    CAPTURE(schemeTag(scheme));
    auto frame = prepareFrame(vol, tf, rs, scheme);
    REQUIRE_MESSAGE(frame.ok(), frame.error());
    const RenderOutput cpu = renderCpu(vol, *frame);
    ++tally.renders;
    tally.rays += cpu.pixels.size();
    tally.samples += cpu.totalSamples();
    const std::uint64_t cap = sampleCap(*frame);
    std::size_t bad = 0, over = 0;
    for (std::size_t i = 0; i < cpu.pixels.size(); ++i) {
        const glm::vec4 p = cpu.pixels[i];
        if (!finite4(p) || !(p.a >= -1e-6f && p.a <= 1.0f + 1e-6f)) {
            if (bad++ < 3)
                FAIL_CHECK("pixel " << i << " = (" << p.r << ", " << p.g << ", " << p.b << ", " << p.a << ")");
        }
        if (cpu.samples[i] > cap && over++ < 3)
            FAIL_CHECK("pixel " << i << " took " << cpu.samples[i] << " samples, more than its cap " << cap);
    }
    CHECK(bad == 0);
    CHECK(over == 0);
    if (VulkanSession* vk = test::vulkan()) {
        auto gpu = renderVulkan(*vk, vol, *frame);
        REQUIRE_MESSAGE(gpu.ok(), gpu.error());
        test::checkValidationClean();
        const test::ImageDiff d = test::compareImages(gpu->output, cpu);
        if (d.maxFloat != 0.0f || !d.samplesEqual)
            MESSAGE(tag << ": vulkan != cpu, max float diff " << d.maxFloat << ", first differing pixel (" << d.firstX
                        << ", " << d.firstY << "), difference image "
                        << test::writeDiffImage("stress_" + schemeTag(scheme), gpu->output, cpu));
        CHECK(d.maxFloat == 0.0f); // bit-identity is the claim (test_conformance.cpp)
        CHECK(d.samplesEqual);
    }
    return cpu;
}

Camera lookAlong(glm::dvec3 target, glm::dvec3 dir, double dist, double fov = 30.0)
{
    Camera c;
    c.center = target;
    c.eye = target - dist * dir;
    c.up = std::abs(dir.z) > 0.99 * glm::length(dir) ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
    c.fovDeg = fov;
    return c;
}

std::vector<glm::dvec3> axisAndDiagonalDirections()
{
    std::vector<glm::dvec3> d;
    for (int a = 0; a < 3; ++a)
        for (int sg : {1, -1}) {
            glm::dvec3 v(0.0);
            v[a] = sg;
            d.push_back(v);
        }
    for (int x : {1, -1})
        for (int y : {1, -1})
            for (int z : {1, -1})
                d.push_back(glm::dvec3(x, y, z));
    for (int a = 0; a < 3; ++a)
        for (int sb : {1, -1})
            for (int sc : {1, -1}) {
                glm::dvec3 v(0.0);
                v[(a + 1) % 3] = sb;
                v[(a + 2) % 3] = sc;
                d.push_back(v);
            }
    return d;
}

TransferFunction tfFrom(const char* json)
{
    auto tf = TransferFunction::fromJson(json);
    REQUIRE_MESSAGE(tf.ok(), tf.error());
    return *tf;
}

struct NamedTf
{
    const char* name;
    TransferFunction tf;
};

std::vector<NamedTf> stressTransferFunctions()
{
    return {
        {"preset", TransferFunction::defaultPreset()},
        {"one-point", tfFrom("[[0.5, 0.9, 0.6, 0.3, 0.4]]")},
        {"all-opaque", tfFrom("[[0, 1, 1, 1, 1], [1, 0.2, 0.4, 0.6, 1]]")},
        {"all-transparent", tfFrom("[[0, 1, 1, 1, 0], [1, 1, 1, 1, 0]]")},
        {"step", tfFrom("[[0.5, 0, 0, 0, 0], [0.5, 1, 0.5, 0.2, 1]]")},
        {"steep-ramp", tfFrom("[[0.5, 0, 0, 0, 0], [0.5000001, 1, 1, 1, 1]]")},
        {"beyond-data", tfFrom("[[1e29, 0, 0, 0, 0], [1e30, 1, 1, 1, 1]]")},
    };
}

struct NamedMode
{
    const char* name;
    RenderMode mode;
    bool shading, preclassify, adaptive;
};

constexpr NamedMode kModes[] = {
    {"dvr", RenderMode::DVR, false, false, false},   {"dvr-shaded", RenderMode::DVR, true, false, false},
    {"preclass", RenderMode::DVR, false, true, false}, {"adaptive", RenderMode::DVR, true, false, true},
    {"mip", RenderMode::MIP, false, false, false},   {"iso", RenderMode::ISO, false, false, false},
    {"iso-shaded", RenderMode::ISO, true, false, false},
};
// Shaded pre-classification: on a cold shader cache lavapipe takes ~4 s per dispatch of it on
// these machines (measured), so the default run renders it once (test_features renders it on
// five schemes); the long run in every combination.
constexpr NamedMode kPreclassShaded = {"preclass-shaded", RenderMode::DVR, true, true, false};

void applyMode(RenderSettings& rs, const NamedMode& m, double iso)
{
    rs.mode = m.mode;
    rs.shading.enabled = m.shading;
    rs.preclassify = m.preclassify;
    rs.adaptiveThreshold = m.adaptive ? 0.05 : 0.0;
    rs.isoValue = iso;
}

void reportRenders(const char* what, const RenderTally& t)
{
    MESSAGE(std::string(what) << ": " << t.renders << " renders on both backends, " << t.rays << " rays (cases), " << t.samples
                 << " samples, " << t.refused << " refused settings; " << std::string(longMode() ? "long" : "default") << " size");
}

} // namespace

// =============================================================================================
// Rays.

TEST_CASE("stress rays: exactly axis-aligned and diagonal rays through lattice points and along faces and grazing the box")
{
    // A 1x1 image's only ray is exactly the camera's direction: the pixel offsets are +-half the
    // image plane, which cancel in float (corner + 0.5*dx with dx = -2*corner). So an axis-aligned
    // camera casts a ray with exactly zero components, and one aimed at a lattice point runs along
    // lattice lines (through lattice points, along cell edges and faces).
    RenderTally t;
    const TransferFunction tf = TransferFunction::defaultPreset();
    const Volume vols[] = {makeVolume(Grid::CC, {6, 6, 6}, {0, 0, 0}, 1.0, 31),
                           makeVolume(Grid::BCC, {4, 4, 8}, {0, 0, 0}, 2.0, 32)};
    const auto dirs = axisAndDiagonalDirections();
    Rng rng{33};
    for (const Volume& vol : vols) {
        const glm::dvec3 lo = vol.boxMin, hi = vol.boxMax, mid = 0.5 * (lo + hi);
        const double R = vol.boundingRadius();
        for (Scheme scheme : allSchemes()) {
            if (schemeGrid(scheme) != vol.lattice.grid)
                continue;
            for (std::size_t di = 0; di < dirs.size(); ++di) {
                const glm::dvec3 d = glm::normalize(dirs[di]);
                // Targets: a lattice point, a face centre (between lattice points), a point on the
                // box's lowest faces (grazing: the ray runs in the face plane) and one float ulp
                // outside them (the ray misses).
                struct Target
                {
                    const char* name;
                    glm::dvec3 p;
                };
                const glm::dvec3 lat = glm::floor(mid);
                std::vector<Target> targets = {{"lattice-point", lat},
                                               {"face-centre", lat + glm::dvec3(0.5, 0.0, 0.5)},
                                               {"cell-centre", lat + glm::dvec3(0.5)}};
                glm::dvec3 graze = mid, outside = mid;
                for (int a = 0; a < 3; ++a)
                    if (d[a] == 0.0) {
                        graze[a] = lo[a];
                        outside[a] = std::nextafter(float(lo[a]), -1.0f);
                    }
                if (graze != mid) {
                    targets.push_back({"grazing", graze});
                    targets.push_back({"one-ulp-outside", outside});
                    // Grazing the far faces too.
                    glm::dvec3 g2 = mid;
                    for (int a = 0; a < 3; ++a)
                        if (d[a] == 0.0)
                            g2[a] = hi[a];
                    targets.push_back({"grazing-far", g2});
                }
                const int everyNth = sized(5, 1); // default: a fifth of the combinations, in rotation
                for (std::size_t ti = 0; ti < targets.size(); ++ti) {
                    // Eye outside at 3 radii (near enough that rays start at the eye itself, so
                    // its coordinates are exact), inside the box (the ray starts inside), and at
                    // 10^6 radii (rays start on a plane in front of the box, rounded there).
                    const double dists[] = {3.0 * R, 0.25 * R, 1e6 * R};
                    for (int k = 0; k < 3; ++k) {
                        if ((di + ti + std::size_t(k)) % std::size_t(everyNth) != 0)
                            continue;
                        RenderSettings rs;
                        rs.width = rs.height = 1;
                        rs.camera = lookAlong(targets[ti].p, d, dists[k]);
                        rs.shading.enabled = true;
                        rs.step = 0.5;
                        // Long: plane-locked schemes in mip too (their own sampling loop end).
                        if (longMode() && planeLocked(scheme) && rng.below(2) == 0)
                            rs.mode = RenderMode::MIP;
                        const std::string tag = std::string(targets[ti].name) + " dir " + str(dirs[di]) + " dist " +
                                                std::to_string(dists[k]);
                        const RenderOutput img = renderBoth(vol, tf, rs, scheme, tag, t);
                        // From an exact start a ray one ulp outside a face and parallel to it
                        // misses (no sample); every other ray runs through the box or in its face
                        // (the slab test is inclusive). At 10^6 radii the start plane's rounding
                        // (~1e-7 of its distance from the eye) is far above one ulp: no claim.
                        if (k != 2) {
                            CAPTURE(tag);
                            if (std::string(targets[ti].name) == "one-ulp-outside")
                                CHECK(img.samples[0] == 0u);
                            else
                                CHECK(img.samples[0] > 0u);
                        }
                    }
                }
            }
        }
    }
    reportRenders("exact rays", t);
}

TEST_CASE("stress rays: cameras along axes and diagonals and inside the volume and at 10^6 radii with steps 1e-3 to 10")
{
    RenderTally t;
    const TransferFunction tf = TransferFunction::defaultPreset();
    // Origins 0, 1e4 and 1e6 (float positions there are 1/16 apart: coarse sample positions,
    // still the same on both backends).
    const Volume vols[] = {makeVolume(Grid::CC, {7, 6, 5}, {0, 0, 0}, 1.0, 41),
                           makeVolume(Grid::BCC, {5, 4, 8}, {1e4, 1e4, 1e4}, 2.0, 42),
                           makeVolume(Grid::CC, {5, 5, 5}, {1e6, -1e6, 1e6}, 1.0, 43)};
    const double diagEl = std::atan(1.0 / std::sqrt(2.0)) * 180.0 / std::numbers::pi;
    struct Cam
    {
        const char* name;
        double az, el, dist, fov;
    };
    const double far = 1e6;
    const Cam cams[] = {
        {"+x", 0, 0, 3, 30},         {"+y", 90, 0, 3, 30},        {"-x", 180, 0, 3, 30},
        {"down", 0, 90, 3, 30},       {"up", 0, -90, 3, 30},       {"diagonal", 45, diagEl, 3, 30},
        {"diagonal-", 225, -diagEl, 3, 30}, {"inside", 30, 20, 0.3, 60}, {"inside-axis", 0, 0, 0.1, 90},
        {"1e6-radii", 30, 35, far, 30}, // the volume is far below a pixel: rays miss or graze it
        {"1e6-radii-framed", 30, 35, far, 2.0 * std::atan(std::tan(15.0 * std::numbers::pi / 180.0) * 3.0 / far) * 180.0 / std::numbers::pi},
        {"1e6-radii-axis", 0, 90, far, 2.0 * std::atan(std::tan(15.0 * std::numbers::pi / 180.0) * 3.0 / far) * 180.0 / std::numbers::pi},
    };
    const int size = sized(12, 32);
    for (const Volume& vol : vols)
        for (Scheme scheme : allSchemes()) {
            if (schemeGrid(scheme) != vol.lattice.grid)
                continue;
            for (const Cam& c : cams) {
                RenderSettings rs;
                rs.width = rs.height = size;
                OrbitView ov;
                ov.azimuthDeg = c.az;
                ov.elevationDeg = c.el;
                ov.distance = c.dist;
                ov.fovDeg = c.fov;
                rs.camera = orbitCamera(vol, ov);
                renderBoth(vol, tf, rs, scheme, c.name, t);
            }
            if (planeLocked(scheme))
                continue;
            // Steps from 10^-3 to 10 equivalent CC voxels; the finest on a few pixels only.
            for (double step : {1e-3, 1e-2, 0.1, 0.5, 1.0, 3.0, 10.0}) {
                RenderSettings rs;
                rs.width = rs.height = step < 0.01 ? sized(3, 8) : size;
                rs.step = step;
                rs.ert = 1.0;
                OrbitView ov;
                ov.azimuthDeg = 0.0; // along x: zero direction components on the central row
                ov.elevationDeg = 0.0;
                rs.camera = orbitCamera(vol, ov);
                const RenderOutput img = renderBoth(vol, tf, rs, scheme, "step " + std::to_string(step), t);
                // A ray through the box takes about its length / step samples: the step is honoured.
                const double longest = glm::length(vol.boxMax - vol.boxMin) / (step * vol.lattice.ccEquivalentSpacing().x);
                const std::uint32_t most = *std::max_element(img.samples.begin(), img.samples.end());
                CAPTURE(step);
                CHECK(double(most) <= longest + 1.0);
                // The central rays run along x through the whole box.
                CHECK(double(most) >= std::floor(0.9 * (vol.boxMax.x - vol.boxMin.x) / (step * vol.lattice.ccEquivalentSpacing().x)));
            }
        }
    reportRenders("cameras and steps", t);
}

TEST_CASE("stress rays: 1x1x1 and 2x2x2 and constant volumes with degenerate transfer functions in every mode")
{
    RenderTally t;
    std::vector<std::pair<std::string, Volume>> vols;
    for (Grid g : {Grid::CC, Grid::BCC}) {
        const std::string gn(gridName(g));
        Volume one = makeVolume(g, {1, 1, 1}, {0, 0, 0}, 1.0, 51);
        vols.push_back({gn + " 1^3 point box", one}); // the box is a single point
        one.boxMin = glm::dvec3(-0.5);
        one.boxMax = glm::dvec3(0.5);
        vols.push_back({gn + " 1^3 unit box", one});
        vols.push_back({gn + " 2^3", makeVolume(g, {2, 2, 2}, {0, 0, 0}, 1.0, 52)});
        vols.push_back({gn + " constant 4^3", makeVolume(g, {4, 4, 4}, {0, 0, 0}, 1.0, 53, 0.5, 0.5)});
        vols.push_back({gn + " random 5^3", makeVolume(g, {5, 5, 5}, {0, 0, 0}, 1.0, 54)});
    }
    const auto tfs = stressTransferFunctions();
    const int size = sized(8, 16);
    // Long: every scheme in every mode for every (volume, transfer function). Default: three
    // (scheme, mode) pairs per (volume, transfer function), in rotation through a fixed list of
    // pairs that has every scheme and every mode, so that few pipelines are compiled (a cold
    // lavapipe pipeline costs 30-70 ms).
    std::size_t combo = 0;
    for (const auto& [vname, vol] : vols) {
        std::vector<Scheme> schemes;
        for (Scheme s : allSchemes())
            if (schemeGrid(s) == vol.lattice.grid)
                schemes.push_back(s);
        const std::size_t nModes = std::size(kModes);
        const std::size_t pairs = std::max(schemes.size(), nModes);
        for (const NamedTf& tf : tfs) {
            std::vector<std::pair<Scheme, const NamedMode*>> todo;
            if (longMode()) {
                for (Scheme s : schemes) {
                    for (const NamedMode& m : kModes)
                        todo.push_back({s, &m});
                    todo.push_back({s, &kPreclassShaded});
                }
            } else {
                if (vname == "bcc 2^3" && &tf == &tfs.front())
                    todo.push_back({schemes.back(), &kPreclassShaded});
                for (std::size_t k = 0; k < 3; ++k) {
                    const std::size_t pk = (3 * combo + k) % pairs;
                    todo.push_back({schemes[pk % schemes.size()], &kModes[pk % nModes]});
                }
            }
            ++combo;
            for (const auto& [scheme, m] : todo) {
                RenderSettings rs;
                rs.width = rs.height = size;
                OrbitView ov; // one generic view: one stack axis, so few pipelines
                rs.camera = orbitCamera(vol, ov);
                if (vol.boundingRadius() == 0.0) {
                    rs.camera.eye = vol.boxCenter() + glm::dvec3(2.0, 1.5, 1.0);
                    rs.camera.center = vol.boxCenter();
                }
                applyMode(rs, *m, vol.minValue == vol.maxValue ? double(vol.minValue) : 0.5);
                const std::string tag = vname + " tf " + tf.name + " mode " + m->name;
                renderBoth(vol, tf.tf, rs, scheme, tag, t);
            }
        }
    }
    reportRenders("tiny volumes, transfer functions, modes", t);
}

namespace {

// The least maxSteps prepareFrame accepts for these settings (it accepts every larger one).
int leastAcceptedCap(const Volume& vol, const TransferFunction& tf, RenderSettings rs, Scheme scheme)
{
    int lo = 1, hi = BCC_MAX_STEPS_DEFAULT; // hi accepted
    rs.maxSteps = hi;
    REQUIRE(prepareFrame(vol, tf, rs, scheme).ok());
    while (lo < hi) {
        const int mid = lo + (hi - lo) / 2;
        rs.maxSteps = mid;
        if (prepareFrame(vol, tf, rs, scheme).ok())
            hi = mid;
        else
            lo = mid + 1;
    }
    rs.maxSteps = hi - 1;
    if (hi > 1) {
        auto refused = prepareFrame(vol, tf, rs, scheme);
        REQUIRE_FALSE(refused.ok());
        CHECK(refused.error().find("samples along a ray") != std::string::npos);
    }
    return hi;
}

} // namespace

TEST_CASE("stress rays: the step cap bounds every ray and a frame prepareFrame accepts is never cut short")
{
    // prepareFrame refuses a step whose longest ray through the box exceeds maxSteps; a frame it
    // accepts must render as with an unlimited budget. Tight caps: the least maxSteps accepted.
    // (Before the fix in prepareFrame, plane-locked frames were budgeted by the central ray's
    // step, so rays more nearly along the stack axis were cut short - "inside a long box": 40
    // plane crossings cut at an accepted maxSteps of 37 - and free-step rays whose both ends fall
    // on sample positions took one sample more than the budget - "corner to corner".)
    RenderTally t;
    const TransferFunction tf = TransferFunction::defaultPreset();
    const Volume vols[] = {makeVolume(Grid::CC, {9, 8, 7}, {0, 0, 0}, 1.0, 61),
                           makeVolume(Grid::BCC, {5, 5, 10}, {0, 0, 0}, 2.0, 62)};
    struct V
    {
        const char* name;
        glm::dvec3 dir;
    };
    const V views[] = {{"axis", {0, 0, -1}}, {"diagonal", {1, 1, 1}}, {"oblique", {0.9, 0.75, 0.6}},
                       {"near-diagonal", {1.0, 0.98, 0.97}}};
    // A long box seen from inside one end: a ray along its length runs further along the stack
    // axis than the central ray's box diagonal times its axis component (what the budget counts).
    const Volume longVols[] = {makeVolume(Grid::CC, {41, 3, 3}, {0, 0, 0}, 1.0, 63),
                               makeVolume(Grid::BCC, {21, 2, 4}, {0, 0, 0}, 2.0, 64)};
    auto capCase = [&](const Volume& vol, const Camera& cam, Scheme scheme, RenderMode mode, const std::string& name) {
        CAPTURE(name);
        CAPTURE(schemeTag(scheme));
        RenderSettings rs;
        rs.width = rs.height = sized(16, 32);
        rs.camera = cam;
        rs.mode = mode;
        rs.ert = 1.0; // every ray runs through
        rs.step = 0.7;
        auto loose = prepareFrame(vol, tf, rs, scheme);
        REQUIRE_MESSAGE(loose.ok(), loose.error());
        rs.maxSteps = leastAcceptedCap(vol, tf, rs, scheme);
        ++t.refused; // maxSteps - 1, refused
        const RenderOutput tight = renderBoth(vol, tf, rs, scheme, name + " tight cap", t);
        const RenderOutput free = renderCpu(vol, *loose);
        std::size_t cut = 0;
        std::uint32_t most = 0;
        for (std::size_t i = 0; i < free.samples.size(); ++i) {
            most = std::max(most, free.samples[i]);
            if (free.samples[i] != tight.samples[i] && cut++ < 3)
                FAIL_CHECK("pixel " << i << ": " << free.samples[i] << " samples with an unlimited budget, "
                                    << tight.samples[i] << " with maxSteps = " << rs.maxSteps
                                    << " (accepted by prepareFrame)");
        }
        CHECK(cut == 0);
        CHECK(most <= std::uint32_t(rs.maxSteps));
    };
    for (const Volume& vol : vols)
        for (Scheme scheme : allSchemes()) {
            if (schemeGrid(scheme) != vol.lattice.grid)
                continue;
            // Default: two views in dvr (few pipelines to compile); long: all four, dvr and mip.
            for (std::size_t vi = 0; vi < std::size(views); ++vi)
                for (RenderMode mode : {RenderMode::DVR, RenderMode::MIP}) {
                    if (!longMode() && (mode == RenderMode::MIP || vi == 1 || vi == 2))
                        continue;
                    const V& v = views[vi];
                    capCase(vol, lookAlong(vol.boxCenter(), glm::normalize(v.dir), 2.5 * vol.boundingRadius(), 50.0),
                            scheme, mode, v.name);
                }
        }
    for (const Volume& vol : longVols)
        for (Scheme scheme : allSchemes()) {
            if (schemeGrid(scheme) != vol.lattice.grid)
                continue;
            // The eye just inside the low-x end, the central ray 26 degrees off the box's axis, a
            // 60 degree field of view: the rays near the image's edge run along the whole box.
            Camera cam;
            cam.eye = vol.boxMin + glm::dvec3(0.1, 0.5 * (vol.boxMax.y - vol.boxMin.y), 0.5 * (vol.boxMax.z - vol.boxMin.z));
            cam.center = cam.eye + glm::dvec3(0.9, 0.3, 0.3);
            cam.up = glm::dvec3(0, 0, 1);
            cam.fovDeg = 60.0;
            capCase(vol, cam, scheme, RenderMode::DVR, "inside a long box");
        }
    // Free steps: a ray of length l takes up to floor(l / step) + 1 samples, one more than
    // l / step when both ends fall on sample positions. The eye at the box's corner, the ray along
    // its diagonal (length = the box diagonal), steps that divide the diagonal into k parts.
    {
        const Volume& vol = vols[0];
        const double diag = glm::length(vol.boxMax - vol.boxMin);
        for (int k = 2; k <= sized(40, 400); ++k)
            for (Scheme scheme : {Scheme::CCTrilinear, Scheme::CCNearest}) {
                Camera cam;
                cam.eye = vol.boxMin;
                cam.center = vol.boxMax;
                cam.up = glm::dvec3(0, 0, 1);
                RenderSettings rs;
                rs.width = rs.height = 1;
                rs.camera = cam;
                rs.step = diag / double(k) / vol.lattice.ccEquivalentSpacing().x;
                rs.ert = 1.0;
                rs.shading.enabled = false;
                auto loose = prepareFrame(vol, tf, rs, scheme);
                REQUIRE(loose.ok());
                rs.maxSteps = leastAcceptedCap(vol, tf, rs, scheme);
                ++t.refused;
                CAPTURE(k);
                CAPTURE(rs.maxSteps);
                const RenderOutput tight = renderBoth(vol, tf, rs, scheme, "corner to corner", t);
                const RenderOutput free = renderCpu(vol, *loose);
                CHECK(free.samples[0] == tight.samples[0]);
                CHECK(free.samples[0] <= std::uint32_t(rs.maxSteps));
            }
    }
    reportRenders("step caps", t);
}

TEST_CASE("stress: inputs the API refuses are refused with an error and not a crash")
{
    const Volume vol = makeVolume(Grid::BCC, {4, 4, 8}, {0, 0, 0}, 2.0, 71);
    const TransferFunction tf = TransferFunction::defaultPreset();
    struct Bad
    {
        const char* name;
        void (*apply)(RenderSettings&, const Volume&);
    };
    const Bad bads[] = {
        {"eye == centre", [](RenderSettings& r, const Volume& v) { r.camera.eye = r.camera.center = v.boxCenter(); }},
        {"up parallel to the view", [](RenderSettings& r, const Volume& v) {
             r.camera.center = v.boxCenter();
             r.camera.eye = v.boxCenter() + glm::dvec3(0, 0, 10);
             r.camera.up = glm::dvec3(0, 0, 1);
         }},
        {"up zero", [](RenderSettings& r, const Volume&) { r.camera.up = glm::dvec3(0.0); }},
        {"fov 0", [](RenderSettings& r, const Volume&) { r.camera.fovDeg = 0.0; }},
        {"fov 180", [](RenderSettings& r, const Volume&) { r.camera.fovDeg = 180.0; }},
        {"fov NaN", [](RenderSettings& r, const Volume&) { r.camera.fovDeg = std::numeric_limits<double>::quiet_NaN(); }},
        {"eye NaN", [](RenderSettings& r, const Volume&) { r.camera.eye.x = std::numeric_limits<double>::quiet_NaN(); }},
        {"eye Inf", [](RenderSettings& r, const Volume&) { r.camera.eye.y = std::numeric_limits<double>::infinity(); }},
        {"1.01e7 radii", [](RenderSettings& r, const Volume& v) {
             r.camera.center = v.boxCenter();
             r.camera.eye = v.boxCenter() + glm::dvec3(0, -1.01e7 * v.boundingRadius(), 0);
         }},
        {"step 0", [](RenderSettings& r, const Volume&) { r.step = 0.0; }},
        {"step 1e-4", [](RenderSettings& r, const Volume&) { r.step = 1e-4; }},
        {"step NaN", [](RenderSettings& r, const Volume&) { r.step = std::numeric_limits<double>::quiet_NaN(); }},
        {"step 1e4", [](RenderSettings& r, const Volume&) { r.step = 1e4; }},
        {"image 0x1", [](RenderSettings& r, const Volume&) { r.width = 0; }},
        {"maxSteps 0", [](RenderSettings& r, const Volume&) { r.maxSteps = 0; }},
        {"maxSteps below the longest ray", [](RenderSettings& r, const Volume&) { r.maxSteps = 3; }},
        {"ert 0", [](RenderSettings& r, const Volume&) { r.ert = 0.0; }},
        {"ert NaN", [](RenderSettings& r, const Volume&) { r.ert = std::numeric_limits<double>::quiet_NaN(); }},
        {"isovalue Inf", [](RenderSettings& r, const Volume&) {
             r.mode = RenderMode::ISO;
             r.isoValue = std::numeric_limits<double>::infinity();
         }},
        {"adaptive depth 5", [](RenderSettings& r, const Volume&) {
             r.adaptiveThreshold = 0.1;
             r.adaptiveDepth = BCC_MAX_REFINE_DEPTH + 1;
         }},
        {"adaptive threshold NaN", [](RenderSettings& r, const Volume&) { r.adaptiveThreshold = std::numeric_limits<double>::quiet_NaN(); }},
        {"shear axis 3", [](RenderSettings& r, const Volume&) { r.shearAxis = 3; }},
        {"background NaN", [](RenderSettings& r, const Volume&) { r.background.x = std::numeric_limits<double>::quiet_NaN(); }},
        {"unit length NaN", [](RenderSettings& r, const Volume&) { r.unitLength = std::numeric_limits<double>::quiet_NaN(); }},
    };
    std::size_t refused = 0;
    for (Scheme scheme : {Scheme::BCCSheared, Scheme::BCCBilinearMid}) {
        for (const Bad& b : bads) {
            CAPTURE(b.name);
            RenderSettings rs;
            rs.width = rs.height = 8;
            rs.camera = orbitCamera(vol, OrbitView{});
            b.apply(rs, vol);
            auto f = prepareFrame(vol, tf, rs, scheme);
            CHECK_FALSE(f.ok());
            if (!f.ok()) {
                CHECK_FALSE(f.error().empty());
                ++refused;
            }
        }
        // Plane-locked: a view parallel to the forced stack axis's planes.
        RenderSettings rs;
        rs.width = rs.height = 8;
        rs.camera = lookAlong(vol.boxCenter(), glm::dvec3(0, 0, 1), 30.0);
        rs.shearAxis = 0;
        auto f = prepareFrame(vol, tf, rs, Scheme::BCCBilinear);
        CHECK_FALSE(f.ok());
        refused += f.ok() ? 0 : 1;
    }
    // Data that does not match its lattice, and a scheme of the other grid.
    Volume wrong = vol;
    wrong.floats().pop_back();
    RenderSettings rs;
    rs.width = rs.height = 8;
    rs.camera = orbitCamera(vol, OrbitView{});
    CHECK_FALSE(prepareFrame(wrong, tf, rs, Scheme::BCCSheared).ok());
    CHECK_FALSE(prepareFrame(vol, tf, rs, Scheme::CCTrilinear).ok());
    refused += 2;
    MESSAGE("refused settings: " << refused << " cases, each an error with a message");
}

