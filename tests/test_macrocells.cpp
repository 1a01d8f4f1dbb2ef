// The macrocell grid (engine/macrocells.hpp) against what it must bound: every reconstruction
// inside a cell lies in the cell's range, each scheme's margins hold its footprint, what a frame may
// skip follows its transfer function and mode, the distance map is exact, the bounds of the
// occupied cells. (What skipping does to images: test_skipping.cpp.)
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "frame_access.hpp"
#include "macrocells.hpp"
#include "scenes.hpp"
#include "support.hpp"

using namespace bccray;
using bccray::test::airTransparent;
using bccray::test::ballVolume;

namespace {

// The cell of lattice coordinates q, as the shader finds it (shaders/shared/skipping.h: cellOf):
// c*size <= q < (c+1)*size exactly, clamped to the grid.
std::size_t cellIndex(const MacrocellGrid& g, glm::vec3 q)
{
    glm::ivec3 c;
    const float b = float(g.cellSize);
    for (int a = 0; a < 3; ++a) {
        int i = int(std::floor(q[a] / b));
        if (float(i) * b > q[a])
            i -= 1;
        else if (float(i + 1) * b <= q[a])
            i += 1;
        c[a] = std::clamp(i, 0, g.cells[a] - 1);
    }
    return (std::size_t(c.z) * std::size_t(g.cells.y) + std::size_t(c.y)) * std::size_t(g.cells.x) + std::size_t(c.x);
}

// Zeros on a lattice of several cells along each axis, its box the lattice's bounds.
Volume zeroVolume(Grid grid)
{
    Volume vol;
    vol.lattice.grid = grid;
    vol.lattice.dims = grid == Grid::CC ? glm::ivec3(30, 21, 17) : glm::ivec3(15, 11, 34);
    vol.boxMin = vol.lattice.boundsMin();
    vol.boxMax = vol.lattice.boundsMax();
    vol.samples.emplace<std::vector<float>>(vol.lattice.sampleCount(), 0.0f);
    return vol;
}

} // namespace

TEST_CASE("macrocells: every reconstruction inside a cell lies in the cell's range")
{
    // Random data, so that no scheme's value is bounded by accident; points all over the lattice
    // and up to a unit beyond it (a ray samples inside the volume's box, the lattice's bounds, and
    // rounding stays well within a unit of it), and on and beside the cell faces.
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    for (Grid grid : {Grid::CC, Grid::BCC}) {
        Volume vol = zeroVolume(grid);
        auto& data = vol.floats();
        for (float& v : data)
            v = unit(rng) * 100.0f - 50.0f;
        vol.updateRange();
        const MacrocellGrid wide = buildMacrocells(vol);
        CHECK(wide.cells == macrocellCount(vol.lattice));
        CHECK(wide.count() > 8);
        const glm::vec3 ext = grid == Grid::CC ? glm::vec3(vol.lattice.dims - 1)
                                               : glm::vec3(2 * vol.lattice.dims.x - 1, 2 * vol.lattice.dims.y - 1,
                                                           vol.lattice.dims.z - 1);
        std::uniform_real_distribution<float> across(-4.0f, 1.0f);
        int checked = 0, outside = 0;
        for (Scheme scheme : allSchemes()) {
            if (schemeGrid(scheme) != grid)
                continue;
            // The scheme's own margins for each stack axis, the narrowest that must hold (the
            // scheme's for any view and the grid's are wider).
            const MacrocellGrid any = buildMacrocells(vol, scheme);
            CHECK(wide.margins.holds(any.margins));
            for (int axis = 0; axis < 3; ++axis) {
                const MacrocellGrid g = buildMacrocells(vol, scheme, axis);
                CHECK(any.margins.holds(g.margins));
                for (int i = 0; i < 1500; ++i) {
                    glm::vec3 q;
                    for (int a = 0; a < 3; ++a) {
                        q[a] = -1.0f + unit(rng) * (ext[a] + 2.0f);
                        // Every third point on or right beside a cell face.
                        if (i % 3 == 0)
                            q[a] = std::round(q[a] / float(g.cellSize)) * float(g.cellSize) + across(rng) * 1e-3f;
                    }
                    ShearFrame sf{axis, i % 2 ? 1 : -1, i % 4 < 2 ? 1 : -1};
                    const float v = reconstructAtLattice(vol, scheme, q, sf);
                    const std::size_t c = cellIndex(g, q);
                    CAPTURE(gridName(schemeGrid(scheme)));
                    CAPTURE(interpName(scheme));
                    CAPTURE(q.x);
                    CAPTURE(q.y);
                    CAPTURE(q.z);
                    // The scheme's range: the samples' range, widened by the weight bound for
                    // catmull-rom (negative weights), which this random volume does leave.
                    const glm::vec2 range = macrocellRange(g, c, scheme);
                    REQUIRE(range.x <= v);
                    REQUIRE(v <= range.y);
                    if (v < g.lo[c] || v > g.hi[c])
                        ++outside;
                    ++checked;
                }
            }
        }
        MESSAGE(gridName(grid) << ": " << checked << " reconstructions inside their cell's range, " << outside
                               << " of them outside the samples' own range (catmull-rom)");
        if (grid == Grid::CC)
            CHECK(outside > 0); // the widening is needed, so this test would catch its absence
    }
}

TEST_CASE("macrocells: each scheme's margins hold its footprint")
{
    // A few unit spikes in zeros: a cell whose margins miss every spike has the range [0, 0], so a
    // non-zero reconstruction there means the scheme reads beyond the margins. Points near the
    // spikes (where the reconstructions are non-zero), a third of them on or beside cell faces.
    std::mt19937 rng(17);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    for (Grid grid : {Grid::CC, Grid::BCC}) {
        Volume vol = zeroVolume(grid);
        auto& data = vol.floats();
        std::vector<glm::vec3> spikes;
        for (int i = 0; i < 6; ++i) {
            const std::size_t at = std::size_t(unit(rng) * float(data.size() - 1));
            data[at] = 1.0f;
            const glm::ivec3 idx = vol.lattice.indexOf(at);
            // Lattice coordinates (BCC: x = 2i + (k & 1), y = 2j + (k & 1), z = k).
            spikes.push_back(grid == Grid::CC ? glm::vec3(idx)
                                              : glm::vec3(2 * idx.x + (idx.z & 1), 2 * idx.y + (idx.z & 1), idx.z));
        }
        vol.updateRange();
        // Points as far as a unit beyond the lattice, as in the test above.
        const glm::vec3 ext = grid == Grid::CC ? glm::vec3(vol.lattice.dims - 1)
                                               : glm::vec3(2 * vol.lattice.dims.x - 1, 2 * vol.lattice.dims.y - 1,
                                                           vol.lattice.dims.z - 1);
        std::uniform_real_distribution<float> near(-4.5f, 4.5f), across(-1.0f, 1.0f);
        int nonzero = 0;
        for (Scheme scheme : allSchemes()) {
            if (schemeGrid(scheme) != grid)
                continue;
            // The margins for each stack axis: the narrowest (for the schemes with a stack, 0
            // along the stack axis).
            const MacrocellGrid byAxis[3] = {buildMacrocells(vol, scheme, 0), buildMacrocells(vol, scheme, 1),
                                             buildMacrocells(vol, scheme, 2)};
            for (int i = 0; i < 6000; ++i) {
                const MacrocellGrid& g = byAxis[i % 3];
                glm::vec3 q = spikes[std::size_t(i) % spikes.size()];
                for (int a = 0; a < 3; ++a) {
                    q[a] += near(rng);
                    if (i % 3 == 0)
                        q[a] = std::round(q[a] / float(g.cellSize)) * float(g.cellSize) + across(rng) * 1e-3f;
                    q[a] = std::clamp(q[a], -1.0f, ext[a] + 1.0f);
                }
                ShearFrame sf{i % 3, i % 2 ? 1 : -1, i % 4 < 2 ? 1 : -1};
                const float v = reconstructAtLattice(vol, scheme, q, sf);
                const glm::vec2 range = macrocellRange(g, cellIndex(g, q), scheme);
                CAPTURE(gridName(schemeGrid(scheme)));
                CAPTURE(interpName(scheme));
                CAPTURE(q.x);
                CAPTURE(q.y);
                CAPTURE(q.z);
                REQUIRE(range.x <= v);
                REQUIRE(v <= range.y);
                nonzero += v != 0.0f ? 1 : 0;
            }
        }
        CHECK(nonzero > 1000);
    }
    // The stack's margins: the BCC schemes that interpolate between the planes of a stack read
    // along its axis only the two planes around q; the others reach alike on every axis.
    for (Scheme scheme : allSchemes()) {
        CAPTURE(interpName(scheme));
        const MacrocellMargins any = macrocellMargins(scheme);
        CHECK(any.below == glm::ivec3(any.below.x));
        CHECK(any.above == glm::ivec3(any.above.x));
        const bool stack =
            scheme == Scheme::BCCSheared || scheme == Scheme::BCCBilinear || scheme == Scheme::BCCBilinearMid;
        for (int axis = 0; axis < 3; ++axis) {
            const MacrocellMargins m = macrocellMargins(scheme, axis);
            MacrocellMargins expect = any;
            if (stack)
                expect.below[axis] = expect.above[axis] = 0;
            CHECK(m == expect);
        }
    }
    CHECK(macrocellMargins(Scheme::BCCSheared, 1).below == glm::ivec3(2, 0, 2));
}

TEST_CASE("macrocells: what a frame may skip follows its transfer function and mode")
{
    const Volume vol = ballVolume(Grid::CC, 24);
    const MacrocellGrid g = buildMacrocells(vol);
    RenderSettings rs;
    rs.width = rs.height = 8;
    auto f = prepareFrame(vol, airTransparent(), rs, Scheme::CCTrilinear, &g);
    REQUIRE(f.ok());
    REQUIRE(f->cells.size() == g.count());
    const std::vector<float> occ = macrocellOccupancy(g, *f, Scheme::CCTrilinear);
    std::size_t empty = 0;
    for (std::size_t i = 0; i < g.count(); ++i) {
        // Air (range below the opaque part, 0.05) is skippable; a cell reaching into the ball is not.
        if (g.hi[i] < 0.04f)
            CHECK(occ[i] == 0.0f);
        if (g.hi[i] > 0.06f)
            CHECK(occ[i] == 1.0f);
        empty += occ[i] == 0.0f ? 1 : 0;
        // The frame's table is the distance map: negative exactly where the cell is skipped.
        CHECK((f->cells[i] < 0.0f) == (occ[i] == 0.0f));
    }
    CHECK(empty > g.count() / 2);
    CHECK(f->cells == macrocellDistances(occ, g.cells));
    CHECK(detail::paramsOf(*f).macro == glm::ivec4(g.cells, g.cellSize));
    // The rays' box: the ball's cells (r < 0.55), inside the volume's box where the outer cells
    // hold only air (on 24^3 the wide margins reach into the ball from the outer cells).
    const Volume fine = ballVolume(Grid::CC, 40);
    const MacrocellGrid fineCells = buildMacrocells(fine, Scheme::CCTrilinear);
    auto clipped = prepareFrame(fine, airTransparent(), rs, Scheme::CCTrilinear, &fineCells);
    REQUIRE(clipped.ok());
    for (int a = 0; a < 3; ++a) {
        CHECK(detail::paramsOf(*clipped).clipMin[a] > detail::paramsOf(*clipped).boxMin[a]);
        CHECK(detail::paramsOf(*clipped).clipMax[a] < detail::paramsOf(*clipped).boxMax[a]);
        CHECK(detail::paramsOf(*clipped).clipMin[a] < -0.55f);
        CHECK(detail::paramsOf(*clipped).clipMax[a] > 0.55f);
    }

    // No zero-opacity range: nothing to skip, and the frame runs without skipping.
    TransferFunction opaque;
    opaque.points = {{0.0, {1, 1, 1, 0.01}}, {1.0, {1, 1, 1, 0.5}}};
    auto all = prepareFrame(vol, opaque, rs, Scheme::CCTrilinear, &g);
    REQUIRE(all.ok());
    CHECK(!all->skipping());
    CHECK(all->cells.empty());

    // iso: cells whose range holds the isovalue.
    rs.mode = RenderMode::ISO;
    rs.isoValue = 0.4;
    auto iso = prepareFrame(vol, airTransparent(), rs, Scheme::CCTrilinear, &g);
    REQUIRE(iso.ok());
    for (std::size_t i = 0; i < g.count(); ++i)
        CHECK((iso->cells[i] > 0.0f) == (g.lo[i] <= 0.4f && 0.4f <= g.hi[i]));
    // mip: each cell's maximum.
    rs.mode = RenderMode::MIP;
    auto mip = prepareFrame(vol, airTransparent(), rs, Scheme::CCTrilinear, &g);
    REQUIRE(mip.ok());
    CHECK(mip->cells == g.hi);

    // A NaN or an infinity makes its cells hold anything: interpolation next to it is NaN, which
    // classifies as the table's first entry.
    for (float bad : {std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                      std::numeric_limits<float>::quiet_NaN()}) {
        Volume odd = vol;
        const std::size_t at = odd.lattice.linearIndex({3, 4, 5}); // in the air
        odd.floats()[at] = bad;
        const MacrocellGrid og = buildMacrocells(odd);
        const std::size_t c = cellIndex(og, glm::vec3(3.0f, 4.0f, 5.0f));
        CHECK(og.lo[c] == -std::numeric_limits<float>::infinity());
        CHECK(og.hi[c] == std::numeric_limits<float>::infinity());
        auto of = prepareFrame(odd, airTransparent(), RenderSettings{}, Scheme::CCTrilinear, &og);
        REQUIRE(of.ok());
        CHECK(of->cells[c] > 0.0f);
    }

    // A grid built for another volume is refused, and one with narrower margins than the scheme
    // reads; the grid's own margins serve every scheme.
    const Volume other = ballVolume(Grid::CC, 16);
    rs.mode = RenderMode::DVR;
    auto wrong = prepareFrame(other, airTransparent(), rs, Scheme::CCTrilinear, &g);
    CHECK_FALSE(wrong.ok());
    const MacrocellGrid narrow = buildMacrocells(vol, Scheme::CCTrilinear);
    auto tooNarrow = prepareFrame(vol, airTransparent(), rs, Scheme::CCCatmullRom, &narrow);
    REQUIRE_FALSE(tooNarrow.ok());
    CHECK(tooNarrow.error().find("margins") != std::string::npos);
    CHECK(prepareFrame(vol, airTransparent(), rs, Scheme::CCTrilinear, &narrow).ok());
    CHECK(prepareFrame(vol, airTransparent(), rs, Scheme::CCCatmullRom, &g).ok());
    // BCC sheared: a grid for the frame's stack axis serves it, one for another axis does not;
    // without a grid, the frame builds the one for its axis (the same cells skipped).
    {
        const Volume bvol = ballVolume(Grid::BCC, 16);
        RenderSettings bs;
        bs.width = bs.height = 8;
        bs.camera.eye = {0.3, -3.5, 0.2}; // along y: stack axis 1
        auto own = prepareFrame(bvol, airTransparent(), bs, Scheme::BCCSheared);
        REQUIRE_MESSAGE(own.ok(), own.error());
        REQUIRE(own->shear.axis == 1);
        REQUIRE(own->skipping());
        const MacrocellGrid forAxis = buildMacrocells(bvol, Scheme::BCCSheared, 1);
        const MacrocellGrid forOther = buildMacrocells(bvol, Scheme::BCCSheared, 2);
        auto given = prepareFrame(bvol, airTransparent(), bs, Scheme::BCCSheared, &forAxis);
        REQUIRE(given.ok());
        CHECK(given->cells == own->cells);
        auto otherAxis = prepareFrame(bvol, airTransparent(), bs, Scheme::BCCSheared, &forOther);
        REQUIRE_FALSE(otherAxis.ok());
        CHECK(otherAxis.error().find("stack axis") != std::string::npos);
        const MacrocellGrid anyView = buildMacrocells(bvol, Scheme::BCCSheared);
        auto wider = prepareFrame(bvol, airTransparent(), bs, Scheme::BCCSheared, &anyView);
        REQUIRE(wider.ok());
        const auto skippable = [](const Frame& fr) {
            return std::count_if(fr.cells.begin(), fr.cells.end(), [](float v) { return v < 0.0f; });
        };
        CHECK(skippable(*own) > skippable(*wider)); // the stack's margins skip more
    }

    // Nothing visible: every cell skipped, and no ray marches.
    TransferFunction clear;
    clear.points = {{0.0, {0, 0, 0, 0}}, {2.0, {0, 0, 0, 0}}};
    auto none = prepareFrame(vol, clear, rs, Scheme::CCTrilinear, &g);
    REQUIRE_MESSAGE(none.ok(), none.error());
    REQUIRE(none->skipping());
    CHECK(detail::paramsOf(*none).clipMin.w == 1.0f);
    CHECK(detail::paramsOf(*clipped).clipMin.w == 0.0f);
    CHECK(std::all_of(none->cells.begin(), none->cells.end(), [](float v) { return v < 0.0f; }));
    const RenderOutput dark = renderCpu(vol, *none);
    CHECK(dark.totalSamples() == 0);
    if (VulkanSession* vk = test::vulkan()) {
        auto gpu = renderVulkan(*vk, vol, *none);
        REQUIRE_MESSAGE(gpu.ok(), gpu.error());
        test::checkValidationClean();
        const test::ImageDiff d = test::compareImages(gpu->output, dark);
        CHECK(d.maxFloat == 0.0f);
        CHECK(d.samplesEqual);
    }
    rs.skipEmpty = false;
    auto noneOff = prepareFrame(vol, clear, rs, Scheme::CCTrilinear, &g);
    REQUIRE(noneOff.ok());
    CHECK(test::compareImages(dark, renderCpu(vol, *noneOff)).maxFloat == 0.0f);
}

TEST_CASE("macrocells: the distance map is the exact Chebyshev distance, both ways")
{
    std::mt19937 rng(5);
    // The last shape is longer than the cap (kMacrocellDistanceCap) along x.
    const glm::ivec3 shapes[] = {{1, 1, 1}, {7, 1, 1}, {1, 9, 4}, {6, 5, 7}, {13, 8, 11}, {300, 2, 1}};
    for (glm::ivec3 n : shapes)
        for (double density : {0.0, 0.002, 0.02, 0.3, 0.9, 1.0}) {
            CAPTURE(n.x);
            CAPTURE(n.y);
            CAPTURE(n.z);
            CAPTURE(density);
            std::bernoulli_distribution occupied(density);
            std::vector<float> occ(std::size_t(n.x) * std::size_t(n.y) * std::size_t(n.z));
            for (float& v : occ)
                v = occupied(rng) ? 1.0f : 0.0f;
            const std::vector<float> d = macrocellDistances(occ, n);
            REQUIRE(d.size() == occ.size());
            const int far = std::min(std::max({n.x, n.y, n.z}), kMacrocellDistanceCap);
            auto idx = [&](int x, int y, int z) {
                return (std::size_t(z) * std::size_t(n.y) + std::size_t(y)) * std::size_t(n.x) + std::size_t(x);
            };
            for (int z = 0; z < n.z; ++z)
                for (int y = 0; y < n.y; ++y)
                    for (int x = 0; x < n.x; ++x) {
                        const bool self = occ[idx(x, y, z)] > 0.5f;
                        int best = far; // to the nearest cell of the other kind
                        for (int c = 0; c < n.z; ++c)
                            for (int b = 0; b < n.y; ++b)
                                for (int a = 0; a < n.x; ++a)
                                    if ((occ[idx(a, b, c)] > 0.5f) != self)
                                        best = std::min(best, std::max({std::abs(a - x), std::abs(b - y), std::abs(c - z)}));
                        REQUIRE(d[idx(x, y, z)] == (self ? float(best) : -float(best)));
                    }
        }
    CHECK(macrocellDistances({1.0f, 0.0f}, {3, 1, 1}).empty()); // the wrong size
}

TEST_CASE("macrocells: the bounds of the occupied cells")
{
    MacrocellGrid g;
    g.cells = {5, 4, 3};
    g.cellSize = 4;
    std::vector<float> occ(60, 0.0f);
    CHECK(macrocellBounds(occ, g).empty);
    occ[(1 * 4 + 2) * 5 + 1] = 1.0f; // cell (1, 2, 1)
    occ[(1 * 4 + 1) * 5 + 3] = 1.0f; // cell (3, 1, 1)
    MacrocellBounds b = macrocellBounds(occ, g);
    REQUIRE_FALSE(b.empty);
    CHECK(b.lo == glm::vec3(4.0f, 4.0f, 4.0f));
    CHECK(b.hi == glm::vec3(16.0f, 12.0f, 8.0f));
    occ[0] = 1.0f; // the corner cell: the box extends to -infinity on every axis
    b = macrocellBounds(occ, g);
    CHECK(std::isinf(b.lo.x));
    CHECK(b.lo.x < 0.0f);
    CHECK(std::isinf(b.lo.z));
    CHECK(b.hi.x == 16.0f);
    occ[59] = 1.0f; // and the opposite one: to +infinity
    b = macrocellBounds(occ, g);
    CHECK(std::isinf(b.hi.y));
    CHECK(b.hi.y > 0.0f);
}
