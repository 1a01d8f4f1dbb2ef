// test_stress.cpp - adversarial numerics (issue 7, item 1): every scheme on both backends at the
// points where float rounding bites - exactly on lattice points, cell faces and edges, tetrahedron
// faces, octant boundaries and shear-cell faces, and one float ulp beside each in every direction -
// and full renders along exactly axis-aligned and diagonal rays, grazing the box, from inside it and
// from 10^6 bounding radii, with extreme steps, tiny and constant volumes and degenerate transfer
// functions. Claims checked everywhere: no NaN or Inf, Vulkan == CPU bit for bit (the conformance
// claim, test_conformance.cpp), continuity within a derived Lipschitz bound, exactness at lattice
// points, and a bounded sample count per ray.
//
// Size: the default run is quick (part of every ctest run, label `stress`); BCCRAY_STRESS_LONG=1 in
// the environment, or `--long` on the command line, runs every combination and more than 10^6
// cases. A "case" is one probe point evaluated on both backends and checked, or one rendered ray
// (pixel) compared; each test case prints its counts.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "image.hpp"
#include "support.hpp"

using namespace bccray;

namespace {

// ---------------------------------------------------------------------------------------------
// Run size.

bool longMode()
{
    static const bool on = [] {
        if (const char* e = std::getenv("BCCRAY_STRESS_LONG"); e && std::string(e) == "1")
            return true;
        // doctest ignores options it does not know, so `--long` reaches here through the command line.
        std::ifstream f("/proc/self/cmdline", std::ios::binary);
        const std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
        for (std::size_t pos = 0; pos < s.size();) {
            const std::size_t end = std::min(s.find('\0', pos), s.size());
            if (s.compare(pos, end - pos, "--long") == 0)
                return true;
            pos = end + 1;
        }
        return false;
    }();
    return on;
}

// Default or long size.
int sized(int quick, int full)
{
    return longMode() ? full : quick;
}

struct Rng
{
    std::uint64_t s;
    std::uint64_t next()
    {
        std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    double uniform() { return double(next() >> 11) * 0x1p-53; }
    int below(int n) { return int(next() % std::uint64_t(n)); }
    int sign() { return (next() & 1) ? 1 : -1; }
};

bool finite4(const glm::vec4& v)
{
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.w);
}

std::string str(glm::dvec3 v)
{
    char b[160];
    std::snprintf(b, sizeof b, "(%.9g, %.9g, %.9g)", v.x, v.y, v.z);
    return b;
}

std::string schemeTag(Scheme s)
{
    return std::string(gridName(schemeGrid(s))) + "-" + std::string(interpName(s));
}

bool interpolatingOnly(Scheme s)
{
    return s == Scheme::CCNearest || s == Scheme::BCCNearest;
}

// ---------------------------------------------------------------------------------------------
// Volumes.

// Random samples in [lo, hi] on a lattice with isotropic spacing; the rendered box is the lattice's.
Volume makeVolume(Grid g, glm::ivec3 dims, glm::dvec3 origin, double spacing, std::uint64_t seed, double lo = 0.0,
                  double hi = 1.0)
{
    Volume v;
    v.lattice.grid = g;
    v.lattice.dims = dims;
    v.lattice.origin = origin;
    v.lattice.spacing = glm::dvec3(spacing);
    v.allocate(VoxelType::Float32);
    Rng r{seed};
    for (float& x : v.floats())
        x = float(lo + (hi - lo) * r.uniform());
    v.boxMin = v.lattice.boundsMin();
    v.boxMax = v.lattice.boundsMax();
    v.updateRange();
    return v;
}

// The largest stored coordinate per axis in lattice units (CC voxels, BCC half cube sides).
glm::dvec3 latticeExtent(const Lattice& l)
{
    if (l.grid == Grid::CC)
        return glm::dvec3(l.dims - 1);
    const int odd = l.dims.z > 1 ? 1 : 0;
    return glm::dvec3(2 * (l.dims.x - 1) + odd, 2 * (l.dims.y - 1) + odd, l.dims.z - 1);
}

// The sample a scheme reads at lattice point h, the border extension included (lattice.h: every
// index clamped to the stored range).
float sampleAt(const Volume& vol, glm::ivec3 h)
{
    const glm::ivec3 d = vol.lattice.dims;
    glm::ivec3 i = vol.lattice.grid == Grid::CC ? h : glm::ivec3(h.x >> 1, h.y >> 1, h.z);
    i = glm::clamp(i, glm::ivec3(0), d - 1);
    return vol.floats()[vol.lattice.linearIndex(i)];
}

bool isLatticePoint(Grid g, glm::dvec3 q)
{
    if (q != glm::floor(q))
        return false;
    if (g == Grid::CC)
        return true;
    const glm::ivec3 h(q);
    return ((h.x ^ h.y) & 1) == 0 && ((h.x ^ h.z) & 1) == 0;
}

// ---------------------------------------------------------------------------------------------
// Probe points.

// The features a boundary point sits on (lattice units q; BCC: the lattice is x = y = z mod 2):
enum class Feature
{
    LatticePoint, // a stored sample's own position (and, rarely, a lattice point of the border extension)
    IntegerPoint, // all three coordinates integers: CC lattice points; BCC fitted-cube corners (edge midpoints)
    Edge,         // two integer coordinates: cell edges (CC, fitted cube), in-plane cell edges of plane schemes
    Face,         // one integer coordinate: cell faces; on BCC odd = barycentric octant boundaries (q - S = 0),
                  // even = primary-cube faces (|q - S| = 1), every integer = a plane of the plane schemes
    HalfInteger,  // one to three coordinates k + 1/2: CC nearest's Voronoi faces
    TetFace,      // x +- y, x +- z or y +- z in 2Z: the Delaunay tetrahedra's faces (|r_i| = |r_j| about S)
    TetAxis,      // two of those at once: |r_x| = |r_y| = |r_z|, the tetrahedra's shared edges
    VoronoiHex,   // (q - p).(+-1,+-1,+-1) = 3/2 for a primary p: BCC nearest's hexagonal Voronoi faces
    ShearFace,    // sheared cells (frame-dependent): one or two of u, v, w integers
    Random,       // a control: nowhere in particular
    Count
};
constexpr const char* kFeatureNames[] = {"lattice-point", "integer-point", "edge", "face", "half-integer",
                                         "tet-face", "tet-axis", "voronoi-hex", "shear-face", "random"};
static_assert(std::size(kFeatureNames) == std::size_t(Feature::Count));

struct Region
{
    glm::dvec3 lo, hi; // where base points are drawn (lattice units)
    double gran;       // every coordinate is a multiple of it: exact in float, and so is its world position
};

double pow2Floor(double x)
{
    return std::exp2(std::floor(std::log2(x)));
}

// Base points are drawn in [-3, ext + 3] (beyond the border too: the extension must be as
// continuous as the interior), or for `farEnd` axes within 8 units of the far end. The
// granularity makes every lattice coordinate and every world coordinate o + q/s a float:
// a multiple of the float ulp at the largest world and lattice magnitude.
Region regionFor(const Volume& vol, glm::bvec3 farEnd = glm::bvec3(false))
{
    const Lattice& l = vol.lattice;
    const glm::dvec3 ext = latticeExtent(l), s = l.latticeScale();
    Region r;
    double worldMax = 0.0, latMax = 16.0;
    for (int a = 0; a < 3; ++a) {
        r.lo[a] = farEnd[a] ? ext[a] - 8.0 : -3.0;
        r.hi[a] = ext[a] + 3.0;
        latMax = std::max(latMax, 2.0 * (ext[a] + 8.0));
        worldMax = std::max({worldMax, std::abs(l.origin[a]) + latMax / s[a]});
    }
    // ulp(x) = 2^(floor(log2 x) - 23) for a float of magnitude x (below 2x).
    const double ulpWorld = pow2Floor(worldMax) * 0x1p-23, ulpLat = pow2Floor(latMax) * 0x1p-23;
    r.gran = std::max(ulpWorld * std::max({s.x, s.y, s.z}), ulpLat);
    return r;
}

// Rounds x to the nearest multiple of 2 plus `parity`.
double snap2(double x, int parity)
{
    return 2.0 * std::round((x - parity) * 0.5) + parity;
}

glm::dvec3 randomIn(Rng& rng, const Region& r)
{
    glm::dvec3 q;
    for (int a = 0; a < 3; ++a)
        q[a] = r.lo[a] + r.gran * std::floor(rng.uniform() * (r.hi[a] - r.lo[a]) / r.gran);
    return q;
}

// A base point on `f` (shear: the frame of the sheared scheme).
glm::dvec3 featurePoint(Rng& rng, Feature f, const Volume& vol, const Region& r, ShearFrame shear)
{
    const Grid g = vol.lattice.grid;
    glm::dvec3 q = randomIn(rng, r);
    switch (f) {
    case Feature::LatticePoint: {
        if (rng.below(16) == 0) { // a lattice point of the border extension
            const int p = g == Grid::BCC ? rng.below(2) : 0;
            for (int a = 0; a < 3; ++a)
                q[a] = g == Grid::BCC ? snap2(q[a], p) : std::round(q[a]);
            return q;
        }
        const std::size_t i = std::size_t(rng.next() % vol.lattice.sampleCount());
        const glm::ivec3 idx = vol.lattice.indexOf(i);
        if (g == Grid::CC)
            return glm::dvec3(idx);
        const int odd = idx.z & 1;
        return glm::dvec3(2 * idx.x + odd, 2 * idx.y + odd, idx.z);
    }
    case Feature::IntegerPoint:
        return glm::round(q);
    case Feature::Edge: {
        const int free = rng.below(3);
        for (int a = 0; a < 3; ++a)
            if (a != free)
                q[a] = std::round(q[a]);
        return q;
    }
    case Feature::Face: {
        const int a = rng.below(3);
        q[a] = std::round(q[a]);
        return q;
    }
    case Feature::HalfInteger: {
        const int mask = 1 + rng.below(7);
        for (int a = 0; a < 3; ++a)
            if (mask & (1 << a))
                q[a] = std::floor(q[a]) + 0.5;
        return q;
    }
    case Feature::TetFace: {
        const int i = rng.below(3), j = (i + 1 + rng.below(2)) % 3, sg = rng.sign();
        q[j] = sg * q[i] + snap2(q[j] - sg * q[i], 0);
        return q;
    }
    case Feature::TetAxis: {
        const int i = rng.below(3);
        for (int j = 0; j < 3; ++j)
            if (j != i) {
                const int sg = rng.sign();
                q[j] = sg * q[i] + snap2(q[j] - sg * q[i], 0);
            }
        return q;
    }
    case Feature::VoronoiHex: {
        glm::dvec3 p;
        for (int a = 0; a < 3; ++a)
            p[a] = snap2(q[a], 0);
        const glm::dvec3 d(rng.sign(), rng.sign(), rng.sign());
        glm::dvec3 o;
        for (int a = 0; a < 2; ++a)
            o[a] = r.gran * std::floor(rng.uniform() * 1.5 / r.gran);
        o.z = d.z * (1.5 - d.x * o.x - d.y * o.y);
        o.x *= d.x;
        o.y *= d.y;
        return p + o;
    }
    case Feature::ShearFace: {
        const int a = shear.axis, b = (a + 1) % 3, c = (a + 2) % 3;
        const int mask = 1 + rng.below(6); // one or two of w, u, v
        if (mask & 1)
            q[a] = std::round(q[a]);
        if (mask & 2)
            q[b] = shear.signB * q[a] + snap2(q[b] - shear.signB * q[a], 0);
        if (mask & 4)
            q[c] = shear.signC * q[a] + snap2(q[c] - shear.signC * q[a], 0);
        return q;
    }
    case Feature::Random:
    case Feature::Count:
        break;
    }
    return q;
}

std::vector<Feature> featuresOf(Scheme s)
{
    std::vector<Feature> f = {Feature::LatticePoint, Feature::IntegerPoint, Feature::Edge, Feature::Face,
                              Feature::HalfInteger, Feature::Random};
    if (schemeGrid(s) == Grid::BCC) {
        f.push_back(Feature::TetFace);
        f.push_back(Feature::TetAxis);
        f.push_back(Feature::VoronoiHex);
    }
    if (s == Scheme::BCCSheared)
        f.push_back(Feature::ShearFace);
    return f;
}

// The frames a scheme depends on: every stack axis and both signs for sheared, every stack axis for
// the plane schemes, one frame for the others.
std::vector<ShearFrame> framesOf(Scheme s)
{
    std::vector<ShearFrame> f;
    if (s == Scheme::BCCSheared) {
        for (int a = 0; a < 3; ++a)
            for (int sb : {1, -1})
                for (int sc : {1, -1})
                    f.push_back(ShearFrame{a, sb, sc});
    } else if (planeLocked(s)) {
        for (int a = 0; a < 3; ++a)
            f.push_back(ShearFrame{a, 1, 1});
    } else {
        f.push_back(ShearFrame{});
    }
    return f;
}

// Lipschitz constant K of a continuous scheme: |f(q) - f(q')| <= K * L * |q - q'|_1 (lattice units)
// for samples of range L (max - min; the border extension repeats stored samples, so L holds
// there too). Per axis:
//  - CC trilinear and slices (bilinear, bilinear-mid: trilinear with the axes in another order):
//    d f/d q_a is an interpolation of differences of samples one voxel apart: <= L. K = 1.
//  - BCC fitted-cube trilinear: the same in a half-unit cube whose corners are samples or means of
//    two, all within the sample range. K = 1.
//  - BCC planes (bilinear, bilinear-mid): in-plane bilinear on a grid of spacing 2 (<= L/2 per
//    unit), linear between planes one unit apart (|s1 - s0| <= L). K = 1.
//  - BCC barycentric: f = sum_x f_x w_x(u) with weight gradients (in the sorted octant frame)
//    wa: (-1/2, -1/2, 0), wb: (1/2, -1/2, 0), wc: (0, 1/2, 1/2), wd: (0, 1/2, -1/2); each column sums
//    to 0, so |d f/d u_m| <= L * (sum of its positive entries) <= L. K = 1.
//  - BCC sheared: trilinear in (u, v, w) = ((q_b - s_b q_a)/2, (q_c - s_c q_a)/2, q_a) with sample
//    corners: |df| <= L (|du| + |dv| + |dw|) <= L (|dq_b|/2 + |dq_c|/2 + 2 |dq_a|). K = 2.
double lipschitzK(Scheme s)
{
    return s == Scheme::BCCSheared ? 2.0 : 1.0;
}

// Rounding of one evaluation, for samples of magnitude <= M, range L, lattice coordinates <= Q.
// Unit roundoff e = 2^-24. lerpf(a, b, t) = a + t*(b - a) with |a|, |b| <= M and t in [0, 1] exact
// (q - floor(q) is exact) errs by <= e*2M (b - a) + e*2M (the product) + e*M (the sum) = 5eM, and
// passes its inputs' errors on with weights (1 - t) + t = 1. Trilinear, slices, planes and sheared
// nest three levels: <= 15eM; the fitted cube adds its corner means (e*M): 16eM. Barycentric: the
// weights err by <= 2e each (sum <= 8e: 8eM), the products by e*M each (4eM), the three sums by 3eM:
// 15eM. Positions: the sheared u, v = (q_b -+ q_a)/2 round by <= e*Q each (slope <= L in u, v),
// every other scheme's offsets (q - S, q - parity) by <= e*(1 + Q): <= 2eL(Q + 1). So
// R = e*(16 M + 2 L (Q + 1)).
double roundingBound(double M, double L, double Q)
{
    return 0x1p-24 * (16.0 * M + 2.0 * L * (Q + 1.0));
}

struct ProbeTally
{
    std::size_t points = 0, continuityPairs = 0, latticeExact = 0, base = 0, skipped = 0;
    std::size_t perFeature[std::size_t(Feature::Count)] = {};
    double worst[kSchemeCount] = {}; // largest jump / bound per scheme (continuous schemes)
    void add(const ProbeTally& t)
    {
        for (int i = 0; i < kSchemeCount; ++i)
            worst[i] = std::max(worst[i], t.worst[i]);
        points += t.points;
        continuityPairs += t.continuityPairs;
        latticeExact += t.latticeExact;
        base += t.base;
        skipped += t.skipped;
        for (std::size_t i = 0; i < std::size_t(Feature::Count); ++i)
            perFeature[i] += t.perFeature[i];
    }
};

std::string describe(const ProbeTally& t)
{
    std::string s = std::to_string(t.points) + " probe points (" + std::to_string(t.base) + " base points and their " +
                    "26 one-ulp neighbours), " + std::to_string(t.continuityPairs) + " continuity pairs, " +
                    std::to_string(t.latticeExact) + " lattice-point exactness checks; base points by feature:";
    for (std::size_t i = 0; i < std::size_t(Feature::Count); ++i)
        if (t.perFeature[i])
        {
            s += ' ';
            s += kFeatureNames[i];
            s += ' ';
            s += std::to_string(t.perFeature[i]);
        }
    s += "; largest jump / bound:";
    for (Scheme sc : allSchemes())
        if (!interpolatingOnly(sc) && t.worst[int(sc)] > 0.0) {
            char b[64];
            std::snprintf(b, sizeof b, " %s %.3g", schemeTag(sc).c_str(), t.worst[int(sc)]);
            s += b;
        }
    return s;
}

// One scheme in one frame on one volume: `perFeature` base points of each feature, each with its
// 26 neighbours one float ulp away in world space (every combination of -1, 0, +1 ulp per axis).
// Checks: finite values; Vulkan == CPU bit for bit; the world path equals the lattice path
// (reconstructAtLattice at the exact lattice coordinates, so the points are where they are meant
// to be); continuity from each base point to each neighbour within K L |dq|_1 + 2R (continuous
// schemes); the sample itself at lattice points; nearest: a stored sample.
ProbeTally probeScheme(const Volume& vol, Scheme scheme, ShearFrame frame, const Region& region, int perFeature,
                       std::uint64_t seed, const std::string& where)
{
    CAPTURE(where);
    CAPTURE(schemeTag(scheme));
    CAPTURE(frame.axis);
    CAPTURE(frame.signB);
    CAPTURE(frame.signC);
    ProbeTally tally;
    const Lattice& l = vol.lattice;
    const glm::dvec3 s = l.latticeScale();
    const glm::dvec3 of = glm::dvec3(glm::vec3(l.origin));
    REQUIRE(of == l.origin); // the origin is a float, and the scale a power of two (see qs below)
    for (int a = 0; a < 3; ++a)
        REQUIRE(std::exp2(std::round(std::log2(s[a]))) == s[a]);
    Rng rng{seed};
    std::vector<glm::vec3> pts;
    std::vector<glm::dvec3> qs;    // exact lattice coordinates of each point
    std::vector<int> baseOf;       // index of each point's base point
    std::vector<Feature> features; // per base point
    const double qHi = 2.0 * double(std::max({l.dims.x, l.dims.y, l.dims.z})) + 8.0;
    auto toWorld = [&](glm::dvec3 q, glm::vec3& p) {
        const glm::dvec3 w = l.origin + q / s;
        p = glm::vec3(w);
        return glm::dvec3(p) == w;
    };
    for (Feature f : featuresOf(scheme))
        for (int n = 0; n < perFeature; ++n) {
            const glm::dvec3 q = featurePoint(rng, f, vol, region, frame);
            glm::vec3 p;
            if (!toWorld(q, p) || glm::dvec3(glm::vec3(q)) != q) {
                ++tally.skipped;
                continue;
            }
            const int b = int(pts.size());
            features.push_back(f);
            ++tally.perFeature[std::size_t(f)];
            for (int m = 0; m < 27; ++m) {
                glm::vec3 pn = p;
                int mm = m;
                for (int a = 0; a < 3; ++a, mm /= 3) {
                    const int d = mm % 3; // 0: as is, 1: one ulp up, 2: one ulp down
                    if (d == 1)
                        pn[a] = std::nextafter(pn[a], std::numeric_limits<float>::infinity());
                    else if (d == 2)
                        pn[a] = std::nextafter(pn[a], -std::numeric_limits<float>::infinity());
                }
                pts.push_back(pn);
                // The lattice coordinates the schemes see: worldToLattice rounds p - o once, and
                // the scale is a power of two (exact), so they are the float nearest (p - o) s,
                // clamped to [-8, 2 max(dims) + 8] (lattice.h; a few base points, pushed off by a
                // feature's snap, lie beyond -8, where the sheared scheme's values still vary).
                glm::dvec3 qn = glm::dvec3(glm::vec3((glm::dvec3(pn) - l.origin) * s));
                qn = glm::clamp(qn, glm::dvec3(-8.0), glm::dvec3(qHi));
                qs.push_back(qn);
                baseOf.push_back(b);
            }
        }
    CHECK(tally.skipped == 0);
    tally.base = features.size();
    tally.points = pts.size();
    const sh::RenderParams params = probeParams(vol, frame);
    const std::vector<float> cpu = probeCpu(vol, params, scheme, pts);
    std::vector<float> gpu;
    if (VulkanSession* vk = test::vulkan()) {
        auto g = probeVulkan(*vk, vol, params, scheme, pts);
        REQUIRE_MESSAGE(g.ok(), g.error());
        test::checkValidationClean();
        gpu = std::move(*g);
        if (interpolatingOnly(scheme)) {
            // Nearest is discontinuous: determinism is what there is to check (a second dispatch).
            auto again = probeVulkan(*vk, vol, params, scheme, pts);
            REQUIRE(again.ok());
            CHECK((*again == gpu));
        }
    }
    std::vector<float> sorted(vol.floats());
    std::sort(sorted.begin(), sorted.end());
    const double M = std::max(std::abs(double(vol.minValue)), std::abs(double(vol.maxValue)));
    const double L = double(vol.maxValue) - double(vol.minValue);
    double Q = 0.0;
    for (int a = 0; a < 3; ++a)
        Q = std::max({Q, std::abs(region.lo[a]) + 1.0, std::abs(region.hi[a]) + 1.0});
    const double R = roundingBound(M, L, Q), K = lipschitzK(scheme);
    int reported = 0;
    auto report = [&](bool ok, auto&& msg) {
        if (!ok && reported++ < 8)
            FAIL_CHECK(msg());
        return ok;
    };
    std::size_t fails = 0;
    double worst = 0.0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        const glm::dvec3 q = qs[i];
        const float c = cpu[i];
        bool ok = report(std::isfinite(c), [&] { return "cpu value " + std::to_string(c) + " at q = " + str(q); });
        if (!gpu.empty())
            ok &= report(std::bit_cast<std::uint32_t>(gpu[i]) == std::bit_cast<std::uint32_t>(c), [&] {
                return "vulkan " + std::to_string(gpu[i]) + " != cpu " + std::to_string(c) + " at world " +
                       str(glm::dvec3(pts[i])) + ", q = " + str(q);
            });
        const float viaLattice = reconstructAtLattice(vol, scheme, glm::vec3(q), frame);
        ok &= report(std::bit_cast<std::uint32_t>(viaLattice) == std::bit_cast<std::uint32_t>(c), [&] {
            return "world path " + std::to_string(c) + " != lattice path " + std::to_string(viaLattice) + " at q = " +
                   str(q);
        });
        if (isLatticePoint(l.grid, q)) {
            ++tally.latticeExact;
            const float want = sampleAt(vol, glm::ivec3(q));
            ok &= report(c == want, [&] {
                return "at lattice point q = " + str(q) + ": " + std::to_string(c) + ", sample " + std::to_string(want);
            });
        }
        if (interpolatingOnly(scheme)) {
            ok &= report(std::binary_search(sorted.begin(), sorted.end(), c),
                         [&] { return "nearest value " + std::to_string(c) + " at q = " + str(q) + " is no sample"; });
        } else if (std::size_t(baseOf[i]) != i) {
            const std::size_t b = std::size_t(baseOf[i]);
            const glm::dvec3 dq = glm::abs(q - qs[b]);
            const double bound = K * L * (dq.x + dq.y + dq.z) + 2.0 * R;
            const double jump = std::abs(double(c) - double(cpu[b]));
            worst = std::max(worst, jump / bound);
            ++tally.continuityPairs;
            ok &= report(jump <= bound, [&] {
                return std::string("discontinuity at a ") + kFeatureNames[std::size_t(features[std::size_t(baseOf[i]) / 27])] +
                       " point: f(" + str(qs[b]) + ") = " + std::to_string(cpu[b]) + ", f(" + str(q) + ") = " +
                       std::to_string(c) + ", jump " + std::to_string(jump) + " > bound " + std::to_string(bound);
            });
        }
        if (!ok)
            ++fails;
    }
    CHECK(fails == 0);
    if (!interpolatingOnly(scheme))
        CHECK(worst <= 1.0);
    tally.worst[int(scheme)] = worst;
    return tally;
}

// Every scheme of `grid` in each of its frames on `vol`.
ProbeTally probeAll(const Volume& vol, const Region& region, int perFeature, std::uint64_t seed,
                    const std::string& where)
{
    ProbeTally t;
    for (Scheme scheme : allSchemes()) {
        if (schemeGrid(scheme) != vol.lattice.grid)
            continue;
        const auto frames = framesOf(scheme);
        // The frames share the points among them: a sheared frame gets a twelfth.
        const int per = std::max(2, perFeature / int(frames.size()));
        for (const ShearFrame& f : frames)
            t.add(probeScheme(vol, scheme, f, region, per, seed++, where));
    }
    return t;
}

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
    const sh::RenderParams& P = frame.params;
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
    const RenderOutput cpu = renderCpu(vol, *frame, scheme);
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
        auto gpu = renderVulkan(*vk, vol, *frame, scheme);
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
// Probes.

TEST_CASE("stress probe: cc schemes on lattice points and faces and edges and voronoi faces and one ulp beside them")
{
    ProbeTally t;
    const int per = sized(120, 4000);
    // Spacings 1, 1/4 and 2; origins 0, mixed far origins (1e4, -1e4, 1e6: the world ulp there is
    // 1/64 to 1/16 of a unit, so the "ulp" neighbours lie a quarter voxel away), and samples of large
    // magnitude with a small range (M >> L: the rounding term).
    const Volume vols[] = {
        makeVolume(Grid::CC, {10, 9, 8}, {0, 0, 0}, 1.0, 1),
        makeVolume(Grid::CC, {7, 8, 9}, {1e4, -1e4, 1e6}, 0.25, 2),
        makeVolume(Grid::CC, {6, 7, 5}, {-3, 5, 1e6}, 2.0, 3),
        makeVolume(Grid::CC, {6, 6, 6}, {0, 0, 0}, 0.5, 4, 1000.0, 1001.0),
    };
    int n = 0;
    for (const Volume& v : vols) {
        ++n;
        t.add(probeAll(v, regionFor(v), per, 100u * std::uint64_t(n), "cc volume " + std::to_string(n)));
    }
    MESSAGE("cc: " << describe(t));
}

TEST_CASE("stress probe: bcc schemes on lattice points and tetrahedron faces and octant boundaries and shear faces and one ulp beside them")
{
    ProbeTally t;
    const int per = sized(120, 4000);
    // Cube sides 2 (lattice = world units), 1/2 and 4; the same far origins as for CC.
    const Volume vols[] = {
        makeVolume(Grid::BCC, {6, 5, 10}, {0, 0, 0}, 2.0, 11),
        makeVolume(Grid::BCC, {5, 6, 9}, {1e4, -1e4, 1e6}, 0.5, 12),
        makeVolume(Grid::BCC, {4, 5, 8}, {-3, 5, 1e6}, 4.0, 13),
        makeVolume(Grid::BCC, {4, 4, 8}, {0, 0, 0}, 1.0, 14, 1000.0, 1001.0),
    };
    int n = 0;
    for (const Volume& v : vols) {
        ++n;
        t.add(probeAll(v, regionFor(v), per, 200u * std::uint64_t(n), "bcc volume " + std::to_string(n)));
    }
    MESSAGE("bcc: " << describe(t));
}

TEST_CASE("stress probe: 2048 samples along an axis with points at its far end and origins at 1e4 and 1e6")
{
    ProbeTally t;
    const int per = sized(40, 1500);
    int n = 0;
    for (Grid g : {Grid::CC, Grid::BCC})
        for (int axis = 0; axis < 3; ++axis)
            for (double origin : {0.0, 1e4, 1e6}) {
                glm::ivec3 dims(2);
                dims[axis] = 2048;
                glm::bvec3 far(false);
                far[axis] = true;
                const Volume v = makeVolume(g, dims, glm::dvec3(origin), g == Grid::CC ? 1.0 : 2.0, 300u + std::uint64_t(n));
                const std::string where = std::string(gridName(g)) + " " + std::to_string(dims.x) + "x" +
                                          std::to_string(dims.y) + "x" + std::to_string(dims.z) + " at origin " +
                                          std::to_string(origin);
                t.add(probeAll(v, regionFor(v, far), per, 1000u * std::uint64_t(++n), where));
            }
    MESSAGE("2048-sample axes: " << describe(t));
}

TEST_CASE("stress probe: 1x1x1 and 2x2x2 lattices and constant samples and extreme magnitudes")
{
    ProbeTally t;
    const int per = sized(60, 2000);
    std::vector<Volume> vols;
    for (Grid g : {Grid::CC, Grid::BCC}) {
        vols.push_back(makeVolume(g, {1, 1, 1}, {0, 0, 0}, 1.0, 21));
        vols.push_back(makeVolume(g, {2, 2, 2}, {0, 0, 0}, 1.0, 22));
        vols.push_back(makeVolume(g, {2, 2, 2}, {1e6, 1e6, 1e6}, 2.0, 23));
        vols.push_back(makeVolume(g, {4, 4, 4}, {0, 0, 0}, 1.0, 24, 0.5, 0.5)); // constant
        // Magnitudes near the float range: differences of samples stay finite (|b - a| < 3.4e38).
        vols.push_back(makeVolume(g, {4, 4, 4}, {0, 0, 0}, 1.0, 25, -1.5e38, 1.5e38));
        vols.push_back(makeVolume(g, {4, 4, 4}, {0, 0, 0}, 1.0, 26, 1e-38, 4e-38)); // near the denormals
    }
    int n = 0;
    for (const Volume& v : vols) {
        const std::string where = std::string(gridName(v.lattice.grid)) + " " + std::to_string(v.lattice.dims.x) +
                                  "^3 #" + std::to_string(n);
        t.add(probeAll(v, regionFor(v), per, 5000u + 100u * std::uint64_t(++n), where));
    }
    // Constant volumes reconstruct the constant exactly everywhere (every scheme's weights are
    // applied to equal values: lerp(c, c, t) = c + t*0 = c).
    for (const Volume& v : vols) {
        if (v.minValue != v.maxValue)
            continue;
        for (Scheme scheme : allSchemes()) {
            if (schemeGrid(scheme) != v.lattice.grid)
                continue;
            Rng rng{77};
            std::vector<glm::vec3> pts;
            for (int i = 0; i < 2000; ++i)
                pts.emplace_back(float(rng.uniform() * 20 - 8), float(rng.uniform() * 20 - 8), float(rng.uniform() * 20 - 8));
            // Except barycentric: its four weights, each rounded, need not sum to 1 exactly in
            // float, so it reproduces a constant c only within its rounding bound (15 e |c|,
            // roundingBound's derivation); the deviation is reported in ulps of c.
            const double c0 = double(v.minValue);
            const bool bary = scheme == Scheme::BCCBarycentric;
            double most = 0.0;
            for (const float c : probeCpu(v, probeParams(v, ShearFrame{}), scheme, pts))
                most = std::max(most, std::abs(double(c) - c0));
            const double ulp = double(std::nextafter(v.minValue, 2.0f * v.minValue + 1.0f)) - c0;
            CAPTURE(schemeTag(scheme));
            CAPTURE(c0);
            if (bary)
                CHECK(most <= 15.0 * 0x1p-24 * std::abs(c0));
            else
                CHECK(most == 0.0);
            if (most > 0.0)
                MESSAGE(schemeTag(scheme) << " reproduces the constant " << c0 << " within " << most / ulp << " ulp");
            t.points += pts.size();
        }
    }
    MESSAGE("tiny, constant and extreme volumes: " << describe(t));
}

TEST_CASE("stress probe: non-finite and huge world positions give finite values on both backends")
{
    // worldToLattice clamps lattice coordinates to a few cells beyond the lattice (NaN to the low
    // end), so every position reads border samples: finite, and the same on both backends.
    const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
    const float big = std::numeric_limits<float>::max(), tiny = std::numeric_limits<float>::denorm_min();
    const float specials[] = {nan, -nan, inf, -inf, big, -big, tiny, -tiny, 0.0f, -0.0f, 1e30f, -1e30f, 3e9f, -3e9f};
    std::vector<glm::vec3> pts;
    for (float x : specials)
        for (float y : specials)
            for (float z : {nan, inf, -big, 0.0f, 2.5f, 1e30f})
                pts.emplace_back(x, y, z);
    std::size_t cases = 0;
    for (Grid g : {Grid::CC, Grid::BCC}) {
        const Volume vol = makeVolume(g, {5, 4, 6}, {1e6, -3, 0}, 1.0, 81);
        for (Scheme scheme : allSchemes()) {
            if (schemeGrid(scheme) != g)
                continue;
            for (const ShearFrame& f : framesOf(scheme)) {
                CAPTURE(schemeTag(scheme));
                const auto params = probeParams(vol, f);
                const std::vector<float> cpu = probeCpu(vol, params, scheme, pts);
                std::size_t bad = 0;
                for (std::size_t i = 0; i < pts.size(); ++i)
                    if (!std::isfinite(cpu[i]) && bad++ < 3)
                        FAIL_CHECK("value " << cpu[i] << " at (" << pts[i].x << ", " << pts[i].y << ", " << pts[i].z << ")");
                CHECK(bad == 0);
                if (VulkanSession* vk = test::vulkan()) {
                    auto gpu = probeVulkan(*vk, vol, params, scheme, pts);
                    REQUIRE_MESSAGE(gpu.ok(), gpu.error());
                    test::checkValidationClean();
                    std::size_t differ = 0;
                    for (std::size_t i = 0; i < pts.size(); ++i)
                        if (std::bit_cast<std::uint32_t>((*gpu)[i]) != std::bit_cast<std::uint32_t>(cpu[i]) && differ++ < 3)
                            FAIL_CHECK("vulkan " << (*gpu)[i] << " != cpu " << cpu[i] << " at (" << pts[i].x << ", "
                                                 << pts[i].y << ", " << pts[i].z << ")");
                    CHECK(differ == 0);
                }
                cases += pts.size();
            }
        }
    }
    MESSAGE("non-finite and huge positions: " << cases << " probe points");
}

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
        const RenderOutput free = renderCpu(vol, *loose, scheme);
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
                const RenderOutput free = renderCpu(vol, *loose, scheme);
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
