// Sort-last data-parallel rendering without communication (<bccray/distributed.hpp>; the
// derivations: docs/distributed.md).
#include "frame_access.hpp"
#include "distributed.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <string>

#include "cpu_raycaster.hpp"
#include "macrocells.hpp"

namespace bccray {

namespace {

constexpr int kMaxBlocks = 4096;

// Support radius of the schemes, in lattice units, generously: the CC cubics reach 2 voxels, the
// BCC box splines 4 half cube sides (|x_i| + |x_j| < 4), the other BCC schemes at most 2.
double supportRadius(Scheme s) { return schemeGrid(s) == Grid::CC ? 2.0 : 4.0; }

// The prefilter's margin (lattice units): CC B-spline coefficients differ from the whole volume's
// by |z|^m, z = sqrt3 - 2, at m samples from a block's border (16: 1.4e-9); box-spline-qi reads
// the 8 nearest neighbours (exact with one); the box-spline interpolation's iterations spread
// further (docs/distributed.md measures it).
double prefilterMargin(Scheme s)
{
    switch (s) {
    case Scheme::CCBSpline: return 16.0;
    case Scheme::BCCBoxSplineQI: return 1.0;
    case Scheme::BCCBoxSpline: return 24.0;
    default: return 0.0;
    }
}

// The largest distance, in lattice units per axis, between consecutive samples of any ray of
// the image: the opening sample of a block lies this far before its first.
Result<glm::dvec3> largestStep(const Lattice& lattice, Scheme scheme, const RenderSettings& s)
{
    const glm::dvec3 scale = lattice.latticeScale();
    const glm::dvec3 eq = lattice.ccEquivalentSpacing();
    const double eqMin = s.unitLength > 0.0 ? s.unitLength : std::min({eq.x, eq.y, eq.z});
    if (!planeLocked(scheme)) {
        if (!(std::isfinite(s.step) && s.step > 0.0))
            return fail("step must be a positive number");
        return glm::dvec3(s.step * eqMin) * scale;
    }
    // Plane-locked: consecutive samples lie h / |dq_A| apart along the ray; over the image the
    // ratios |d_b| / |d_A| are largest at a corner (each is linear-fractional in the image plane).
    const Camera& cam = s.camera;
    const glm::dvec3 f = glm::normalize(cam.center - cam.eye);
    const glm::dvec3 r = glm::normalize(glm::cross(f, cam.up));
    const glm::dvec3 u = glm::cross(r, f);
    const double hh = std::tan(0.5 * cam.fovDeg * std::numbers::pi / 180.0);
    const double hw = hh * double(s.width) / double(s.height);
    const int axis = shearFrameWithOverrides(f, s).axis;
    const double h = scheme == Scheme::CCBilinearMid || scheme == Scheme::BCCBilinearMid ? 0.5 : 1.0;
    glm::dvec3 worst(0.0);
    for (double sx : {-1.0, 1.0})
        for (double sy : {-1.0, 1.0}) {
            const glm::dvec3 d = f + sx * hw * r + sy * hh * u;
            const double dA = std::abs(d[axis]) * scale[axis];
            if (!(dA > 1e-3 * glm::length(d) * scale[axis]))
                return fail("a ray of this view runs (nearly) parallel to the planes of stack axis " +
                            std::string(1, "xyz"[axis]) + ": too far apart for a block's ghost samples");
            for (int a = 0; a < 3; ++a)
                worst[a] = std::max(worst[a], h * std::abs(d[a]) * scale[a] / dA);
        }
    return worst;
}

// World position of the split plane before index i along axis a (midway between the samples,
// or for BCC the columns or plane pairs, on either side).
double splitPlane(const Lattice& l, int a, int i)
{
    if (l.grid == Grid::CC)
        return l.origin[a] + l.spacing[a] * (double(i) - 0.5);
    if (a < 2) // column i holds half units 2i and 2i + 1
        return l.origin[a] + l.spacing[a] * (double(i) - 0.25);
    return l.origin[a] + 0.5 * l.spacing[a] * (double(i) - 0.5); // plane i at half unit i (i even)
}

// World extent of the indices [lo, hi) along axis a.
double extent(const Lattice& l, int a, int lo, int hi)
{
    const double per = l.grid == Grid::BCC && a == 2 ? 0.5 * l.spacing[a] : l.spacing[a];
    return per * double(hi - lo);
}

struct Builder
{
    const Lattice& lattice;
    glm::ivec3 ghost;
    Decomposition& d;

    Result<int> build(glm::ivec3 lo, glm::ivec3 hi, glm::dvec3 ownedMin, glm::dvec3 ownedMax, int count)
    {
        const int node = int(d.nodes.size());
        d.nodes.push_back(KdNode{});
        if (count == 1) {
            Block b;
            b.lo = lo;
            b.hi = hi;
            b.ownedMin = ownedMin;
            b.ownedMax = ownedMax;
            for (int a = 0; a < 3; ++a) {
                b.storedLo[a] = std::max(0, lo[a] - ghost[a]);
                b.storedHi[a] = std::min(lattice.dims[a], hi[a] + ghost[a]);
            }
            if (lattice.grid == Grid::BCC)
                b.storedLo.z &= ~1; // a primary plane first, as in the whole lattice
            d.nodes[std::size_t(node)].block = int(d.blocks.size());
            d.blocks.push_back(b);
            return node;
        }
        // The longest axis that can be split (BCC z in plane pairs).
        int order[3] = {0, 1, 2};
        std::sort(order, order + 3, [&](int a, int b) {
            const double ea = extent(lattice, a, lo[a], hi[a]), eb = extent(lattice, b, lo[b], hi[b]);
            return ea != eb ? ea > eb : a < b;
        });
        const int lowCount = count / 2;
        for (int a : order) {
            const int unit = lattice.grid == Grid::BCC && a == 2 ? 2 : 1;
            const int n = hi[a] - lo[a];
            if (n < 2 * unit)
                continue;
            int cut = int(std::lround(double(n) * double(lowCount) / double(count) / unit)) * unit;
            cut = std::clamp(cut, unit, ((n - 1) / unit) * unit);
            if (cut <= 0 || cut >= n)
                continue;
            const int at = lo[a] + cut;
            const double plane = splitPlane(lattice, a, at);
            glm::ivec3 hiLow = hi, loHigh = lo;
            hiLow[a] = at;
            loHigh[a] = at;
            glm::dvec3 maxLow = ownedMax, minHigh = ownedMin;
            maxLow[a] = plane;
            minHigh[a] = plane;
            auto low = build(lo, hiLow, ownedMin, maxLow, lowCount);
            if (!low)
                return low;
            auto high = build(loHigh, hi, minHigh, ownedMax, count - lowCount);
            if (!high)
                return high;
            KdNode& k = d.nodes[std::size_t(node)];
            k.axis = a;
            k.plane = plane;
            k.low = *low;
            k.high = *high;
            return node;
        }
        return fail("the " + std::to_string(lattice.dims.x) + "x" + std::to_string(lattice.dims.y) + "x" +
                    std::to_string(lattice.dims.z) +
                    " lattice is too small for this many blocks (each owns at least one sample per axis)");
    }
};

void order(const Decomposition& d, int node, glm::dvec3 eye, std::vector<int>& out)
{
    const KdNode& k = d.nodes[std::size_t(node)];
    if (k.axis < 0) {
        out.push_back(k.block);
        return;
    }
    // The side holding the eye first; an eye on the plane sees each ray on one side only.
    const bool lowFirst = eye[k.axis] < k.plane;
    order(d, lowFirst ? k.low : k.high, eye, out);
    order(d, lowFirst ? k.high : k.low, eye, out);
}

glm::vec4 v4(glm::dvec3 v, float w) { return glm::vec4(glm::vec3(v), w); }

} // namespace

Result<glm::ivec3> ghostSamples(const Lattice& lattice, Scheme scheme, const RenderSettings& s)
{
    if (schemeGrid(scheme) != lattice.grid)
        return fail("scheme '" + std::string(interpName(scheme)) + "' needs a " +
                    std::string(gridName(schemeGrid(scheme))) + " lattice");
    auto step = largestStep(lattice, scheme, s);
    if (!step)
        return step.failure();
    glm::ivec3 g;
    for (int a = 0; a < 3; ++a) {
        // Support, the normals' central differences (one unit), the lattice gradients' (one
        // more), the opening sample a step back, one for rounding; the prefilter's margin.
        const double units = supportRadius(scheme) + 2.0 + std::ceil((*step)[a]) + 1.0 + prefilterMargin(scheme);
        if (!(units < 1e6))
            return fail("the step is too long for distributed rendering");
        // BCC columns hold two half units of x and y; planes one of z.
        g[a] = lattice.grid == Grid::BCC && a < 2 ? int(std::ceil(units / 2.0)) + 1 : int(std::ceil(units)) + 1;
    }
    return g;
}

Result<Decomposition> decompose(const Lattice& lattice, glm::dvec3 boxMin, glm::dvec3 boxMax, int blocks,
                                glm::ivec3 ghost)
{
    if (blocks < 1 || blocks > kMaxBlocks)
        return fail("block count " + std::to_string(blocks) + " is outside 1.." + std::to_string(kMaxBlocks));
    if (lattice.dims.x < 1 || lattice.dims.y < 1 || lattice.dims.z < 1)
        return fail("the lattice is empty");
    if (ghost.x < 0 || ghost.y < 0 || ghost.z < 0)
        return fail("negative ghost width");
    Decomposition d;
    d.lattice = lattice;
    d.boxMin = boxMin;
    d.boxMax = boxMax;
    d.ghost = ghost;
    Builder b{lattice, ghost, d};
    auto root = b.build(glm::ivec3(0), lattice.dims, glm::dvec3(-kUnbounded), glm::dvec3(kUnbounded), blocks);
    if (!root)
        return root.failure();
    return d;
}

std::vector<int> visibilityOrder(const Decomposition& d, glm::dvec3 eye)
{
    std::vector<int> out;
    if (!d.nodes.empty())
        order(d, 0, eye, out);
    return out;
}

Lattice blockLattice(const Decomposition& d, int b)
{
    const Block& k = d.blocks.at(std::size_t(b));
    Lattice l = d.lattice;
    l.dims = k.storedHi - k.storedLo;
    l.origin = d.lattice.position(k.storedLo);
    return l;
}

Result<Volume> extractBlock(const Volume& whole, const Decomposition& d, int b)
{
    if (b < 0 || std::size_t(b) >= d.blocks.size())
        return fail("no block " + std::to_string(b));
    if (whole.lattice.dims != d.lattice.dims || whole.lattice.grid != d.lattice.grid ||
        whole.sampleCount() != whole.lattice.sampleCount())
        return fail("the volume is not the decomposition's lattice");
    const Block& k = d.blocks[std::size_t(b)];
    Volume v;
    v.lattice = blockLattice(d, b);
    v.boxMin = whole.boxMin;
    v.boxMax = whole.boxMax;
    v.allocate(whole.type());
    const std::size_t bytes = voxelBytes(whole.type());
    const std::size_t row = std::size_t(v.lattice.dims.x) * bytes;
    const auto* src = static_cast<const unsigned char*>(whole.bytes());
    auto* dst = static_cast<unsigned char*>(const_cast<void*>(v.bytes()));
    for (int z = 0; z < v.lattice.dims.z; ++z)
        for (int y = 0; y < v.lattice.dims.y; ++y) {
            const glm::ivec3 at = k.storedLo + glm::ivec3(0, y, z);
            std::memcpy(dst + v.lattice.linearIndex(glm::ivec3(0, y, z)) * bytes,
                        src + whole.lattice.linearIndex(at) * bytes, row);
        }
    v.minValue = whole.minValue;
    v.maxValue = whole.maxValue;
    return v;
}

Result<Frame> prepareBlockFrame(const Volume& block, const Decomposition& d, int b, const TransferFunction& tf,
                                const RenderSettings& s, Scheme scheme, const MacrocellGrid* cells)
{
    if (b < 0 || std::size_t(b) >= d.blocks.size())
        return fail("no block " + std::to_string(b));
    const Lattice want = blockLattice(d, b);
    if (block.lattice.grid != want.grid || block.lattice.dims != want.dims || block.lattice.origin != want.origin ||
        block.lattice.spacing != want.spacing)
        return fail("the volume is not block " + std::to_string(b) + "'s (blockLattice)");
    if (block.boxMin != d.boxMin || block.boxMax != d.boxMax)
        return fail("block " + std::to_string(b) + "'s volume does not have the whole volume's rendered box");
    RenderSettings bs = s;
    bs.background = glm::dvec3(0.0); // compositeSegments adds it
    auto frame = prepareFrame(block, tf, bs, scheme, cells);
    if (!frame)
        return frame.failure();
    const Block& k = d.blocks[std::size_t(b)];
    sh::RenderParams& P = detail::paramsOf(*frame);
    P.latticeOrigin = v4(d.lattice.origin, 0.0f);
    P.lattice = glm::ivec4(d.lattice.dims, P.lattice.w);
    P.storage = glm::ivec4(block.lattice.dims, 0);
    P.storageOrigin = glm::ivec4(k.storedLo, 0);
    const glm::ivec3 shift = d.lattice.grid == Grid::BCC ? k.storedLo * glm::ivec3(2, 2, 1) : k.storedLo;
    P.cellShift = glm::vec4(glm::vec3(shift), P.cellShift.w);
    P.ownedMin = v4(k.ownedMin, 1.0f);
    P.ownedMax = v4(k.ownedMax, 0.0f);
    return frame;
}

namespace {

// A segment pixel that adds nothing: no sample of its block met the ray (or none with opacity).
// Skipping it is exact: rgb + (1 - A)·0 and A + (1 - A)·0 are rgb and A, and 0 never reaches a
// stop opacity (above 0 wherever A < ert).
bool empty(glm::vec4 s)
{
    return s.w == 0.0f && s.x == 0.0f && s.y == 0.0f && s.z == 0.0f;
}

} // namespace

Result<void> compositeSegments(const Frame& frame, glm::dvec3 background,
                               std::span<const std::span<const glm::vec4>> frontToBack, std::span<glm::vec4> out)
{
    if (frontToBack.empty())
        return fail("no segments to composite");
    for (const auto& seg : frontToBack)
        if (seg.size() != out.size())
            return fail("segments and output of different sizes");
    const int mode = detail::paramsOf(frame).features.x;
    const float ert = detail::paramsOf(frame).boxMax.w;
    const glm::vec3 bg(background);
    if (mode == BCC_MODE_MIP) {
        // The largest maximum per pixel (a segment with samples has w > 0), classified in one
        // batch; pixels no block's samples met stay transparent.
        std::vector<float> vMax(out.size(), -3.0e38f);
        std::vector<unsigned char> any(out.size(), 0);
        for (const auto& seg : frontToBack)
            for (std::size_t i = 0; i < out.size(); ++i)
                if (seg[i].w > 0.0f) {
                    any[i] = 1;
                    if (seg[i].x > vMax[i])
                        vMax[i] = seg[i].x;
                }
        classifyCpu(frame, vMax, out);
        for (std::size_t i = 0; i < out.size(); ++i) {
            glm::vec3 rgb(0.0f);
            float alpha = 0.0f;
            if (any[i] != 0) {
                rgb = glm::vec3(out[i]) * out[i].w;
                alpha = out[i].w;
            }
            out[i] = glm::vec4(rgb + (1.0f - alpha) * bg, alpha);
        }
        return {};
    }
    for (std::size_t i = 0; i < out.size(); ++i) {
        glm::vec3 rgb(0.0f);
        float alpha = 0.0f;
        if (mode == BCC_MODE_ISO) {
            for (const auto& seg : frontToBack)
                if (seg[i].w > 0.0f) {
                    rgb = glm::vec3(seg[i]);
                    alpha = seg[i].w;
                    break;
                }
        } else {
            for (const auto& seg : frontToBack) {
                const glm::vec4 s = seg[i];
                if (empty(s))
                    continue;
                if (alpha >= ert)
                    break;
                const float stop = segmentStopOpacity(alpha, ert);
                const float through = 1.0f - alpha;
                rgb = rgb + through * glm::vec3(s);
                alpha = alpha + through * s.w;
                if (s.w >= stop)
                    break; // the single render stops inside this segment
            }
        }
        const glm::vec3 c = rgb + (1.0f - alpha) * bg;
        out[i] = glm::vec4(c, alpha);
    }
    return {};
}

std::pair<int, int> blocksOfRank(int blocks, int ranks, int rank)
{
    if (blocks <= 0 || ranks <= 0 || rank < 0 || rank >= ranks)
        return {0, 0};
    const auto at = [&](int r) { return int(std::int64_t(blocks) * r / ranks); };
    return {at(rank), at(rank + 1)};
}

float segmentStopOpacity(float front, float ert)
{
    if (!(ert < 1.0f))
        return 2.0f; // no early termination: nothing stops a segment
    if (front >= ert)
        return 0.0f;
    return float((double(ert) - double(front)) / (1.0 - double(front)));
}

Result<bool> restartOpacities(const Frame& frame, std::span<const std::span<const glm::vec4>> frontToBack,
                              std::span<const std::span<float>> opacities)
{
    if (frontToBack.empty() || opacities.size() != frontToBack.size())
        return fail("one opacity span per segment is needed");
    const std::size_t n = frontToBack[0].size();
    for (std::size_t j = 0; j < frontToBack.size(); ++j)
        if (frontToBack[j].size() != n || opacities[j].size() != n)
            return fail("segments and opacities of different sizes");
    for (const auto& o : opacities)
        std::fill(o.begin(), o.end(), -1.0f);
    const float ert = detail::paramsOf(frame).boxMax.w;
    if (frame.mode() != RenderMode::DVR || !(ert < 1.0f))
        return false;
    bool any = false;
    for (std::size_t i = 0; i < n; ++i) {
        float alpha = 0.0f;
        for (std::size_t j = 0; j < frontToBack.size(); ++j) {
            if (empty(frontToBack[j][i]))
                continue;
            if (alpha >= ert)
                break;
            const float w = frontToBack[j][i].w;
            const float stop = segmentStopOpacity(alpha, ert);
            if (w >= stop) {
                // Where nothing lies in front (alpha 0), the segment stopped at ert itself.
                if (alpha > 0.0f) {
                    opacities[j][i] = stop;
                    any = true;
                }
                break;
            }
            alpha = alpha + (1.0f - alpha) * w;
        }
    }
    return any;
}

Result<Frame> restartFrame(const Frame& blockFrame, std::span<const float> opacities)
{
    const sh::RenderParams& P = detail::paramsOf(blockFrame);
    const std::size_t pixels = std::size_t(blockFrame.width()) * std::size_t(blockFrame.height());
    if (!(P.ownedMin.w > 0.0f))
        return fail("a restart pass needs a block's frame (prepareBlockFrame)");
    if (P.ownedMax.w > 0.0f)
        return fail("the frame is a restart pass already");
    if (blockFrame.mode() != RenderMode::DVR)
        return fail("only dvr restarts its segments");
    if (opacities.size() != pixels)
        return fail("restart opacities for " + std::to_string(opacities.size()) + " pixels, the frame has " +
                    std::to_string(pixels));
    for (float o : opacities)
        if (!(o < 0.0f || (o > 0.0f && o <= 1.0f)))
            return fail("a restart opacity is not in (0, 1] or negative");
    Frame f = blockFrame;
    detail::paramsOf(f).ownedMax.w = 1.0f;
    f.cells.insert(f.cells.end(), opacities.begin(), opacities.end());
    return f;
}

Result<void> mergeRestart(std::span<glm::vec4> segment, std::span<const glm::vec4> restarted,
                          std::span<const float> opacities)
{
    if (restarted.size() != segment.size() || opacities.size() != segment.size())
        return fail("segment, restarted segment and opacities of different sizes");
    for (std::size_t i = 0; i < segment.size(); ++i)
        if (opacities[i] >= 0.0f)
            segment[i] = restarted[i];
    return {};
}

} // namespace bccray
