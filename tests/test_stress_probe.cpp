// test_stress_probe.cpp - adversarial numerics (issue 7, item 1), probes: every scheme on both
// backends at the points where float rounding bites - exactly on lattice points, cell faces and
// edges, Voronoi faces, Delaunay tetrahedron faces, octant boundaries and shear-cell faces, and one
// float ulp beside each in every direction - on small lattices, on lattices of 2048 samples along an
// axis (near its far end), at origins 1e4 and 1e6, with constant, tiny and extreme-valued samples,
// and at non-finite world positions. Claims: no NaN or Inf, Vulkan == CPU bit for bit (the
// conformance claim, test_conformance.cpp), the world path equal to the lattice path, exactness at
// lattice points, continuity within a derived Lipschitz bound. Size: stress_support.hpp.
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

#include "image.hpp"
#include "stress_support.hpp"
#include "support.hpp"

using namespace bccray;
using namespace bccray::stress;

namespace {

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
    // Catmull-Rom: per axis sum |w'| <= 3 (t = 1/2), of zero sum, so |df/dq_a| <= 3 L/2 times the
    // other two axes' sum |w| <= (5/4)^2: 2.35 L. B-spline: sum |w'| <= 3/2, so <= 3/4 L. The radial
    // B-spline's normalised weights: sum |grad w| (v - f) / sum w, measured below 1.5 L; 4 allowed.
    // The box spline: sum |d phi / d q_a| <= 1.054 (measured from its definition, engine/box_spline.hpp),
    // of zero sum, so <= 0.53 L: K = 1.
    if (s == Scheme::CCCatmullRom)
        return 2.5;
    if (s == Scheme::BCCRadialBSpline)
        return 4.0;
    return s == Scheme::BCCSheared ? 2.0 : 1.0;
}

// Schemes whose value at a lattice point is its sample: not the B-spline on raw samples (it
// interpolates only its prefiltered coefficients, test_schemes_hq.cpp) nor the radial B-spline.
bool interpolatesSamples(Scheme s)
{
    return s != Scheme::CCBSpline && s != Scheme::BCCRadialBSpline && s != Scheme::BCCBoxSpline &&
           s != Scheme::BCCBoxSplineQI;
}

// The 64-term cubic sums (weights of a few roundings each, sum |w| <= 125/64) and the radial
// weighted mean with its division round more than the lerps above: 4 R covers them.
double roundingScale(Scheme s)
{
    return s == Scheme::CCCatmullRom || s == Scheme::CCBSpline || s == Scheme::BCCRadialBSpline ||
                   s == Scheme::BCCBoxSpline || s == Scheme::BCCBoxSplineQI
               ? 4.0
               : 1.0;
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
    const ProbeFrame params = probeFrame(vol, frame);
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
    const double R = roundingScale(scheme) * roundingBound(M, L, Q), K = lipschitzK(scheme);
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
        if (isLatticePoint(l.grid, q) && interpolatesSamples(scheme)) {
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
            // So the many-tap schemes (catmull-rom, bspline: 64 float weights whose sum is not 1
            // exactly; radial-bspline: sum(w c) / sum(w), both sums rounded): within 64 e |c|.
            const double c0 = double(v.minValue);
            const bool bary = scheme == Scheme::BCCBarycentric;
            const bool manyTaps = roundingScale(scheme) > 1.0;
            double most = 0.0;
            for (const float c : probeCpu(v, probeFrame(v, ShearFrame{}), scheme, pts))
                most = std::max(most, std::abs(double(c) - c0));
            const double ulp = double(std::nextafter(v.minValue, 2.0f * v.minValue + 1.0f)) - c0;
            CAPTURE(schemeTag(scheme));
            CAPTURE(c0);
            if (bary)
                CHECK(most <= 15.0 * 0x1p-24 * std::abs(c0));
            else if (manyTaps)
                CHECK(most <= 64.0 * 0x1p-24 * std::abs(c0));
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
                const auto params = probeFrame(vol, f);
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

