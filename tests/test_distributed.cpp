// Distributed rendering without MPI (<bccray/distributed.hpp>): a volume split into blocks, each
// block rendered from its own samples and ghosts, the segments composited in visibility order,
// against the single render of the whole volume. mip and iso: bit for bit; dvr: within the
// bound docs/distributed.md derives (float reassociation; with early termination, after the
// restart pass, the same).
// The MPI runs of the same are test_mpi's.
#include <doctest/doctest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "distributed.hpp"
#include "macrocells.hpp"
#include "prefilter.hpp"
#include "scenes.hpp"
#include "support.hpp"

using namespace bccray;

namespace {

// Renders every block of `d` of `whole` (unfiltered samples: a prefiltered scheme's blocks are
// prefiltered on their own) and composites them; samples: the blocks' sample count. dvr with
// early termination: with `restart`, the pixels restartOpacities names are rendered again.
struct Composite
{
    RenderOutput image;
    std::uint64_t samples = 0;
    std::size_t restarted = 0; // pixels rendered again, all blocks
};

RenderOutput renderBlock(const Volume& vol, const Frame& frame, const RenderSettings& rs, VulkanSession* vk)
{
    if (!vk)
        return renderCpu(vol, frame);
    auto gpu = renderVulkan(*vk, vol, frame);
    REQUIRE_MESSAGE(gpu.ok(), gpu.error());
    test::checkValidationClean();
    const RenderOutput cpu = renderCpu(vol, frame);
    const test::ImageDiff g = test::compareImages(gpu->output, cpu);
    const std::size_t at = std::size_t(g.firstY * rs.width + g.firstX);
    CHECK_MESSAGE(g.maxFloat == 0.0f, "vulkan != cpu by " << g.maxFloat << " at " << g.firstX << "," << g.firstY
                                                          << ": gpu " << gpu->output.pixels[at].x << " "
                                                          << gpu->output.pixels[at].w << " cpu " << cpu.pixels[at].x
                                                          << " " << cpu.pixels[at].w);
    return std::move(gpu->output);
}

Composite renderBlocks(const Volume& whole, const Decomposition& d, const TransferFunction& tf, const RenderSettings& rs,
                       Scheme scheme, VulkanSession* vk = nullptr, bool restart = true)
{
    Composite c;
    std::vector<RenderOutput> segs(d.blocks.size());
    std::vector<Volume> vols;
    std::vector<Frame> frames;
    for (std::size_t b = 0; b < d.blocks.size(); ++b) {
        auto vol = extractBlock(whole, d, int(b));
        REQUIRE_MESSAGE(vol.ok(), vol.error());
        if (schemeNeedsPrefilter(scheme)) {
            auto coef = prefilterFor(*vol, scheme);
            REQUIRE(coef.ok());
            coef->minValue = vol->minValue;
            coef->maxValue = vol->maxValue;
            *vol = std::move(*coef);
        }
        auto frame = prepareBlockFrame(*vol, d, int(b), tf, rs, scheme);
        REQUIRE_MESSAGE(frame.ok(), frame.error());
        CAPTURE(b);
        segs[b] = renderBlock(*vol, *frame, rs, vk);
        c.samples += segs[b].totalSamples();
        vols.push_back(std::move(*vol));
        frames.push_back(std::move(*frame));
    }
    const std::vector<int> front = visibilityOrder(d, rs.camera.eye);
    auto ordered = [&] {
        std::vector<std::span<const glm::vec4>> order;
        for (int b : front)
            order.emplace_back(segs[std::size_t(b)].pixels);
        return order;
    };
    const std::size_t count = std::size_t(rs.width) * std::size_t(rs.height);
    if (restart) {
        std::vector<std::vector<float>> opacities(d.blocks.size(), std::vector<float>(count));
        std::vector<std::span<float>> op;
        for (int b : front)
            op.emplace_back(opacities[std::size_t(b)]);
        auto any = restartOpacities(frames[0], ordered(), op);
        REQUIRE_MESSAGE(any.ok(), any.error());
        for (std::size_t b = 0; *any && b < d.blocks.size(); ++b) {
            const auto n = std::size_t(std::count_if(opacities[b].begin(), opacities[b].end(), [](float o) { return o >= 0.0f; }));
            if (n == 0)
                continue;
            auto again = restartFrame(frames[b], opacities[b]);
            REQUIRE_MESSAGE(again.ok(), again.error());
            CAPTURE(b);
            const RenderOutput r = renderBlock(vols[b], *again, rs, vk);
            REQUIRE(mergeRestart(segs[b].pixels, r.pixels, opacities[b]).ok());
            c.restarted += n;
        }
    }
    c.image.width = rs.width;
    c.image.height = rs.height;
    c.image.pixels.resize(count);
    c.image.samples.assign(count, 0u);
    c.image.leapt.assign(count, 0u);
    auto ok = compositeSegments(frames[0], rs.background, ordered(), c.image.pixels);
    REQUIRE_MESSAGE(ok.ok(), ok.error());
    return c;
}

RenderOutput renderWhole(const Volume& vol, const TransferFunction& tf, const RenderSettings& rs, Scheme scheme)
{
    Volume v = vol;
    if (schemeNeedsPrefilter(scheme)) {
        auto coef = prefilterFor(vol, scheme);
        REQUIRE(coef.ok());
        v = std::move(*coef);
    }
    auto frame = prepareFrame(v, tf, rs, scheme);
    REQUIRE_MESSAGE(frame.ok(), frame.error());
    return renderCpu(v, *frame);
}

RenderSettings settingsFor(const Volume& vol, RenderMode mode, Scheme scheme)
{
    RenderSettings rs;
    rs.width = 40;
    rs.height = 36;
    rs.mode = mode;
    rs.isoValue = 0.3;
    rs.background = glm::dvec3(0.2, 0.3, 0.4);
    rs.skipEmpty = false;
    rs.ert = 2.0; // off: the dvr bound is the reassociation's alone
    OrbitView ov;
    ov.azimuthDeg = 35;
    ov.elevationDeg = 28;
    ov.distance = 2.6;
    rs.camera = orbitCamera(vol, ov);
    (void)scheme;
    return rs;
}

Decomposition decomposed(const Volume& vol, const RenderSettings& rs, Scheme scheme, int blocks)
{
    auto g = ghostSamples(vol.lattice, scheme, rs);
    REQUIRE_MESSAGE(g.ok(), g.error());
    auto d = decompose(vol.lattice, vol.boxMin, vol.boxMax, blocks, *g);
    REQUIRE_MESSAGE(d.ok(), d.error());
    return *d;
}

// dvr: segments composited in float differ from the sample-by-sample sum by reassociation: each
// of the n compositing steps of a ray rounds its colour and opacity once, within 2^-24 of values
// at most 1, and the segments' recombination adds one step per block; docs/distributed.md bounds
// the difference by 4 (n + blocks) 2^-24, n the ray's samples (refinements included).
float dvrBound(const RenderOutput& whole, int blocks)
{
    const std::uint32_t n = whole.samples.empty() ? 0u : *std::max_element(whole.samples.begin(), whole.samples.end());
    return 4.0f * float(n + std::uint32_t(blocks)) * 0x1p-24f;
}

} // namespace

TEST_CASE("distributed: every scheme and mode, 1 to 8 blocks, equals the single render")
{
    const TransferFunction tf = test::airTransparent();
    for (Grid grid : {Grid::CC, Grid::BCC}) {
        const Volume vol = test::ballVolume(grid, 20);
        for (Scheme scheme : allSchemes()) {
            if (schemeGrid(scheme) != grid)
                continue;
            for (RenderMode mode : {RenderMode::DVR, RenderMode::MIP, RenderMode::ISO}) {
                const RenderSettings rs = settingsFor(vol, mode, scheme);
                const RenderOutput whole = renderWhole(vol, tf, rs, scheme);
                // Prefiltered schemes filter every block again (with a margin of up to 24 lattice
                // units: at 8 blocks each is most of the volume): two counts for them.
                const std::vector<int> counts = schemeNeedsPrefilter(scheme) ? std::vector<int>{2, 5}
                                                                              : std::vector<int>{1, 2, 3, 5, 8};
                for (int blocks : counts) {
                    CAPTURE(interpName(scheme));
                    CAPTURE(gridName(grid));
                    CAPTURE(modeName(mode));
                    CAPTURE(blocks);
                    const Decomposition d = decomposed(vol, rs, scheme, blocks);
                    REQUIRE(d.blocks.size() == std::size_t(blocks));
                    const Composite c = renderBlocks(vol, d, tf, rs, scheme);
                    const test::ImageDiff diff = test::compareImages(c.image, whole);
                    if (schemeNeedsPrefilter(scheme) && blocks > 1) {
                        // Each block's coefficients from its own samples: within the prefilter's decay.
                        CHECK_MESSAGE(diff.maxFloat <= 1e-4f, "prefiltered blocks differ by " << diff.maxFloat);
                    } else if (mode == RenderMode::DVR) {
                        CHECK_MESSAGE(diff.maxFloat <= dvrBound(whole, blocks), "dvr segments differ by " << diff.maxFloat);
                    } else {
                        CHECK_MESSAGE(diff.maxFloat == 0.0f, modeName(mode) << " differs by " << diff.maxFloat << " "
                                                                << test::writeDiffImage("distributed", c.image, whole));
                    }
                    CHECK(diff.max8 <= (mode == RenderMode::DVR || schemeNeedsPrefilter(scheme) ? 1 : 0));
                    // Each sample of each ray is taken once: dvr (no refinement) and mip take
                    // exactly the single render's samples (iso's blocks also open their first
                    // interval and march on behind a hit).
                    if (mode != RenderMode::ISO)
                        CHECK(c.samples == whole.totalSamples());
                }
            }
        }
    }
}

TEST_CASE("distributed: early termination, skipping, refinement, lattice gradients, clipping and a camera inside")
{
    const TransferFunction tf = test::airTransparent(0.4); // opaque enough for ert to stop rays
    for (Grid grid : {Grid::CC, Grid::BCC}) {
        const Volume vol = test::ballVolume(grid, 24);
        const Scheme scheme = defaultScheme(grid);
        CAPTURE(gridName(grid));
        SUBCASE("early termination: the restart pass gives the single render's samples")
        {
            RenderSettings rs = settingsFor(vol, RenderMode::DVR, scheme);
            for (double ert : {0.95, 0.99}) {
                rs.ert = ert;
                const RenderOutput whole = renderWhole(vol, tf, rs, scheme);
                for (int blocks : {2, 4, 8}) {
                    const Decomposition d = decomposed(vol, rs, scheme, blocks);
                    const Composite once = renderBlocks(vol, d, tf, rs, scheme, nullptr, false);
                    const Composite c = renderBlocks(vol, d, tf, rs, scheme);
                    const float before = test::compareImages(once.image, whole).maxFloat;
                    const float diff = test::compareImages(c.image, whole).maxFloat;
                    // Without the restart: up to 1 - ert more, and this scene reaches beyond the
                    // rounding bound; with it, the rounding bound alone.
                    CHECK(before <= float(1.0 - ert) + dvrBound(whole, blocks));
                    CHECK(before > dvrBound(whole, blocks));
                    CHECK(c.restarted > 0);
                    CHECK(diff <= dvrBound(whole, blocks));
                    MESSAGE("ert " << ert << ", " << blocks << " blocks: largest difference " << before
                                   << " without the restart, " << diff << " with it (" << c.restarted
                                   << " pixels rendered again; bound " << dvrBound(whole, blocks) << ")");
                }
            }
        }
        SUBCASE("skipping leaves the composite unchanged")
        {
            for (RenderMode mode : {RenderMode::DVR, RenderMode::MIP, RenderMode::ISO}) {
                RenderSettings rs = settingsFor(vol, mode, scheme);
                const Decomposition d = decomposed(vol, rs, scheme, 4);
                const Composite off = renderBlocks(vol, d, tf, rs, scheme);
                rs.skipEmpty = true;
                const Composite on = renderBlocks(vol, d, tf, rs, scheme);
                CHECK(test::compareImages(on.image, off.image).maxFloat == 0.0f);
                CHECK(on.samples < off.samples);
            }
        }
        SUBCASE("refinement, lattice gradients, jitter")
        {
            RenderSettings rs = settingsFor(vol, RenderMode::DVR, scheme);
            rs.adaptiveThreshold = 0.02;
            rs.shading.gradients = Gradients::Lattice;
            rs.jitterSeed = 7u;
            if (planeLocked(scheme))
                rs.jitterSeed.reset();
            const RenderOutput whole = renderWhole(vol, tf, rs, scheme);
            const Composite c = renderBlocks(vol, decomposed(vol, rs, scheme, 5), tf, rs, scheme);
            const float diff = test::compareImages(c.image, whole).maxFloat;
            CHECK(diff <= dvrBound(whole, 5));
            MESSAGE("refinement: largest difference " << diff << ", bound " << dvrBound(whole, 5));
        }
        SUBCASE("a clip box and a camera inside the volume")
        {
            for (RenderMode mode : {RenderMode::DVR, RenderMode::ISO}) {
                RenderSettings rs = settingsFor(vol, mode, scheme);
                rs.camera.eye = glm::dvec3(0.1, -0.3, 0.05);
                rs.camera.center = glm::dvec3(0.3, 1.0, 0.2);
                rs.camera.fovDeg = 70.0;
                rs.clipBox = std::pair(glm::dvec3(-0.8, -0.9, -0.2), glm::dvec3(0.9, 0.7, 0.8));
                const RenderOutput whole = renderWhole(vol, tf, rs, scheme);
                const Composite c = renderBlocks(vol, decomposed(vol, rs, scheme, 8), tf, rs, scheme);
                const float bound = mode == RenderMode::DVR ? dvrBound(whole, 8) : 0.0f;
                CHECK(test::compareImages(c.image, whole).maxFloat <= bound);
            }
        }
    }
}

TEST_CASE("distributed: the blocks render alike on both backends")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    const TransferFunction tf = test::airTransparent();
    for (Grid grid : {Grid::CC, Grid::BCC}) {
        const Volume vol = test::ballVolume(grid, 20);
        for (Scheme scheme : {defaultScheme(grid), grid == Grid::CC ? Scheme::CCCatmullRom : Scheme::BCCBoxSplineQI})
            for (RenderMode mode : {RenderMode::DVR, RenderMode::MIP, RenderMode::ISO}) {
                CAPTURE(interpName(scheme));
                CAPTURE(modeName(mode));
                RenderSettings rs = settingsFor(vol, mode, scheme);
                rs.skipEmpty = true;
                const Decomposition d = decomposed(vol, rs, scheme, 3);
                const Composite gpu = renderBlocks(vol, d, tf, rs, scheme, vk);
                const Composite cpu = renderBlocks(vol, d, tf, rs, scheme);
                CHECK(test::compareImages(gpu.image, cpu.image).maxFloat == 0.0f);
                if (mode == RenderMode::DVR) { // the restart pass too
                    rs.ert = 0.9;
                    const Composite g = renderBlocks(vol, d, test::airTransparent(0.4), rs, scheme, vk);
                    const Composite k = renderBlocks(vol, d, test::airTransparent(0.4), rs, scheme);
                    CHECK(g.restarted > 0);
                    CHECK(g.restarted == k.restarted);
                    CHECK(test::compareImages(g.image, k.image).maxFloat == 0.0f);
                }
            }
    }
}

TEST_CASE("distributed: decompositions cover the lattice once, and bad input is refused")
{
    // Ranks take runs of consecutive blocks, every block once, as evenly as the counts allow.
    for (int blocks : {1, 5, 7, 64})
        for (int ranks = 1; ranks <= blocks; ranks += 2) {
            int next = 0, fewest = blocks, most = 0;
            for (int r = 0; r < ranks; ++r) {
                const auto [first, last] = blocksOfRank(blocks, ranks, r);
                CHECK(first == next);
                next = last;
                fewest = std::min(fewest, last - first);
                most = std::max(most, last - first);
            }
            CHECK(next == blocks);
            CHECK(fewest >= 1);
            CHECK(most - fewest <= 1);
        }
    CHECK(blocksOfRank(4, 2, 2) == std::pair(0, 0));

    auto lat = syntheticLattice(Grid::BCC, 16);
    REQUIRE(lat.ok());
    for (int blocks : {1, 2, 3, 7, 16, 64}) {
        auto d = decompose(*lat, glm::dvec3(-1), glm::dvec3(1), blocks, glm::ivec3(3));
        REQUIRE_MESSAGE(d.ok(), d.error());
        CHECK(d->blocks.size() == std::size_t(blocks));
        std::size_t owned = 0;
        for (const Block& b : d->blocks) {
            const glm::ivec3 n = b.hi - b.lo;
            CHECK(n.x >= 1);
            CHECK(n.y >= 1);
            CHECK(n.z >= 2);
            CHECK(b.storedLo.z % 2 == 0);
            owned += std::size_t(n.x) * std::size_t(n.y) * std::size_t(n.z);
        }
        CHECK(owned == lat->sampleCount());
        // Every eye sees every block once.
        std::vector<int> order = visibilityOrder(*d, glm::dvec3(0.3, -4.0, 2.0));
        std::sort(order.begin(), order.end());
        for (int i = 0; i < blocks; ++i)
            CHECK(order[std::size_t(i)] == i);
    }
    CHECK_FALSE(decompose(*lat, glm::dvec3(-1), glm::dvec3(1), 0, glm::ivec3(3)).ok());
    CHECK_FALSE(decompose(*lat, glm::dvec3(-1), glm::dvec3(1), 5000, glm::ivec3(3)).ok());
    Lattice small = *lat;
    small.dims = glm::ivec3(3, 3, 4);
    auto tooMany = decompose(small, glm::dvec3(-1), glm::dvec3(1), 19, glm::ivec3(3));
    REQUIRE_FALSE(tooMany.ok());
    CHECK(tooMany.error().find("too small") != std::string::npos);

    const Volume vol = test::ballVolume(Grid::CC, 16);
    RenderSettings rs = settingsFor(vol, RenderMode::DVR, Scheme::CCTrilinear);
    const Decomposition d = decomposed(vol, rs, Scheme::CCTrilinear, 2);
    auto b0 = extractBlock(vol, d, 0);
    REQUIRE(b0.ok());
    auto wrong = prepareBlockFrame(*b0, d, 1, test::airTransparent(), rs, Scheme::CCTrilinear);
    REQUIRE_FALSE(wrong.ok());
    CHECK(wrong.error().find("not block 1") != std::string::npos);
    CHECK_FALSE(ghostSamples(vol.lattice, Scheme::BCCSheared, rs).ok());

    // The restart pass refuses what is not a dvr block frame, and opacities that do not fit.
    rs.ert = 0.9;
    auto block = prepareBlockFrame(*b0, d, 0, test::airTransparent(), rs, Scheme::CCTrilinear);
    REQUIRE(block.ok());
    const std::size_t pixels = std::size_t(rs.width) * std::size_t(rs.height);
    std::vector<float> op(pixels, -1.0f);
    op[3] = 0.5f;
    auto again = restartFrame(*block, op);
    REQUIRE(again.ok());
    CHECK(again->cells.size() == block->cells.size() + pixels);
    auto refused = [&](const Result<Frame>& r, const char* text) {
        REQUIRE_FALSE(r.ok());
        CHECK_MESSAGE(r.error().find(text) != std::string::npos, r.error());
    };
    refused(restartFrame(*again, op), "a restart pass already");
    refused(restartFrame(*block, std::span<const float>(op).first(pixels - 1)), "restart opacities for");
    op[3] = 1.5f;
    refused(restartFrame(*block, op), "not in (0, 1]");
    op[3] = 0.0f;
    refused(restartFrame(*block, op), "not in (0, 1]");
    op[3] = 0.5f;
    auto whole = prepareFrame(vol, test::airTransparent(), rs, Scheme::CCTrilinear);
    REQUIRE(whole.ok());
    refused(restartFrame(*whole, op), "needs a block's frame");
    RenderSettings mipSettings = rs;
    mipSettings.mode = RenderMode::MIP;
    auto mip = prepareBlockFrame(*b0, d, 0, test::airTransparent(), mipSettings, Scheme::CCTrilinear);
    REQUIRE(mip.ok());
    refused(restartFrame(*mip, op), "only dvr");
    std::vector<glm::vec4> seg(4), other(3);
    CHECK_FALSE(mergeRestart(seg, other, std::vector<float>(4, 0.5f)).ok());
    // The stop opacity: ert itself with nothing in front, 0 once the front reaches ert, none
    // without early termination.
    CHECK(segmentStopOpacity(0.0f, 0.99f) == 0.99f);
    CHECK(segmentStopOpacity(0.99f, 0.99f) == 0.0f);
    CHECK(segmentStopOpacity(0.5f, 0.9f) == doctest::Approx(0.8));
    CHECK(segmentStopOpacity(0.5f, 2.0f) > 1.0f);

    rs.step = 0.0;
    CHECK_FALSE(ghostSamples(vol.lattice, Scheme::CCTrilinear, rs).ok());
}
