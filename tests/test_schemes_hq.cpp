// test_schemes_hq.cpp - the schemes beyond the paper (shaders/shared/recon_cc.h, recon_bcc.h): CC
// catmull-rom and bspline (tensor-product cubics, 64 samples), BCC radial-bspline (a radial cubic
// B-spline, normalised by its weight sum). Against oracles written here from the definitions, in
// double, summing over ALL stored lattice points (no shared code): lattice-point exactness,
// constants and linear functions, the prefilter, continuity across cell faces, the weight bound
// the macrocells use, and the convergence order on Marschner-Lobb through engine/accuracy.hpp.
// Vulkan == CPU for these schemes is test_conformance's, test_skipping's and the stress tests'
// (they iterate allSchemes()).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "accuracy.hpp"
#include "cpu_raycaster.hpp"
#include "prefilter.hpp"
#include "render_setup.hpp"
#include "scheme_oracles.hpp"
#include "volume.hpp"

using namespace bccray;

namespace {

constexpr double kEps = 1.0 / 16777216.0; // 2^-24, one float rounding

using scheme_oracles::maxAbs;
using scheme_oracles::randomVolume;

// Every stored sample with its lattice position (CC voxels or BCC half cube sides).
struct Point
{
    glm::ivec3 h;
    double v;
};
std::vector<Point> storedPoints(const Volume& vol)
{
    std::vector<Point> pts;
    const glm::ivec3 n = vol.lattice.dims;
    const auto& f = vol.floats();
    for (int k = 0; k < n.z; ++k)
        for (int j = 0; j < n.y; ++j)
            for (int i = 0; i < n.x; ++i) {
                const std::size_t idx = (std::size_t(k) * std::size_t(n.y) + std::size_t(j)) * std::size_t(n.x) + std::size_t(i);
                const int odd = vol.lattice.grid == Grid::BCC ? (k & 1) : 0;
                const glm::ivec3 h = vol.lattice.grid == Grid::BCC ? glm::ivec3(2 * i + odd, 2 * j + odd, k) : glm::ivec3(i, j, k);
                pts.push_back({h, double(f[idx])});
            }
    return pts;
}

glm::dvec3 extent(const Lattice& l)
{
    const glm::ivec3 n = l.dims;
    return l.grid == Grid::CC ? glm::dvec3(n - 1) : glm::dvec3(2 * n.x - 1, 2 * n.y - 1, n.z - 1);
}

// 1D kernels from their textbook definitions.
double keys(double x) // Catmull-Rom, a = -1/2
{
    x = std::abs(x);
    if (x < 1.0)
        return 1.5 * x * x * x - 2.5 * x * x + 1.0;
    if (x < 2.0)
        return -0.5 * x * x * x + 2.5 * x * x - 4.0 * x + 2.0;
    return 0.0;
}
double beta3(double x) // uniform cubic B-spline
{
    x = std::abs(x);
    if (x < 1.0)
        return 2.0 / 3.0 - x * x + 0.5 * x * x * x;
    if (x < 2.0)
        return (2.0 - x) * (2.0 - x) * (2.0 - x) / 6.0;
    return 0.0;
}

// Oracles: direct sums over all stored points (query points keep 2 units from the border, so the
// schemes' border extension never enters).
double oracleTensor(const std::vector<Point>& pts, double (*k)(double), glm::dvec3 q)
{
    double s = 0.0;
    for (const Point& p : pts)
        s += k(q.x - p.h.x) * k(q.y - p.h.y) * k(q.z - p.h.z) * p.v;
    return s;
}
double oracleRadial(const std::vector<Point>& pts, glm::dvec3 q)
{
    double sw = 0.0, sv = 0.0;
    for (const Point& p : pts) {
        const glm::dvec3 d = glm::dvec3(p.h) - q;
        const double w = beta3(std::sqrt(glm::dot(d, d)));
        sw += w;
        sv += w * p.v;
    }
    return sv / sw;
}

// Uniform points in [margin, extent - margin], rounded to float.
std::vector<glm::dvec3> interiorPoints(const Lattice& l, int count, double margin, std::uint64_t seed)
{
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const glm::dvec3 hi = extent(l) - margin;
    std::vector<glm::dvec3> q(static_cast<std::size_t>(count));
    for (auto& p : q)
        for (int a = 0; a < 3; ++a)
            p[a] = double(float(margin + u(rng) * (hi[a] - margin)));
    return q;
}

double at(const Volume& vol, Scheme s, glm::dvec3 q)
{
    return double(reconstructAtLattice(vol, s, glm::vec3(q)));
}

const Volume& ccVolume()
{
    static const Volume v = randomVolume(Grid::CC, glm::ivec3(13, 10, 11), 9001);
    return v;
}
const Volume& bccVolume()
{
    static const Volume v = randomVolume(Grid::BCC, glm::ivec3(9, 8, 17), 9002);
    return v;
}
const Volume& ccCoefficients()
{
    static const Volume v = *prefilterFor(ccVolume(), Scheme::CCBSpline);
    return v;
}

} // namespace

TEST_CASE("schemes hq: the scheme table names the new schemes and which needs a prefilter")
{
    CHECK(*findScheme(Grid::CC, "catmull-rom") == Scheme::CCCatmullRom);
    CHECK(*findScheme(Grid::CC, "bspline") == Scheme::CCBSpline);
    CHECK(*findScheme(Grid::BCC, "radial-bspline") == Scheme::BCCRadialBSpline);
    CHECK(*findScheme(Grid::BCC, "box-spline") == Scheme::BCCBoxSpline);
    CHECK(*findScheme(Grid::BCC, "box-spline-qi") == Scheme::BCCBoxSplineQI);
    CHECK(!findScheme(Grid::BCC, "bspline"));
    CHECK(int(allSchemes().size()) == kSchemeCount);
    for (Scheme s : allSchemes())
        CHECK(schemeNeedsPrefilter(s) ==
              (s == Scheme::CCBSpline || s == Scheme::BCCBoxSpline || s == Scheme::BCCBoxSplineQI));
    // prefilterFor: a copy for the others, an error on the wrong grid.
    const Volume same = *prefilterFor(ccVolume(), Scheme::CCCatmullRom);
    CHECK(same.floats() == ccVolume().floats());
    CHECK(!prefilterFor(bccVolume(), Scheme::CCBSpline));
    CHECK(!prefilterFor(ccVolume(), Scheme::BCCBoxSpline));
}

TEST_CASE("schemes hq: catmull-rom is exact at every lattice point, bspline on its coefficients to float rounding")
{
    const Volume& vol = ccVolume();
    const Volume& coef = ccCoefficients();
    const glm::ivec3 n = vol.lattice.dims;
    double worst = 0.0;
    int wrong = 0, tested = 0;
    for (int z = 0; z < n.z; ++z)
        for (int y = 0; y < n.y; ++y)
            for (int x = 0; x < n.x; ++x) {
                const glm::dvec3 q(x, y, z);
                const double want = double(vol.floats()[(std::size_t(z) * std::size_t(n.y) + std::size_t(y)) * std::size_t(n.x) + std::size_t(x)]);
                // Catmull-Rom: weights (0, 1, 0, 0) exactly at t = 0, the border included (clamped).
                if (at(vol, Scheme::CCCatmullRom, q) != want)
                    ++wrong;
                // B-spline on the mirror-prefiltered coefficients: every sample, the border included.
                worst = std::max(worst, std::abs(at(coef, Scheme::CCBSpline, q) - want));
                ++tested;
            }
    CHECK(wrong == 0);
    // The coefficients (|c| <= ~1.8 M) are rounded to float once; the 1/6, 4/6, 1/6 weights and the
    // sum of 27 terms add a few roundings: 16 u M.
    const double tol = 16.0 * kEps * maxAbs(coef);
    CHECK(worst <= tol);
    MESSAGE(tested << " lattice points: catmull-rom exact; bspline max |value - sample| " << worst << " (bound " << tol << ")");
}

TEST_CASE("schemes hq: the prefilter's coefficients re-interpolate the samples (direct sum, double)")
{
    // sum_p c_p beta(i - p) over the mirrored coefficients must give the samples back: the
    // prefilter is the inverse of the (1/6, 4/6, 1/6) filter with mirror boundaries.
    const Volume& vol = ccVolume();
    const Volume& coef = ccCoefficients();
    const glm::ivec3 n = vol.lattice.dims;
    auto mirror = [](int i, int m) { i = i < 0 ? -i : i; return i > m - 1 ? 2 * (m - 1) - i : i; };
    auto c = [&](int i, int j, int k) {
        i = mirror(i, n.x);
        j = mirror(j, n.y);
        k = mirror(k, n.z);
        return double(coef.floats()[(std::size_t(k) * std::size_t(n.y) + std::size_t(j)) * std::size_t(n.x) + std::size_t(i)]);
    };
    const double b[3] = {1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0};
    double worst = 0.0;
    for (int z = 0; z < n.z; ++z)
        for (int y = 0; y < n.y; ++y)
            for (int x = 0; x < n.x; ++x) {
                double s = 0.0;
                for (int dz = -1; dz <= 1; ++dz)
                    for (int dy = -1; dy <= 1; ++dy)
                        for (int dx = -1; dx <= 1; ++dx)
                            s += b[dx + 1] * b[dy + 1] * b[dz + 1] * c(x + dx, y + dy, z + dz);
                const double want = double(vol.floats()[(std::size_t(z) * std::size_t(n.y) + std::size_t(y)) * std::size_t(n.x) + std::size_t(x)]);
                worst = std::max(worst, std::abs(s - want));
            }
    // Only the coefficients' rounding to float (<= u |c| each, weights summing to 1).
    CHECK(worst <= 2.0 * kEps * maxAbs(coef));
    MESSAGE("re-interpolated samples: max error " << worst << " (coefficients in [" << coef.minValue << ", " << coef.maxValue << "])");
}

TEST_CASE("schemes hq: against the direct sums over all lattice points")
{
    struct C
    {
        const char* name;
        Scheme scheme;
        const Volume* vol;
    } cases[] = {{"cc catmull-rom", Scheme::CCCatmullRom, &ccVolume()},
                 {"cc bspline (coefficients)", Scheme::CCBSpline, &ccCoefficients()},
                 {"bcc radial-bspline", Scheme::BCCRadialBSpline, &bccVolume()}};
    for (const C& c : cases) {
        INFO(c.name);
        const auto pts = storedPoints(*c.vol);
        const double M = maxAbs(*c.vol);
        double worst = 0.0;
        // 3 units from the border: the radial support (radius 2) and the cubics' (2) stay inside.
        for (const glm::dvec3& q : interiorPoints(c.vol->lattice, 2000, 3.0, 17)) {
            const double want = c.scheme == Scheme::BCCRadialBSpline ? oracleRadial(pts, q)
                                : oracleTensor(pts, c.scheme == Scheme::CCCatmullRom ? &keys : &beta3, q);
            worst = std::max(worst, std::abs(at(*c.vol, c.scheme, q) - want));
        }
        // Float weights (a few roundings each) in sums of 64 (cubics) or <= 16 (radial) terms, and
        // the radial division: well below 1e-5 M.
        CHECK(worst <= 1e-5 * M);
        MESSAGE(std::string(c.name) << ": max |scheme - direct double sum| = " << worst << " (max |sample| " << M << ")");
    }
}

TEST_CASE("schemes hq: constants are reproduced by all, linear functions by the cubics, and the radial error on a ramp")
{
    // Constant 0.37 on both grids.
    for (Grid g : {Grid::CC, Grid::BCC}) {
        Volume vol = g == Grid::CC ? ccVolume() : bccVolume();
        for (float& v : vol.floats())
            v = 0.37f;
        vol.updateRange();
        for (Scheme s : allSchemes()) {
            if (schemeGrid(s) != g || (s != Scheme::CCCatmullRom && s != Scheme::CCBSpline && s != Scheme::BCCRadialBSpline))
                continue;
            INFO(interpName(s));
            const Volume used = *prefilterFor(vol, s);
            double worst = 0.0;
            for (const glm::dvec3& q : interiorPoints(vol.lattice, 3000, -2.0, 5)) // also beyond the border
                worst = std::max(worst, std::abs(at(used, s, q) - 0.37));
            CHECK(worst <= 32.0 * kEps * 0.37);
            MESSAGE(interpName(s) << ": constant 0.37 reproduced within " << worst);
        }
    }
    // Linear f = 0.3 x - 0.2 y + 0.1 z + 1 on a 24^3 CC lattice, at points 9 units inside (the
    // bspline's mirror boundary bends a ramp near the border; the deviation decays by |z| = 0.268
    // per sample: 0.268^9 = 7e-6 of the slope).
    Volume lin;
    lin.lattice.grid = Grid::CC;
    lin.lattice.dims = glm::ivec3(24, 24, 24);
    lin.allocate(VoxelType::Float32);
    auto linf = [](glm::dvec3 q) { return 0.3 * q.x - 0.2 * q.y + 0.1 * q.z + 1.0; };
    for (int k = 0; k < 24; ++k)
        for (int j = 0; j < 24; ++j)
            for (int i = 0; i < 24; ++i)
                lin.floats()[std::size_t((k * 24 + j) * 24 + i)] = float(linf(glm::dvec3(i, j, k)));
    lin.updateRange();
    for (Scheme s : {Scheme::CCCatmullRom, Scheme::CCBSpline}) {
        INFO(interpName(s));
        const Volume used = *prefilterFor(lin, s);
        double worst = 0.0;
        for (const glm::dvec3& q : interiorPoints(lin.lattice, 3000, 9.0, 6))
            worst = std::max(worst, std::abs(at(used, s, q) - linf(q)));
        CHECK(worst <= 2e-5 * maxAbs(lin));
        MESSAGE(interpName(s) << ": linear function reproduced within " << worst << " (values up to " << maxAbs(lin) << ")");
    }
    // Radial B-spline on the ramp f = x (half cube sides): not linear-exact (the normalised weights'
    // centroid is not q); measured, and bounded by a third of a half cube side.
    Volume ramp;
    ramp.lattice.grid = Grid::BCC;
    ramp.lattice.dims = glm::ivec3(12, 12, 24);
    ramp.allocate(VoxelType::Float32);
    for (int k = 0; k < 24; ++k)
        for (int j = 0; j < 12; ++j)
            for (int i = 0; i < 12; ++i)
                ramp.floats()[std::size_t((k * 12 + j) * 12 + i)] = float(2 * i + (k & 1));
    ramp.updateRange();
    double worst = 0.0, sum2 = 0.0;
    const auto qs = interiorPoints(ramp.lattice, 3000, 3.0, 8);
    for (const glm::dvec3& q : qs) {
        const double e = at(ramp, Scheme::BCCRadialBSpline, q) - q.x;
        worst = std::max(worst, std::abs(e));
        sum2 += e * e;
    }
    CHECK(worst < 0.34);
    MESSAGE("radial-bspline on f = x (slope 1 per half cube side): max error " << worst << ", RMS "
                                                                            << std::sqrt(sum2 / double(qs.size())));
}

TEST_CASE("schemes hq: the catmull-rom weight bound the macrocells use is 125/64, and attained")
{
    // sum |w| per axis = 1 + t - t^2 <= 5/4; the tensor product's bound is its cube. The float
    // weights of recon_cc.h are what the CPU evaluates; probe them through a unit impulse.
    double worst = 0.0;
    for (int i = 0; i <= 1024; ++i) {
        const double t = i / 1024.0;
        double s = 0.0;
        for (int m = -1; m <= 2; ++m)
            s += std::abs(keys(t - m));
        worst = std::max(worst, s);
    }
    CHECK(std::abs(worst - 1.25) < 1e-12);
    CHECK(schemeWeightBound(Scheme::CCCatmullRom) == 125.0 / 64.0);
    for (Scheme s : allSchemes())
        if (s != Scheme::CCCatmullRom)
            CHECK(schemeWeightBound(s) == 1.0);
    // An alternating +-1 checkerboard reaches 125/64 at the cell centre: the bound is tight.
    Volume chk;
    chk.lattice.grid = Grid::CC;
    chk.lattice.dims = glm::ivec3(8, 8, 8);
    chk.allocate(VoxelType::Float32);
    for (int k = 0; k < 8; ++k)
        for (int j = 0; j < 8; ++j)
            for (int i = 0; i < 8; ++i) {
                // +1 on the cell's 8 corners (3, 4), -1 on the outer ring (2, 5), per axis product.
                auto sgn = [](int a) { return a == 3 || a == 4 ? 1 : -1; };
                chk.floats()[std::size_t((k * 8 + j) * 8 + i)] = float(sgn(i) * sgn(j) * sgn(k));
            }
    chk.updateRange();
    const double v = at(chk, Scheme::CCCatmullRom, glm::dvec3(3.5, 3.5, 3.5));
    CHECK(std::abs(v - 125.0 / 64.0) < 1e-5);
    MESSAGE("catmull-rom of a +-1 pattern at a cell centre: " << v << " (bound 125/64 = 1.953125)");
}

TEST_CASE("schemes hq: continuity across cell faces")
{
    struct C
    {
        const char* name;
        Scheme scheme;
        const Volume* vol;
    } cases[] = {{"cc catmull-rom", Scheme::CCCatmullRom, &ccVolume()},
                 {"cc bspline", Scheme::CCBSpline, &ccCoefficients()},
                 {"bcc radial-bspline", Scheme::BCCRadialBSpline, &bccVolume()}};
    constexpr double eps = 1.0 / 8192.0;
    for (const C& c : cases) {
        INFO(c.name);
        const double L = double(c.vol->maxValue) - double(c.vol->minValue), M = maxAbs(*c.vol);
        double worst = 0.0;
        int tested = 0;
        // Faces q_a = integer: where floor(q) changes (the cubics' cells, the radial box).
        for (int a = 0; a < 3; ++a)
            for (const glm::dvec3& p : interiorPoints(c.vol->lattice, 1000, 2.5, 40 + std::uint64_t(a))) {
                glm::dvec3 q = p;
                q[a] = std::round(q[a]);
                glm::dvec3 dq(0.0);
                dq[a] = eps;
                const double jump = std::abs(at(*c.vol, c.scheme, q + dq) - at(*c.vol, c.scheme, q - dq));
                // Slope bound: |d/dq| <= 2 L for these kernels (Catmull-Rom's derivative weights sum
                // to <= 1.5 in magnitude per axis), with 8x margin, plus rounding.
                const double bound = 8.0 * 2.0 * L * eps + 64.0 * kEps * M;
                worst = std::max(worst, jump / bound);
                ++tested;
            }
        CHECK(worst <= 1.0);
        MESSAGE(std::string(c.name) << ": " << tested << " face points, max jump / bound " << worst);
    }
}

TEST_CASE("schemes hq: convergence on Marschner-Lobb (engine/accuracy.hpp)")
{
    // RMS and max over 10^5 uniform points of [-1,1]^3 (randomDomainPoints, seed 1) at N = 32, 64,
    // 128; CC N^3 and the equivalent BCC (a = sqrt2 T). Trilinear, barycentric as references.
    const auto pts = randomDomainPoints(100000, 1);
    const Scheme schemes[] = {Scheme::CCTrilinear, Scheme::CCCatmullRom, Scheme::CCBSpline, Scheme::BCCBarycentric,
                              Scheme::BCCRadialBSpline};
    const int res[3] = {32, 64, 128};
    double rms[5][3] = {}, mx[5][3] = {};
    for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 5; ++k) {
            const Scheme s = schemes[k];
            auto vol = synthMarschnerLobb(schemeGrid(s), res[r]);
            REQUIRE(vol.ok());
            auto used = prefilterFor(*vol, s);
            REQUIRE(used.ok());
            const auto values = probeCpu(*used, probeFrame(*used, ShearFrame{}), s, pts);
            const ReconstructionError e = reconstructionError(pts, values);
            rms[k][r] = e.rms;
            mx[k][r] = e.max;
        }
    for (int k = 0; k < 5; ++k) {
        const Scheme s = schemes[k];
        const double r1 = rms[k][0] / rms[k][1], r2 = rms[k][1] / rms[k][2];
        MESSAGE(gridName(schemeGrid(s)) << " " << interpName(s) << ": RMS N=32 " << rms[k][0] << ", 64 " << rms[k][1]
                                        << ", 128 " << rms[k][2] << "; ratios " << r1 << ", " << r2 << " (orders "
                                        << std::log2(r1) << ", " << std::log2(r2) << "); max " << mx[k][0] << " -> "
                                        << mx[k][1] << " -> " << mx[k][2]);
        CHECK(rms[k][1] < rms[k][0]);
        CHECK(rms[k][2] < rms[k][1]);
    }
    // ML (f_M = 6) is not asymptotic at N = 32; from 64 to 128 the orders show.
    CHECK(rms[1][1] / rms[1][2] > 6.0);  // catmull-rom: third order (8 per doubling)
    CHECK(rms[2][1] / rms[2][2] > 12.0); // bspline: fourth order (16 per doubling)
    CHECK(rms[4][1] / rms[4][2] > 2.5);  // radial-bspline: a smoothing filter, below second order
    // The cubics beat trilinear at every N; bspline beats catmull-rom from N = 64.
    for (int r = 0; r < 3; ++r) {
        CHECK(rms[1][r] < rms[0][r]);
        CHECK(rms[2][r] < rms[0][r]);
    }
    CHECK(rms[2][1] < rms[1][1]);
    CHECK(rms[2][2] < rms[1][2]);
}
