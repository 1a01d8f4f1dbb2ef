// test_box_spline.cpp - the BCC quintic 8-direction box spline (schemes box-spline and
// box-spline-qi, one reconstruction on interpolation or quasi-interpolation coefficients:
// shaders/shared/recon_box.h, <bccray/prefilter.hpp>), CPU side. The oracle is its definition (engine/box_spline.hpp: de
// Boor's recurrence), itself checked here against the convolution definition, the partition of
// unity, its symmetry and the linear box spline that BCC barycentric interpolation is. Then:
// the piecewise-polynomial form against the definition at random points and on knot planes, the
// 32-sample sum against a sum over every stored point, the analytic gradient against the
// definition's, continuity, polynomial reproduction (cubics with either prefilter; the
// prefilter's role measured without it), interpolation of every sample (box-spline) and the
// convergence order on Marschner-Lobb. Vulkan == CPU is
// test_conformance's and the stress tests' (they iterate allSchemes()).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "frame_access.hpp"
#include "accuracy.hpp"
#include "box_spline.hpp"
#include "cpu_raycaster.hpp"
#include "prefilter.hpp"
#include "render_setup.hpp"
#include "scheme_oracles.hpp"
#include "volume.hpp"

using namespace bccray;

namespace {

constexpr Scheme kBox = Scheme::BCCBoxSpline;

bool isLattice(glm::ivec3 h) { return ((h.x ^ h.y) & 1) == 0 && ((h.y ^ h.z) & 1) == 0; }

// Random points with float coordinates in [lo, hi)^3.
std::vector<glm::dvec3> randomPoints(int count, double lo, double hi, std::uint64_t seed)
{
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(lo, hi);
    std::vector<glm::dvec3> q(static_cast<std::size_t>(count));
    for (auto& p : q)
        p = glm::dvec3(double(float(u(rng))), double(float(u(rng))), double(float(u(rng))));
    return q;
}

// A BCC float volume of dims with one sample 1 at lattice point (half units) `at`, the rest 0:
// the scheme without prefilter then evaluates phi(q - at).
Volume deltaVolume(glm::ivec3 dims, glm::ivec3 at)
{
    Volume vol;
    vol.lattice.grid = Grid::BCC;
    vol.lattice.dims = dims;
    vol.allocate(VoxelType::Float32);
    const int odd = at.z & 1;
    const glm::ivec3 idx((at.x - odd) / 2, (at.y - odd) / 2, at.z);
    vol.floats()[(std::size_t(idx.z) * std::size_t(dims.y) + std::size_t(idx.y)) * std::size_t(dims.x) +
                 std::size_t(idx.x)] = 1.0f;
    vol.updateRange();
    return vol;
}

double reconstruct(const Volume& vol, glm::dvec3 q) { return double(reconstructAtLattice(vol, kBox, glm::vec3(q))); }

// The oracle: sum over every stored point of c_k phi(q - k), phi from the recurrence.
struct Oracle
{
    double value = 0.0;
    glm::dvec3 gradient{0.0}; // per half unit
    int terms = 0;            // points inside the support
};
Oracle oracleSum(const Volume& vol, glm::dvec3 q)
{
    Oracle o;
    const glm::ivec3 n = vol.lattice.dims;
    for (int k = 0; k < n.z; ++k)
        for (int j = 0; j < n.y; ++j)
            for (int i = 0; i < n.x; ++i) {
                const int odd = k & 1;
                const glm::dvec3 d = q - glm::dvec3(2 * i + odd, 2 * j + odd, k);
                const glm::dvec3 a = glm::abs(d);
                if (a.x + a.y >= 4.0 || a.x + a.z >= 4.0 || a.y + a.z >= 4.0)
                    continue;
                const double c = double(
                    vol.floats()[(std::size_t(k) * std::size_t(n.y) + std::size_t(j)) * std::size_t(n.x) + std::size_t(i)]);
                o.value += c * quinticBoxSpline(d);
                o.gradient += c * quinticBoxSplineGradient(d);
                ++o.terms;
            }
    return o;
}

} // namespace

TEST_CASE("box spline: the recurrence matches the convolution definition, sums to one, is symmetric")
{
    // Convolution: M_{Xi + xi}(x) = int_0^1 M_Xi(x - t xi) dt. The linear 4-direction spline is
    // continuous and piecewise linear, so the midpoint rule with 4000 steps is within ~1e-7.
    const glm::dvec3 xi0(-1, 1, 1);
    double worstConv = 0.0;
    for (const glm::dvec3& x : randomPoints(40, -1.0, 4.0, 11)) {
        double integral = 0.0;
        constexpr int kSteps = 4000;
        for (int s = 0; s < kSteps; ++s)
            integral += boxSplineByRecurrence({1, 1, 1, 1}, x - (s + 0.5) / kSteps * xi0) / kSteps;
        worstConv = std::max(worstConv, std::abs(integral - boxSplineByRecurrence({2, 1, 1, 1}, x)));
    }
    CHECK(worstConv < 1e-6);
    MESSAGE("M(2,1,1,1) against the integral of M(1,1,1,1) along xi0: within " << worstConv);

    // The linear spline 4 M(1,1,1,1)(x + (1,1,1)) is the hat function of BCC barycentric
    // interpolation (docs/reference.md#scheme-identities): the barycentric scheme on a delta volume.
    const glm::ivec3 k0(8, 8, 8);
    const Volume delta = deltaVolume(glm::ivec3(8, 8, 16), k0);
    double worstHat = 0.0;
    for (const glm::dvec3& q : randomPoints(3000, 5.0, 11.0, 12)) {
        const double hat = 4.0 * boxSplineByRecurrence({1, 1, 1, 1}, q - glm::dvec3(k0) + glm::dvec3(1.0));
        worstHat = std::max(worstHat, std::abs(double(reconstructAtLattice(delta, Scheme::BCCBarycentric, glm::vec3(q))) - hat));
    }
    CHECK(worstHat < 1e-6);
    MESSAGE("linear box spline = barycentric hat within " << worstHat);

    // Partition of unity over the lattice, 32 points in the support, phi(0) = 2/5, symmetry.
    for (const glm::dvec3& x : randomPoints(20, -3.0, 3.0, 13)) {
        double sum = 0.0;
        int inside = 0;
        for (int i = -8; i <= 8; ++i)
            for (int j = -8; j <= 8; ++j)
                for (int k = -8; k <= 8; ++k)
                    if (isLattice({i, j, k})) {
                        const double v = quinticBoxSpline(x - glm::dvec3(i, j, k));
                        sum += v;
                        inside += v > 0.0 ? 1 : 0;
                    }
        CHECK(std::abs(sum - 1.0) < 1e-12);
        CHECK(inside == 32);
        const double v = quinticBoxSpline(x);
        const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
        for (const auto& p : perm)
            for (int signs = 0; signs < 8; ++signs) {
                glm::dvec3 y;
                for (int a = 0; a < 3; ++a)
                    y[a] = ((signs >> a) & 1 ? -1.0 : 1.0) * x[p[a]];
                CHECK(std::abs(quinticBoxSpline(y) - v) < 1e-13);
            }
    }
    CHECK(std::abs(quinticBoxSpline(glm::dvec3(1e-9, 2e-9, 3e-9)) - 0.4) < 1e-12);

    // The definition's gradient against central differences of the recurrence.
    double worstGrad = 0.0;
    for (const glm::dvec3& x : randomPoints(200, -3.0, 3.0, 14)) {
        const glm::dvec3 g = quinticBoxSplineGradient(x);
        for (int a = 0; a < 3; ++a) {
            glm::dvec3 e(0.0);
            e[a] = 1e-5;
            const double fd = (quinticBoxSpline(x + e) - quinticBoxSpline(x - e)) / 2e-5;
            worstGrad = std::max(worstGrad, std::abs(fd - g[a]));
        }
    }
    CHECK(worstGrad < 1e-8);
    MESSAGE("definition gradient against central differences: within " << worstGrad);
}

TEST_CASE("box spline: the piecewise-polynomial form equals the definition")
{
    // One coefficient 1 at k0, the rest 0: the scheme evaluates phi(q - k0) through its reflection
    // into the wedge and the generated term polynomials. Float evaluation of a degree-5
    // polynomial: within 2e-6.
    const glm::ivec3 k0(8, 8, 8);
    const Volume delta = deltaVolume(glm::ivec3(8, 8, 16), k0);
    double worst = 0.0;
    int inSupport = 0;
    for (const glm::dvec3& q : randomPoints(4000, 4.5, 11.5, 21)) {
        const double want = quinticBoxSpline(q - glm::dvec3(k0));
        inSupport += want > 0.0 ? 1 : 0;
        worst = std::max(worst, std::abs(reconstruct(delta, q) - want));
    }
    CHECK(worst < 2e-6);
    CHECK(inSupport > 1000);
    // Knot planes, lattice points, wedge and Voronoi boundaries: a 1/8 grid (exact in float),
    // where the recurrence is one-sided; the spline is continuous, so the mean of 8 nearby points
    // is its value to 1e-8.
    double worstGrid = 0.0;
    std::mt19937_64 rng(22);
    std::uniform_real_distribution<double> u(-1e-9, 1e-9);
    int gridPoints = 0;
    for (int i = 32; i <= 96; i += 1)
        for (int j = 64; j <= 96; j += 3)
            for (int k = 32; k <= 96; k += 5) {
                const glm::dvec3 q(i / 8.0, j / 8.0, k / 8.0);
                double want = 0.0;
                for (int s = 0; s < 8; ++s)
                    want += quinticBoxSpline(q - glm::dvec3(k0) + glm::dvec3(u(rng), u(rng), u(rng))) / 8.0;
                worstGrid = std::max(worstGrid, std::abs(reconstruct(delta, q) - want));
                ++gridPoints;
            }
    CHECK(worstGrid < 2e-6);
    MESSAGE("phi through the tables: random points within " << worst << ", " << gridPoints
                                                            << " grid points within " << worstGrid);
}

TEST_CASE("box spline: the 32-sample sum and its analytic gradient against a sum over every point")
{
    const Volume vol = scheme_oracles::randomVolume(Grid::BCC, glm::ivec3(7, 7, 14), 31);
    // gradientCpu takes world points: world = origin + q / scale (probeFrame's lattice frame).
    const ProbeFrame params = probeFrame(vol, ShearFrame{});
    const glm::dvec3 origin(detail::paramsOf(params).latticeOrigin), scale(detail::paramsOf(params).latticeScale);
    double worstV = 0.0, worstG = 0.0;
    int minTerms = 1000, maxTerms = 0;
    for (const glm::dvec3& q : randomPoints(150, 4.5, 8.5, 32)) {
        const Oracle o = oracleSum(vol, q);
        minTerms = std::min(minTerms, o.terms);
        maxTerms = std::max(maxTerms, o.terms);
        worstV = std::max(worstV, std::abs(reconstruct(vol, q) - o.value));
        const glm::vec3 g = gradientCpu(vol, kBox, glm::vec3(origin + q / scale));
        for (int a = 0; a < 3; ++a)
            worstG = std::max(worstG, std::abs(double(g[a]) / scale[a] - o.gradient[a]));
    }
    CHECK(minTerms == 32);
    CHECK(maxTerms == 32);
    // 32 float terms of |c| <= 1, each weight within 2e-6: 1e-5.
    CHECK(worstV < 1e-5);
    CHECK(worstG < 2e-5);
    MESSAGE("value within " << worstV << ", gradient within " << worstG << " (per half unit) of the oracle");
}

TEST_CASE("box spline: continuous across every boundary of its evaluation")
{
    // Pairs of points 2^-13 apart in random directions, many crossing a Voronoi face (where the
    // wedge frame's origin switches), a wedge boundary (the signed permutation switches) or a knot
    // plane (the piece switches): the difference stays within |grad| * step (C^1) plus rounding.
    const Volume vol = scheme_oracles::randomVolume(Grid::BCC, glm::ivec3(8, 8, 16), 41);
    const double step = 1.0 / 8192.0;
    std::mt19937_64 rng(42);
    std::normal_distribution<double> n(0.0, 1.0);
    double worst = 0.0;
    const ProbeFrame params = probeFrame(vol, ShearFrame{});
    const glm::dvec3 origin(detail::paramsOf(params).latticeOrigin), scale(detail::paramsOf(params).latticeScale);
    for (const glm::dvec3& q : randomPoints(3000, 5.0, 10.0, 43)) {
        // Snap one coordinate sum to a boundary half the time, so that crossings are common.
        glm::dvec3 a = q;
        if ((rng() & 1) != 0)
            a.x = std::round(a.x + a.y) - a.y;
        glm::dvec3 d(n(rng), n(rng), n(rng));
        d = d / glm::length(d) * step;
        const glm::dvec3 b = glm::dvec3(glm::vec3(a + d));
        const glm::vec3 g = gradientCpu(vol, kBox, glm::vec3(origin + a / scale));
        const double slope = glm::length(glm::dvec3(g) / scale);
        const double jump = std::abs(reconstruct(vol, b) - reconstruct(vol, a));
        worst = std::max(worst, jump / (2.0 * slope * glm::length(b - a) + 2e-5));
    }
    CHECK(worst <= 1.0);
    MESSAGE("3000 pairs 2^-13 apart: max jump / (2 |grad| step + 2e-5) " << worst);
}

TEST_CASE("box spline: reproduces cubics with either prefilter and without one linear functions and the Laplacian term")
{
    // f on a 14x14x28 BCC lattice (half units up to 27), checked at points 10 half units inside
    // (quasi-interpolation reads 5 half units around a point; the interpolating solution's
    // deviation from the cubic's own coefficients, from the border, decays into the interior).
    auto sampled = [](double (*f)(glm::dvec3)) {
        Volume vol;
        vol.lattice.grid = Grid::BCC;
        vol.lattice.dims = glm::ivec3(14, 14, 28);
        vol.allocate(VoxelType::Float32);
        for (int k = 0; k < 28; ++k)
            for (int j = 0; j < 14; ++j)
                for (int i = 0; i < 14; ++i)
                    vol.floats()[std::size_t((k * 14 + j) * 14 + i)] =
                        float(f(glm::dvec3(2 * i + (k & 1), 2 * j + (k & 1), k)));
        vol.updateRange();
        return vol;
    };
    // A full cubic (all 20 monomials), scaled to |f| <= ~1 over the lattice.
    static double (*cubic)(glm::dvec3) = [](glm::dvec3 p) {
        const glm::dvec3 x = (p - glm::dvec3(13.5)) / 10.0;
        return 0.2 + 0.3 * x.x - 0.25 * x.y + 0.1 * x.z + 0.4 * x.x * x.x - 0.3 * x.y * x.y + 0.2 * x.z * x.z +
               0.35 * x.x * x.y - 0.15 * x.y * x.z + 0.25 * x.x * x.z + 0.5 * x.x * x.x * x.x -
               0.4 * x.y * x.y * x.y + 0.3 * x.z * x.z * x.z + 0.6 * x.x * x.y * x.z - 0.45 * x.x * x.x * x.y +
               0.2 * x.x * x.x * x.z - 0.3 * x.y * x.y * x.x + 0.25 * x.y * x.y * x.z - 0.35 * x.z * x.z * x.x +
               0.15 * x.z * x.z * x.y;
    };
    static double (*quartic)(glm::dvec3) = [](glm::dvec3 p) {
        const glm::dvec3 x = (p - glm::dvec3(13.5)) / 5.0;
        return x.x * x.x * x.x * x.x + x.y * x.y * x.z * x.z;
    };
    static double (*linear)(glm::dvec3) = [](glm::dvec3 p) { return 0.03 * p.x - 0.02 * p.y + 0.01 * p.z + 0.5; };
    static double (*square)(glm::dvec3) = [](glm::dvec3 p) { return 0.01 * (p.x - 13.5) * (p.x - 13.5); };
    const auto pts = randomPoints(2000, 10.0, 17.0, 51);
    auto worstError = [&](double (*f)(glm::dvec3), bool prefilter, Scheme s = Scheme::BCCBoxSplineQI) {
        const Volume raw = sampled(f);
        const Volume used = prefilter ? *prefilterFor(raw, s) : raw;
        double worst = 0.0;
        for (const glm::dvec3& q : pts)
            worst = std::max(worst, std::abs(reconstruct(used, q) - f(q)));
        return worst;
    };
    const double eCubic = worstError(cubic, true), eQuartic = worstError(quartic, true);
    const double eLinear = worstError(linear, false), eLinearPre = worstError(linear, true);
    // Interpolation: the solution's deviation from the cubic's own coefficients (the border's
    // clamped extension is not cubic) decays into the interior; 10 half units in it is below float.
    const double eCubicInterp = worstError(cubic, true, kBox), eQuarticInterp = worstError(quartic, true, kBox);
    CHECK(eCubic < 1e-5);     // float: 32 terms of |c| ~ 1, weights within 2e-6
    CHECK(eCubicInterp < 1e-5);
    CHECK(eQuarticInterp > 1e-4);
    CHECK(eLinear < 1e-5);    // symmetric and a partition of unity: linear precision as it stands
    CHECK(eLinearPre < 1e-5); // the prefilter leaves linear functions alone
    CHECK(eQuartic > 1e-4);   // fourth order and no more
    // Without the prefilter a quadratic gains (s^2/2) Lap f, s^2 = 2/3 per axis (half units):
    // for f = 0.01 (x - 13.5)^2 that is 0.01 * 2/3 everywhere.
    const Volume sq = sampled(square);
    double lo = 1e9, hi = -1e9;
    for (const glm::dvec3& q : pts) {
        const double e = reconstruct(sq, q) - square(q);
        lo = std::min(lo, e);
        hi = std::max(hi, e);
    }
    CHECK(lo > 0.01 * 2.0 / 3.0 - 1e-5);
    CHECK(hi < 0.01 * 2.0 / 3.0 + 1e-5);
    MESSAGE("cubic within " << eCubic << " (quasi-interpolation), " << eCubicInterp << " (interpolation); linear within "
                            << eLinear << " raw, " << eLinearPre << " prefiltered; quartic error " << eQuartic << ", "
                            << eQuarticInterp
                                          << "; raw quadratic offset in [" << lo << ", " << hi << "] (theory 0.00667)");
    // The prefilter's coefficients of a constant are the constant, and its weights sum to one.
    Volume c = sampled(linear);
    for (float& v : c.floats())
        v = 0.37f;
    for (Scheme s : {Scheme::BCCBoxSplineQI, kBox}) {
        const Volume coef = *prefilterFor(c, s);
        for (float v : coef.floats())
            REQUIRE(std::abs(v - 0.37f) <= 1e-7f);
    }
}

TEST_CASE("box spline: the interpolating prefilter reproduces every sample, the border included")
{
    // A random volume (samples in [-1, 1]): the coefficients' spline at every stored lattice point
    // against its sample; 32 float terms with coefficients up to a few units: within 1e-5.
    const Volume vol = scheme_oracles::randomVolume(Grid::BCC, glm::ivec3(9, 8, 15), 61);
    const Volume coef = *prefilterFor(vol, kBox);
    const Volume quasi = *prefilterFor(vol, Scheme::BCCBoxSplineQI);
    const glm::ivec3 n = vol.lattice.dims;
    double worst = 0.0, worstQuasi = 0.0;
    for (int k = 0; k < n.z; ++k)
        for (int j = 0; j < n.y; ++j)
            for (int i = 0; i < n.x; ++i) {
                const glm::dvec3 h(2 * i + (k & 1), 2 * j + (k & 1), k);
                const double want = double(vol.floats()[std::size_t((k * n.y + j) * n.x + i)]);
                worst = std::max(worst, std::abs(reconstruct(coef, h) - want));
                worstQuasi = std::max(worstQuasi, std::abs(reconstruct(quasi, h) - want));
            }
    CHECK(worst < 1e-5);
    CHECK(worstQuasi > 0.1); // quasi-interpolation does not interpolate
    MESSAGE("interpolating: every sample within " << worst << " (coefficients in [" << coef.minValue << ", "
                                                  << coef.maxValue << "]); quasi-interpolation misses by up to " << worstQuasi);
}

TEST_CASE("box spline: convergence on Marschner-Lobb, fourth order")
{
    // As test_schemes_hq's: 10^5 points, N = 32, 64, 128 (a = sqrt2 T).
    const auto pts = randomDomainPoints(100000, 1);
    const int res[3] = {32, 64, 128};
    const Scheme schemes[2] = {kBox, Scheme::BCCBoxSplineQI};
    double rms[2][3] = {}, mx[2][3] = {};
    for (int r = 0; r < 3; ++r) {
        auto vol = synthMarschnerLobb(Grid::BCC, res[r]);
        REQUIRE(vol.ok());
        for (int s = 0; s < 2; ++s) {
            auto used = prefilterFor(*vol, schemes[s]);
            REQUIRE(used.ok());
            const ReconstructionError e =
                reconstructionError(pts, probeCpu(*used, probeFrame(*used, ShearFrame{}), schemes[s], pts));
            rms[s][r] = e.rms;
            mx[s][r] = e.max;
        }
    }
    for (int s = 0; s < 2; ++s) {
        const double r1 = rms[s][0] / rms[s][1], r2 = rms[s][1] / rms[s][2];
        MESSAGE("BCC " << interpName(schemes[s]) << ": RMS N=32 " << rms[s][0] << ", 64 " << rms[s][1] << ", 128 "
                       << rms[s][2] << "; ratios " << r1 << ", " << r2 << " (orders " << std::log2(r1) << ", "
                       << std::log2(r2) << "); max " << mx[s][0] << " -> " << mx[s][1] << " -> " << mx[s][2]);
        CHECK(rms[s][1] < rms[s][0]);
    }
    // Interpolation: fourth order from 64 to 128, as CC bspline's.
    CHECK(rms[0][1] / rms[0][2] > 12.0);
    // Quasi-interpolation: ML (f_M = 6) is far from asymptotic for it, the order rises towards 4
    // (2.41, then 3.52; bccray accuracy gives 3.8 to 4.0 from N = 128 to 256). Exact cubic
    // reproduction, above, is the order proper.
    CHECK(rms[1][1] / rms[1][2] > rms[1][0] / rms[1][1]);
    CHECK(rms[1][1] / rms[1][2] > 10.0);
    // Interpolation is the more accurate at every N.
    for (int r = 0; r < 3; ++r)
        CHECK(rms[0][r] < rms[1][r]);
}
