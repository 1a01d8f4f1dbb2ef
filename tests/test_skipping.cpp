// Skipping what a scene does not need: images with and without empty-space skipping (equal bit
// for bit, on both backends), short gaps, volumes split into several texel buffers, a 512^3 uint16
// volume, and the pipeline cache. (The macrocell grid itself: test_macrocells.cpp.)
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "frame_access.hpp"
#include "macrocells.hpp"
#include "prefilter.hpp"
#include "scenes.hpp"
#include "support.hpp"

using namespace bccray;
using bccray::test::airTransparent;
using bccray::test::ball;
using bccray::test::ballVolume;

namespace {

std::string tagOf(Scheme s, const std::string& what)
{
    return std::string(gridName(schemeGrid(s))) + "_" + std::string(interpName(s)) + "_" + what;
}

struct Mode
{
    const char* name;
    RenderMode mode;
    bool preclass;
    double adaptive;
    bool shading;
    bool jitter;
};

const Mode kModes[] = {
    {"dvr", RenderMode::DVR, false, 0.0, true, false},
    {"dvr-pre", RenderMode::DVR, true, 0.0, false, false},
    {"dvr-adaptive", RenderMode::DVR, false, 0.02, false, false},
    {"dvr-jitter", RenderMode::DVR, false, 0.0, false, true},
    {"iso", RenderMode::ISO, false, 0.0, true, false},
    {"mip", RenderMode::MIP, false, 0.0, false, false},
};

// Every scheme of `grid` in every mode from a generic and an axis-aligned view: the image with
// skipping equals the image without it, bit for bit, on the CPU, and skipping did leap. The Vulkan
// render with skipping equals the CPU's (pixels, sample counts and cells leapt) for every scheme in
// dvr and, in the other modes, for the grid's default scheme and a plane-locked one: every new
// pipeline costs lavapipe a compilation, and the skipping code differs only between free-step and
// plane-locked schemes.
void imagesUnchanged(Grid grid)
{
    const Volume samples = ballVolume(grid, 24);
    const MacrocellGrid sampleCells = buildMacrocells(samples);
    // The CC bspline renders the samples' B-spline coefficients, with their own macrocells.
    const Volume coef = *prefilterFor(samples, grid == Grid::CC ? Scheme::CCBSpline : defaultScheme(grid));
    const MacrocellGrid coefCells = buildMacrocells(coef);
    const TransferFunction tf = airTransparent();
    VulkanSession* vk = test::vulkan();
    int renders = 0;
    for (Scheme scheme : allSchemes()) {
        if (schemeGrid(scheme) != grid)
            continue;
        const bool pre = schemeNeedsPrefilter(scheme);
        const Volume& vol = pre ? coef : samples;
        const MacrocellGrid& cells = pre ? coefCells : sampleCells;
        for (const Mode& m : kModes) {
            if (m.jitter && planeLocked(scheme))
                continue; // jitter is for free-step schemes (refused otherwise)
            for (int view = 0; view < 2; ++view) {
                const std::string tag = tagOf(scheme, std::string(m.name) + (view ? "_axis" : "_orbit"));
                CAPTURE(tag);
                RenderSettings rs;
                rs.width = rs.height = 40;
                rs.mode = m.mode;
                rs.preclassify = m.preclass;
                rs.adaptiveThreshold = m.adaptive;
                rs.shading.enabled = m.shading;
                rs.isoValue = 0.3;
                if (m.jitter)
                    rs.jitterSeed = 7u;
                if (view == 0) {
                    OrbitView ov;
                    ov.azimuthDeg = 30;
                    ov.elevationDeg = 35;
                    rs.camera = orbitCamera(vol, ov);
                } else {
                    rs.camera.eye = {0.0, 0.0, 3.5};
                    rs.camera.up = {0, 1, 0};
                }
                // The scheme's own margins for the frame's stack axis (the narrowest), and on the
                // CPU the grid's widest too (every scheme, every view).
                rs.skipEmpty = false;
                auto off = prepareFrame(vol, tf, rs, scheme);
                REQUIRE(off.ok());
                REQUIRE(!off->skipping());
                rs.skipEmpty = true;
                const MacrocellGrid own = buildMacrocells(vol, scheme, off->shear.axis);
                auto on = prepareFrame(vol, tf, rs, scheme, &own);
                REQUIRE_MESSAGE(on.ok(), on.error());
                REQUIRE(on->skipping());
                auto onWide = prepareFrame(vol, tf, rs, scheme, &cells);
                REQUIRE_MESSAGE(onWide.ok(), onWide.error());
                const RenderOutput a = renderCpu(vol, *on);
                const RenderOutput b = renderCpu(vol, *off);
                CHECK(test::compareImages(renderCpu(vol, *onWide), b).maxFloat == 0.0f);
                const test::ImageDiff d = test::compareImages(a, b);
                CHECK_MESSAGE(d.maxFloat == 0.0f, "skipping changed the image: max float diff " << d.maxFloat
                                                      << " first at (" << d.firstX << ", " << d.firstY << ") "
                                                      << test::writeDiffImage(tag, a, b));
                CHECK(a.totalLeapt() > 0);
                CHECK(b.totalLeapt() == 0);
                // mip leaps only over cells below the running maximum, which may be none on a ray.
                if (m.mode == RenderMode::MIP)
                    CHECK(a.totalSamples() <= b.totalSamples());
                else
                    CHECK(a.totalSamples() < b.totalSamples());
                ++renders;
                const bool onDevice = m.mode == RenderMode::DVR && !m.preclass && m.adaptive == 0.0 && !m.jitter
                                          ? true
                                          : view == 0 && (scheme == defaultScheme(grid) ||
                                                          scheme == (grid == Grid::CC ? Scheme::CCBilinear
                                                                                      : Scheme::BCCBilinearMid));
                if (!vk || !onDevice)
                    continue;
                auto gpu = renderVulkan(*vk, vol, *on);
                REQUIRE_MESSAGE(gpu.ok(), gpu.error());
                test::checkValidationClean();
                const test::ImageDiff g = test::compareImages(gpu->output, a);
                CHECK_MESSAGE(g.maxFloat == 0.0f, "vulkan != cpu with skipping: " << g.maxFloat << " "
                                                      << test::writeDiffImage(tag + "_vk", gpu->output, a));
                CHECK(g.samplesEqual);
            }
        }
    }
    MESSAGE(gridName(grid) << ": " << renders << " scheme/mode/view cases, skipping == no skipping");
}

} // namespace

TEST_CASE("skipping leaves every image unchanged: CC schemes")
{
    imagesUnchanged(Grid::CC);
}

TEST_CASE("skipping leaves every image unchanged: BCC schemes")
{
    imagesUnchanged(Grid::BCC);
}

// Two slabs of faint data across x with a gap of skippable cells between them: cells 3 .. 2 + n
// along x. One cell (n = 1, at distance 1 from both slabs): where 16 samples span a cell, a
// segment marches on through the gap instead of leaping it (params.cellShift.w >= 1,
// shaders/shared/skipping.h: crossCubes), with more samples and fewer cells leapt than the same
// frame leaping it; at a fine step the frame leaps it. Three cells (the middle one at distance 2):
// the segment ends where it entered the gap, as when leaping. The same image as leaping and as no
// skipping, on both backends.
TEST_CASE("skipping: a one-cell gap is marched through where cells are narrow, leapt where they are wide")
{
    VulkanSession* vk = test::vulkan();
    for (Scheme scheme : {Scheme::CCTrilinear, Scheme::BCCSheared})
        for (int n : {1, 3}) {
            CAPTURE(interpName(scheme));
            CAPTURE(n);
            const Grid grid = schemeGrid(scheme);
            auto lat = syntheticLattice(grid, 32);
            REQUIRE(lat.ok());
            Volume vol;
            vol.lattice = *lat;
            vol.boxMin = glm::dvec3(-1.0);
            vol.boxMax = glm::dvec3(1.0);
            const int cs = macrocellSize(grid);
            // The view is along x, sheared's stack axis then.
            const MacrocellMargins m = macrocellMargins(scheme, 0);
            // Air wherever the gap's cells read (widened by the margins, and a unit more).
            const double air0 = 3.0 * cs - m.below.x - 1.0, air1 = (3.0 + n) * cs + m.above.x + 1.0;
            const double scale = vol.lattice.latticeScale().x, origin = vol.lattice.origin.x;
            auto& data = vol.samples.emplace<std::vector<float>>(vol.lattice.sampleCount());
            for (std::size_t i = 0; i < data.size(); ++i) {
                const glm::dvec3 p = vol.lattice.position(vol.lattice.indexOf(i));
                const double q = std::round((p.x - origin) * scale); // an integer, up to rounding
                data[i] = q < air0 || q > air1 ? 0.1f : 0.0f;
            }
            vol.updateRange();
            const MacrocellGrid cells = buildMacrocells(vol, scheme, 0);
            REQUIRE(cells.cells.x > 4 + n);
            RenderSettings rs;
            rs.width = rs.height = 24;
            rs.ert = 2.0;
            rs.camera.eye = {-3.5, 0.4, 0.3};
            rs.camera.up = {0, 0, 1};
            auto on = prepareFrame(vol, airTransparent(), rs, scheme, &cells);
            REQUIRE_MESSAGE(on.ok(), on.error());
            REQUIRE(on->skipping());
            REQUIRE(on->shear.axis == 0);
            CHECK(detail::paramsOf(*on).cellShift.w >= 1.0f);
            // (At most the three of n = 3, so that its middle cell, at distance 2, is what ends
            // the run there.)
            CHECK(detail::paramsOf(*on).cellShift.w <= 3.0f);
            // The construction: the gap's cells skippable (at distance 1, 2, 1 for n = 3), the
            // cells either side occupied.
            for (int z = 0; z < cells.cells.z; ++z)
                for (int y = 0; y < cells.cells.y; ++y) {
                    const std::size_t row =
                        (std::size_t(z) * std::size_t(cells.cells.y) + std::size_t(y)) * std::size_t(cells.cells.x);
                    REQUIRE(on->cells[row + 2] > 0.0f);
                    for (int k = 0; k < n; ++k)
                        REQUIRE(on->cells[row + 3 + std::size_t(k)] == (k == 1 ? -2.0f : -1.0f));
                    REQUIRE(on->cells[row + 3 + std::size_t(n)] > 0.0f);
                }
            Frame leap = *on;
            detail::paramsOf(leap).cellShift.w = 0.0f;
            rs.skipEmpty = false;
            auto off = prepareFrame(vol, airTransparent(), rs, scheme);
            REQUIRE(off.ok());
            const RenderOutput a = renderCpu(vol, *on);
            const RenderOutput b = renderCpu(vol, leap);
            const RenderOutput c = renderCpu(vol, *off);
            CHECK(test::compareImages(a, c).maxFloat == 0.0f);
            CHECK(test::compareImages(b, c).maxFloat == 0.0f);
            CHECK(b.totalSamples() < c.totalSamples());
            if (n == 1) {
                CHECK(a.totalSamples() > b.totalSamples());
                CHECK(a.totalLeapt() < b.totalLeapt());
            } else {
                CHECK(a.samples == b.samples);
                CHECK(a.leapt == b.leapt);
            }
            if (vk) {
                for (const auto* f : {&*on, &leap}) {
                    auto gpu = renderVulkan(*vk, vol, *f);
                    REQUIRE_MESSAGE(gpu.ok(), gpu.error());
                    test::checkValidationClean();
                    const test::ImageDiff g = test::compareImages(gpu->output, f == &leap ? b : a);
                    CHECK(g.maxFloat == 0.0f);
                    CHECK(g.samplesEqual);
                }
            }
            // A fine step: 16 samples do not span a cell, and the frame leaps the gap (plane-locked
            // schemes step from plane to plane, a cell's width in planes apart).
            if (planeLocked(scheme))
                continue;
            rs.skipEmpty = true;
            rs.step = 0.1;
            auto fine = prepareFrame(vol, airTransparent(), rs, scheme, &cells);
            REQUIRE(fine.ok());
            CHECK(detail::paramsOf(*fine).cellShift.w == 0.0f);
        }
}

TEST_CASE("bricks: a volume split into several texel buffers renders and probes as one")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    for (Grid grid : {Grid::CC, Grid::BCC}) {
        Volume vol = ballVolume(grid, 20);
        // uint16, so that the brick split is not at a multiple of 4 bytes.
        Volume typed = vol;
        typed.allocate(VoxelType::UInt16);
        auto& words = std::get<std::vector<std::uint16_t>>(typed.samples);
        for (std::size_t i = 0; i < words.size(); ++i)
            words[i] = std::uint16_t(std::lround(vol.floats()[i] * 60000.0f));
        typed.updateRange();
        const std::uint64_t n = typed.sampleCount();
        std::uint64_t brick = 1;
        while (brick * 8 < n)
            brick *= 2; // 5..8 bricks, the last one partial
        CAPTURE(gridName(grid));
        CAPTURE(n);
        CAPTURE(brick);

        RenderSettings rs;
        rs.width = rs.height = 32;
        rs.camera = orbitCamera(typed, OrbitView{});
        const Scheme scheme = defaultScheme(grid);
        auto frame = prepareFrame(typed, airTransparent(60000.0), rs, scheme);
        REQUIRE_MESSAGE(frame.ok(), frame.error());
        vk->maxBrickSamples = 0;
        auto whole = renderVulkan(*vk, typed, *frame);
        REQUIRE_MESSAGE(whole.ok(), whole.error());
        std::vector<glm::vec3> points;
        std::mt19937 rng(3);
        std::uniform_real_distribution<float> u(-1.1f, 1.1f);
        for (int i = 0; i < 4000; ++i)
            points.push_back({u(rng), u(rng), u(rng)});
        const ProbeFrame pp = probeFrame(typed, frame->shear);
        auto probeWhole = probeVulkan(*vk, typed, pp, scheme, points);
        REQUIRE(probeWhole.ok());

        vk->maxBrickSamples = brick;
        auto gv = vk->renderer->createVolume(typed, {.maxBrickSamples = brick});
        REQUIRE_MESSAGE(gv.ok(), gv.error());
        CHECK(vk->renderer->volumeInfo(*gv)->bricks >= 5);
        CHECK(vk->renderer->volumeInfo(*gv)->bricks <= 8);
        vk->renderer->destroyVolume(*gv);
        auto split = renderVulkan(*vk, typed, *frame);
        auto probeSplit = probeVulkan(*vk, typed, pp, scheme, points);
        vk->maxBrickSamples = 0;
        REQUIRE_MESSAGE(split.ok(), split.error());
        REQUIRE(probeSplit.ok());
        test::checkValidationClean();
        const test::ImageDiff d = test::compareImages(split->output, whole->output);
        CHECK(d.maxFloat == 0.0f);
        CHECK(d.samplesEqual);
        CHECK(*probeSplit == *probeWhole);
        const RenderOutput cpu = renderCpu(typed, *frame);
        CHECK(test::compareImages(cpu, split->output).maxFloat == 0.0f);

        // More bricks than the shader has bindings for: refused, with the reason.
        auto tooMany = vk->renderer->createVolume(typed, {.maxBrickSamples = brick / 4});
        REQUIRE_FALSE(tooMany.ok());
        CHECK(tooMany.error().find("texel buffers") != std::string::npos);
    }
}

TEST_CASE("a 512^3 uint16 volume (256 MiB) renders on the device and matches the CPU")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    // 2^27 samples, 256 MiB: twice maxStorageBufferRange on lavapipe. Rendered whole and split into
    // four bricks of 2^25 samples (what a device with a smaller texel-buffer limit gets).
    Volume vol;
    vol.lattice.grid = Grid::CC;
    vol.lattice.dims = glm::ivec3(512);
    vol.lattice.origin = glm::dvec3(-1.0);
    vol.lattice.spacing = glm::dvec3(2.0 / 511.0);
    vol.boxMin = glm::dvec3(-1.0);
    vol.boxMax = glm::dvec3(1.0);
    vol.allocate(VoxelType::UInt16); // zeros
    auto& words = std::get<std::vector<std::uint16_t>>(vol.samples);
    // The ball, with a fine integer texture that only the full resolution resolves; zero outside
    // it (radius 0.55), so only the rows that meet it are filled (under the sanitizers, filling
    // all 2^27 samples took most of this test's time).
    auto coord = [&](int i) { return vol.lattice.origin.x + vol.lattice.spacing.x * double(i); };
    for (int k = 0; k < 512; ++k)
        for (int j = 0; j < 512; ++j) {
            const double y = coord(j), z = coord(k);
            if (y * y + z * z >= 0.55 * 0.55 + 1e-9) // a margin for ball()'s own rounding
                continue;
            for (int i = 0; i < 512; ++i) {
                const glm::dvec3 p = vol.lattice.position({i, j, k});
                const double v = ball(p) * 50000.0;
                words[vol.lattice.linearIndex({i, j, k})] =
                    std::uint16_t(v > 0.0 ? std::lround(v) + ((i ^ j ^ k) & 255) : 0);
            }
        }
    vol.updateRange();
    REQUIRE(vol.byteSize() == std::size_t(256) << 20);

    RenderSettings rs;
    rs.width = rs.height = 48;
    rs.step = 1.0;
    rs.camera = orbitCamera(vol, OrbitView{});
    const Scheme scheme = Scheme::CCTrilinear;
    const MacrocellGrid cells = buildMacrocells(vol);
    auto frame = prepareFrame(vol, airTransparent(50000.0), rs, scheme, &cells);
    REQUIRE_MESSAGE(frame.ok(), frame.error());
    const RenderOutput cpu = renderCpu(vol, *frame);
    for (std::uint64_t brick : {std::uint64_t(0), std::uint64_t(1) << 25}) {
        CAPTURE(brick);
        vk->maxBrickSamples = brick;
        auto gpu = renderVulkan(*vk, vol, *frame);
        vk->maxBrickSamples = 0;
        REQUIRE_MESSAGE(gpu.ok(), gpu.error());
        test::checkValidationClean();
        const test::ImageDiff d = test::compareImages(gpu->output, cpu);
        CHECK(d.maxFloat == 0.0f);
        CHECK(d.samplesEqual);
        // The ball covers about a tenth of the image, opaque.
        CHECK(std::count_if(gpu->output.pixels.begin(), gpu->output.pixels.end(),
                            [](const glm::vec4& p) { return p.a > 0.5f; }) > 48 * 48 / 20);
        CHECK(gpu->output.totalLeapt() > 0);
    }
}

TEST_CASE("pipeline cache: written when a renderer goes, read by the next, a bad file ignored")
{
    if (!test::vulkan())
        return;
    const std::string dir = test::scratchDir("pipeline-cache");
    const Volume vol = ballVolume(Grid::CC, 12);
    RenderSettings rs;
    rs.width = rs.height = 8;
    auto frame = prepareFrame(vol, airTransparent(), rs, Scheme::CCTrilinear);
    REQUIRE(frame.ok());
    ContextOptions co;
    co.validation = true;
    RendererOptions ro;
    ro.pipelineCacheDir = dir;
    auto cacheFile = [&] {
        for (const auto& e : std::filesystem::directory_iterator(dir))
            if (e.path().extension() == ".bin")
                return e.path();
        return std::filesystem::path();
    };
    RenderOutput first;
    for (int run = 0; run < 3; ++run) {
        CAPTURE(run);
        if (run == 2) { // garbage where the cache was: ignored, then replaced
            std::FILE* g = std::fopen(cacheFile().c_str(), "wb");
            REQUIRE(g != nullptr);
            std::fputs("not a pipeline cache, but long enough to have a header", g);
            std::fclose(g);
        }
        {
            auto s = VulkanSession::open(co, ro);
            REQUIRE_MESSAGE(s.ok(), s.error());
            auto r = renderVulkan(*s, vol, *frame);
            REQUIRE_MESSAGE(r.ok(), r.error());
            CHECK(s->context->validationMessages().empty());
            if (run == 0)
                first = r->output;
            else
                CHECK(test::compareImages(r->output, first).maxFloat == 0.0f);
        } // the renderer writes the cache as it goes
        // At least the header, naming this device (lavapipe keeps nothing more: it does not cache
        // compiled pipelines).
        const auto path = cacheFile();
        REQUIRE_FALSE(path.empty());
        REQUIRE(std::filesystem::file_size(path) >= 16 + VK_UUID_SIZE);
        std::uint32_t head[4] = {};
        std::FILE* f = std::fopen(path.c_str(), "rb");
        REQUIRE(f != nullptr);
        CHECK(std::fread(head, sizeof(head), 1, f) == 1);
        std::fclose(f);
        CHECK(head[1] == VK_PIPELINE_CACHE_HEADER_VERSION_ONE);
        CHECK(head[2] == test::vulkan()->context->properties().vendorID);
        CHECK(head[3] == test::vulkan()->context->properties().deviceID);
    }
}
