// test_kernels.cpp - the CPU reconstruction schemes (shaders/shared/recon_*.h compiled as C++, reached
// through bccray::reconstructAtLattice and probeCpu) against their geometric definitions.
//
// The oracles below are written from docs/reference.md#lattices and the paper, in double precision,
// and share no code with the shaders: CC trilinear from the unit cube's 8 corners; BCC sheared trilinear (paper
// section 3.4) by inverting the shear matrix, building the cell's corners as M*(i,j,k) and reading
// them through the stack-of-planes layout written out here.
//
// Tolerances (M = max |sample|; float eps 2^-24 = 6e-8 per rounding):
//  - kLerpTol = 2e-6*M: the 7 lerps of a trilinear, each a + t*(b - a) with 3 roundings of quantities
//    <= 2M, three levels deep, give <= 3 * 5 * 2^-24 * M = 9e-7 M.
//  - BCC at general float points adds the rounding of u = (qB - sB*qA)/2 and v: |du|, |dv| <=
//    2^-24 * max|q|, each times a slope <= max sample difference <= 2M: 4 * 2^-24 * max|q| * M.
//    Points on a 2^-12 dyadic grid (|q| < 64) make u, v, w exact, so only kLerpTol applies there.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "cpu_raycaster.hpp"
#include "render_setup.hpp"
#include "scheme_oracles.hpp"
#include "volume.hpp"

using namespace bccray;

namespace {

constexpr double kLerpTol = 2e-6;
constexpr double kEps24 = 1.0 / 16777216.0;
constexpr double kDyadic = 4096.0;   // dyadic test points: multiples of 2^-12
constexpr double kFaceEps = 1.0 / 8192.0; // continuity step, 1.2e-4 lattice units (exact in float)
constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

std::vector<ShearFrame> allFrames()
{
    std::vector<ShearFrame> f;
    for (int axis = 0; axis < 3; ++axis)
        for (int sb : {1, -1})
            for (int sc : {1, -1})
                f.push_back(ShearFrame{axis, sb, sc});
    return f;
}

std::string str(glm::dvec3 v)
{
    std::ostringstream s;
    s.precision(10);
    s << "(" << v.x << ", " << v.y << ", " << v.z << ")";
    return s.str();
}

std::string str(ShearFrame f)
{
    return "axis " + std::to_string(f.axis) + " sB " + std::to_string(f.signB) + " sC " + std::to_string(f.signC);
}

using scheme_oracles::maxAbs;
using scheme_oracles::randomVolume;

// Storage index of CC voxel c, or kNone outside the stored range.
std::size_t indexCC(const Lattice& lat, glm::ivec3 c)
{
    for (int a = 0; a < 3; ++a)
        if (c[a] < 0 || c[a] >= lat.dims[a])
            return kNone;
    return (std::size_t(c.z) * std::size_t(lat.dims.y) + std::size_t(c.y)) * std::size_t(lat.dims.x) +
           std::size_t(c.x);
}

// Storage index of the BCC point h (half units, x = y = z mod 2) per the stack of planes
// (docs/reference.md#bcc-storage): plane k = z; even planes hold primary points x = 2i, odd planes
// secondary points x = 2i + 1.
std::size_t indexBCC(const Lattice& lat, glm::ivec3 h)
{
    if (h.x < 0 || h.y < 0 || h.z < 0)
        return kNone;
    const int i = (h.x - (h.z % 2)) / 2, j = (h.y - (h.z % 2)) / 2, k = h.z;
    if (i >= lat.dims.x || j >= lat.dims.y || k >= lat.dims.z)
        return kNone;
    return (std::size_t(k) * std::size_t(lat.dims.y) + std::size_t(j)) * std::size_t(lat.dims.x) + std::size_t(i);
}

bool bccParity(glm::ivec3 h)
{
    const auto m = [](int x) { return ((x % 2) + 2) % 2; };
    return m(h.x) == m(h.y) && m(h.y) == m(h.z);
}

struct OracleValue
{
    double value = 0.0;
    bool interior = true; // all 8 corners stored (no clamping involved)
    bool parityOk = true; // every corner is a BCC point
};

OracleValue oracleCC(const Volume& vol, glm::dvec3 q)
{
    OracleValue r;
    const glm::dvec3 f = glm::floor(q);
    const glm::dvec3 t = q - f;
    for (int d = 0; d < 8; ++d) {
        const glm::ivec3 dd(d & 1, (d >> 1) & 1, (d >> 2) & 1);
        const glm::ivec3 c = glm::ivec3(f) + dd;
        const std::size_t idx = indexCC(vol.lattice, c);
        if (idx == kNone) {
            r.interior = false;
            continue;
        }
        double w = 1.0;
        for (int a = 0; a < 3; ++a)
            w *= dd[a] ? t[a] : 1.0 - t[a];
        r.value += w * double(vol.floats()[idx]);
    }
    return r;
}

using Mat3 = std::array<std::array<double, 3>, 3>; // [row][column]

double det3(const Mat3& m)
{
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

// The shear matrix, rows and columns in component order (B, C, A): columns (2,0,0), (0,2,0), (sB,sC,1).
Mat3 shearMatrix(ShearFrame f)
{
    return Mat3{{{2.0, 0.0, double(f.signB)}, {0.0, 2.0, double(f.signC)}, {0.0, 0.0, 1.0}}};
}

int axisB(ShearFrame f) { return (f.axis + 1) % 3; }
int axisC(ShearFrame f) { return (f.axis + 2) % 3; }

// Sheared coordinates s with M*s = (qB, qC, qA), by Cramer's rule.
glm::dvec3 latticeToShear(ShearFrame f, glm::dvec3 q)
{
    const Mat3 m = shearMatrix(f);
    const double rhs[3] = {q[axisB(f)], q[axisC(f)], q[f.axis]};
    const double det = det3(m);
    glm::dvec3 s;
    for (int col = 0; col < 3; ++col) {
        Mat3 mc = m;
        for (int row = 0; row < 3; ++row)
            mc[row][col] = rhs[row];
        s[col] = det3(mc) / det;
    }
    return s;
}

// q = M*s, back in x, y, z order.
glm::dvec3 shearToLattice(ShearFrame f, glm::dvec3 s)
{
    const Mat3 m = shearMatrix(f);
    glm::dvec3 q;
    const int comp[3] = {axisB(f), axisC(f), f.axis};
    for (int row = 0; row < 3; ++row)
        q[comp[row]] = m[row][0] * s[0] + m[row][1] * s[1] + m[row][2] * s[2];
    return q;
}

OracleValue oracleBCC(const Volume& vol, ShearFrame f, glm::dvec3 q)
{
    OracleValue r;
    const glm::dvec3 s = latticeToShear(f, q);
    const glm::dvec3 fl = glm::floor(s);
    const glm::dvec3 t = s - fl;
    const int sb = f.signB, sc = f.signC;
    for (int d = 0; d < 8; ++d) {
        const glm::ivec3 n = glm::ivec3(fl) + glm::ivec3(d & 1, (d >> 1) & 1, (d >> 2) & 1);
        // Corner M*n in (B, C, A) order, integer arithmetic, then back to x, y, z.
        const int cB = 2 * n[0] + sb * n[2], cC = 2 * n[1] + sc * n[2], cA = n[2];
        glm::ivec3 h;
        h[axisB(f)] = cB;
        h[axisC(f)] = cC;
        h[f.axis] = cA;
        if (!bccParity(h))
            r.parityOk = false;
        const std::size_t idx = indexBCC(vol.lattice, h);
        if (idx == kNone) {
            r.interior = false;
            continue;
        }
        double w = 1.0;
        for (int a = 0; a < 3; ++a)
            w *= ((d >> a) & 1) ? t[a] : 1.0 - t[a];
        r.value += w * double(vol.floats()[idx]);
    }
    return r;
}

struct Case
{
    std::string name;
    Scheme scheme;
    ShearFrame shear;
};

std::vector<Case> allCases()
{
    std::vector<Case> c{{"cc trilinear", Scheme::CCTrilinear, ShearFrame{}}};
    for (ShearFrame f : allFrames())
        c.push_back({"bcc sheared", Scheme::BCCSheared, f});
    return c;
}

OracleValue oracle(const Volume& vol, const Case& c, glm::dvec3 q)
{
    return c.scheme == Scheme::CCTrilinear ? oracleCC(vol, q) : oracleBCC(vol, c.shear, q);
}

double recon(const Volume& vol, const Case& c, glm::dvec3 q)
{
    return double(reconstructAtLattice(vol, c.scheme, glm::vec3(q), c.shear));
}

double dyadic(double x)
{
    return std::round(x * kDyadic) / kDyadic;
}

// Random interior points (all 8 oracle corners stored), uniform over the stored box in lattice units.
std::vector<glm::dvec3> interiorPoints(const Volume& vol, const Case& c, int count, bool dyadicGrid,
                                       std::uint64_t seed)
{
    const Lattice& lat = vol.lattice;
    const glm::dvec3 hi = lat.grid == Grid::CC ? glm::dvec3(lat.dims - 1)
                                               : glm::dvec3(2 * lat.dims.x - 1, 2 * lat.dims.y - 1, lat.dims.z - 1);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<glm::dvec3> pts;
    for (int tries = 0; int(pts.size()) < count && tries < 100 * count; ++tries) {
        glm::dvec3 q(u(rng) * hi.x, u(rng) * hi.y, u(rng) * hi.z);
        q = dyadicGrid ? glm::dvec3(dyadic(q.x), dyadic(q.y), dyadic(q.z)) : glm::dvec3(glm::vec3(q));
        if (oracle(vol, c, q).interior)
            pts.push_back(q);
    }
    return pts;
}

// A point with the coordinates in `on` (a bit mask over the face normals) set to integers: CC faces
// x, y, z; BCC faces u, v, w of the sheared cell. The rest are random dyadic.
glm::dvec3 facePoint(const Volume& vol, const Case& c, int on, std::mt19937_64& rng)
{
    const glm::dvec3 base = interiorPoints(vol, c, 1, true, rng())[0];
    if (c.scheme == Scheme::CCTrilinear) {
        glm::dvec3 q = base;
        for (int a = 0; a < 3; ++a)
            if (on & (1 << a))
                q[a] = std::round(q[a]);
        return q;
    }
    glm::dvec3 s = latticeToShear(c.shear, base);
    for (int a = 0; a < 3; ++a)
        s[a] = (on & (1 << a)) ? std::round(s[a]) : dyadic(s[a]);
    return shearToLattice(c.shear, s);
}

// Tolerance at q (general float coordinates) for case c, in units of M.
double tolerance(const Case& c, glm::dvec3 q, bool exactCoords)
{
    if (c.scheme == Scheme::CCTrilinear || exactCoords)
        return kLerpTol;
    const double qmax = std::max({std::abs(q.x), std::abs(q.y), std::abs(q.z)});
    return kLerpTol + 4.0 * kEps24 * qmax;
}

Volume volumeFor(const Case& c)
{
    // Non-cubic dims, so that a mix-up of nx, ny or nz shows.
    return c.scheme == Scheme::CCTrilinear ? randomVolume(Grid::CC, glm::ivec3(13, 11, 9), 20240601)
                                           : randomVolume(Grid::BCC, glm::ivec3(12, 10, 23), 20240602);
}

} // namespace

TEST_CASE("kernels: exact at every interior lattice point")
{
    for (const Case& c : allCases()) {
        const Volume vol = volumeFor(c);
        INFO(c.name << ", " << str(c.shear));
        std::size_t tested = 0, wrong = 0;
        for (std::size_t l = 0; l < vol.sampleCount(); ++l) {
            const glm::ivec3 idx = vol.lattice.indexOf(l);
            const int odd = idx.z & 1;
            const glm::ivec3 h = c.scheme == Scheme::CCTrilinear
                                     ? idx
                                     : glm::ivec3(2 * idx.x + odd, 2 * idx.y + odd, idx.z);
            const glm::dvec3 q(h);
            if (!oracle(vol, c, q).interior)
                continue;
            ++tested;
            const float got = reconstructAtLattice(vol, c.scheme, glm::vec3(q), c.shear);
            if (got != vol.floats()[l] && wrong++ < 5) {
                INFO("q = " << str(q) << ", index " << l);
                CHECK(got == vol.floats()[l]);
            }
        }
        CHECK(wrong == 0);
        CHECK(tested > vol.sampleCount() / 3);
    }
}

TEST_CASE("kernels: linear precision")
{
    // f = c0 + g.q with dyadic c0, g: every sample is exact in float.
    const double c0 = 1.0;
    const glm::dvec3 g(0.0625, -0.03125, 0.046875);
    for (const Case& c : allCases()) {
        Volume vol = volumeFor(c);
        INFO(c.name << ", " << str(c.shear));
        for (std::size_t l = 0; l < vol.sampleCount(); ++l) {
            const glm::ivec3 idx = vol.lattice.indexOf(l);
            const int odd = idx.z & 1;
            const glm::dvec3 h = c.scheme == Scheme::CCTrilinear
                                     ? glm::dvec3(idx)
                                     : glm::dvec3(2 * idx.x + odd, 2 * idx.y + odd, idx.z);
            vol.floats()[l] = float(c0 + glm::dot(g, h));
        }
        vol.updateRange();
        const double M = maxAbs(vol);
        const double tol = 1e-5 * M;
        double worst = 0.0;
        int fails = 0;
        const auto pts = interiorPoints(vol, c, 10000, false, 77);
        REQUIRE(pts.size() == 10000);
        for (const glm::dvec3& q : pts) {
            const double expect = c0 + glm::dot(g, q);
            const double err = std::abs(recon(vol, c, q) - expect);
            worst = std::max(worst, err);
            if (err > tol && fails++ < 5) {
                INFO("q = " << str(q) << ", expected " << expect << ", error " << err);
                CHECK(err <= tol);
            }
        }
        CHECK(fails == 0);
        MESSAGE(c.name << " " << str(c.shear) << ": linear precision max |error| " << worst
                       << " (tolerance " << tol << ")");
    }
}

TEST_CASE("kernels: oracle agreement at random and adversarial points")
{
    for (const Case& c : allCases()) {
        const Volume vol = volumeFor(c);
        const double M = maxAbs(vol);
        INFO(c.name << ", " << str(c.shear));
        double worstDyadic = 0.0, worstGeneral = 0.0, worstAdversarial = 0.0;
        int fails = 0, parity = 0;
        const auto compare = [&](glm::dvec3 q, bool exactCoords, double& worst) {
            const OracleValue o = oracle(vol, c, q);
            if (!o.interior)
                return;
            if (!o.parityOk)
                ++parity;
            const double err = std::abs(recon(vol, c, q) - o.value);
            const double tol = tolerance(c, q, exactCoords) * M;
            worst = std::max(worst, err / M);
            if (err > tol && fails++ < 5) {
                INFO("q = " << str(q) << ", oracle " << o.value << ", error " << err << ", tolerance " << tol);
                CHECK(err <= tol);
            }
        };
        for (const glm::dvec3& q : interiorPoints(vol, c, 10000, true, 5))
            compare(q, true, worstDyadic);
        for (const glm::dvec3& q : interiorPoints(vol, c, 10000, false, 6))
            compare(q, false, worstGeneral);
        // Adversarial: points on faces, edges and at corners (every mask of integer coordinates),
        // and their float neighbours one ulp away along each axis and diagonally.
        std::mt19937_64 rng(99);
        int adversarial = 0;
        for (int on = 1; on < 8; ++on)
            for (int n = 0; n < 150; ++n) {
                const glm::dvec3 q = facePoint(vol, c, on, rng);
                compare(q, true, worstAdversarial);
                ++adversarial;
                const glm::vec3 qf(q);
                for (float dir : {1e30f, -1e30f}) {
                    glm::vec3 all = qf;
                    for (int a = 0; a < 3; ++a) {
                        glm::vec3 one = qf;
                        one[a] = std::nextafter(qf[a], dir);
                        all[a] = std::nextafter(qf[a], dir);
                        compare(glm::dvec3(one), false, worstAdversarial);
                    }
                    compare(glm::dvec3(all), false, worstAdversarial);
                    glm::vec3 mixed = qf; // +ulp on one axis, -ulp on the next
                    mixed[0] = std::nextafter(qf[0], dir);
                    mixed[1] = std::nextafter(qf[1], -dir);
                    compare(glm::dvec3(mixed), false, worstAdversarial);
                    adversarial += 5;
                }
            }
        CHECK(fails == 0);
        CHECK(parity == 0);
        CHECK(adversarial > 10000);
        MESSAGE(c.name << " " << str(c.shear) << ": max |scheme - oracle| / max|sample|: dyadic "
                       << worstDyadic << ", general " << worstGeneral << ", adversarial " << worstAdversarial);
    }
}

TEST_CASE("kernels: continuity across cell faces")
{
    for (const Case& c : allCases()) {
        const Volume vol = volumeFor(c);
        const double M = maxAbs(vol);
        // Slope bound: a trilinear's derivative along a cell coordinate is at most the largest
        // difference of two samples.
        const double L = double(vol.maxValue) - double(vol.minValue);
        const double bound = L * 2.0 * kFaceEps + 2.0 * kLerpTol * M;
        INFO(c.name << ", " << str(c.shear));
        std::mt19937_64 rng(4242);
        double worst = 0.0;
        int fails = 0, tested = 0;
        for (int face = 0; face < 3; ++face)
            for (int n = 0; n < 1000; ++n) {
                const glm::dvec3 q = facePoint(vol, c, 1 << face, rng);
                // Step of eps along the face normal in cell coordinates (x, y, z or u, v, w).
                glm::dvec3 ds(0.0);
                ds[face] = kFaceEps;
                const glm::dvec3 dq = c.scheme == Scheme::CCTrilinear ? ds : shearToLattice(c.shear, ds);
                const glm::dvec3 qm = q - dq, qp = q + dq;
                if (!oracle(vol, c, qm).interior || !oracle(vol, c, qp).interior)
                    continue;
                ++tested;
                const double jump = std::abs(recon(vol, c, qp) - recon(vol, c, qm));
                worst = std::max(worst, jump);
                if (jump > bound && fails++ < 5) {
                    INFO("face " << face << " at q = " << str(q) << ": jump " << jump << ", bound " << bound);
                    CHECK(jump <= bound);
                }
            }
        CHECK(fails == 0);
        CHECK(tested > 2500);
        MESSAGE(c.name << " " << str(c.shear) << ": max |f(face+eps) - f(face-eps)| " << worst << " (bound " << bound
                       << ")");
    }
}

namespace {

struct MlError
{
    double rms = 0.0;
    double max = 0.0;
};

std::vector<glm::vec3> mlPoints()
{
    std::mt19937_64 rng(31337);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<glm::vec3> p(10000);
    for (auto& x : p)
        x = glm::vec3(float(u(rng)), float(u(rng)), float(u(rng)));
    return p;
}

MlError mlError(const std::vector<glm::vec3>& pts, const std::vector<double>& values)
{
    MlError e;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        const double d = values[i] - marschnerLobb(glm::dvec3(pts[i]));
        e.rms += d * d;
        e.max = std::max(e.max, std::abs(d));
    }
    e.rms = std::sqrt(e.rms / double(pts.size()));
    return e;
}

// Direct path: world -> lattice in double with the lattice's own origin and scale.
std::vector<double> reconDirect(const Volume& vol, Scheme scheme, ShearFrame shear, const std::vector<glm::vec3>& pts)
{
    std::vector<double> v(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
        const glm::dvec3 q = (glm::dvec3(pts[i]) - vol.lattice.origin) * vol.lattice.latticeScale();
        v[i] = double(reconstructAtLattice(vol, scheme, glm::vec3(q), shear));
    }
    return v;
}

} // namespace

TEST_CASE("kernels: convergence on Marschner-Lobb")
{
    // Trilinear is second order, so the RMS error should fall by 4 when N doubles, but ML (f_M = 6)
    // is not in the asymptotic regime at N = 32. Measured with these 10^4 points:
    //   CC:  32 -> 64 ratio 3.11, 64 -> 128 ratio 3.7;
    //   BCC: 32 -> 64 ratio 2.03-2.05 (stack axis z) and 2.40-2.43 (x, y), 64 -> 128 ratio 3.27-3.49
    //   (and 3.8 from 128 to 256, checked outside this suite).
    // So the bounds: > 2.5 wherever the measurement is comfortably above it, > 1.5 for BCC 32 -> 64.
    const auto pts = mlPoints();
    const TransferFunction tf = TransferFunction::defaultPreset();
    const int resolutions[3] = {32, 64, 128};
    for (Grid g : {Grid::CC, Grid::BCC}) {
        const Scheme scheme = defaultScheme(g);
        const std::vector<ShearFrame> frames = g == Grid::CC ? std::vector<ShearFrame>{ShearFrame{}} : allFrames();
        std::vector<std::array<MlError, 3>> err(frames.size());
        for (int r = 0; r < 3; ++r) {
            const int N = resolutions[r];
            CAPTURE(N);
            auto vol = synthMarschnerLobb(g, N);
            REQUIRE(vol.ok());
            // The world path: probeCpu with a frame from prepareFrame (its own shear frame).
            auto frame = prepareFrame(*vol, tf, RenderSettings{}, scheme);
            REQUIRE(frame.ok());
            const std::vector<float> probed = probeCpu(*vol, *frame, pts);
            const MlError viaProbe = mlError(pts, std::vector<double>(probed.begin(), probed.end()));
            // Same scheme, same frame: the two paths differ only by float world -> lattice rounding.
            const std::vector<double> direct = reconDirect(*vol, scheme, frame->shear, pts);
            double maxPathDiff = 0.0;
            for (std::size_t i = 0; i < pts.size(); ++i)
                maxPathDiff = std::max(maxPathDiff, std::abs(double(probed[i]) - direct[i]));
            // Bound: the float world -> lattice conversion moves a point by at most ~2^-23 |q| <= 3e-5
            // lattice units (|q| < 260 here); the reconstruction's slope is at most the largest sample
            // difference per lattice unit (< 1 for ML in [0, 1]); plus 2e-6 interpolation rounding.
            // 1e-4 covers both with a margin of about 3.
            CHECK(maxPathDiff < 1e-4);
            MESSAGE(gridName(g) << " N=" << N << " (" << vol->lattice.dims.x << "x" << vol->lattice.dims.y << "x"
                                << vol->lattice.dims.z << ", " << str(frame->shear) << "): probeCpu RMS "
                                << viaProbe.rms << ", max " << viaProbe.max << "; probe vs direct max diff "
                                << maxPathDiff);
            for (std::size_t f = 0; f < frames.size(); ++f)
                err[f][std::size_t(r)] = mlError(pts, reconDirect(*vol, scheme, frames[f], pts));
        }
        for (std::size_t f = 0; f < frames.size(); ++f) {
            INFO(gridName(g) << " " << str(frames[f]));
            const auto& e = err[f];
            const double r1 = e[0].rms / e[1].rms, r2 = e[1].rms / e[2].rms;
            MESSAGE(gridName(g) << " " << str(frames[f]) << ": RMS N=32 " << e[0].rms << ", N=64 " << e[1].rms
                                << ", N=128 " << e[2].rms << "; ratios " << r1 << ", " << r2 << " (max " << e[0].max
                                << " -> " << e[1].max << " -> " << e[2].max << ")");
            CHECK(e[1].rms < e[0].rms);
            CHECK(e[2].rms < e[1].rms);
            CHECK(r1 > (g == Grid::CC ? 2.5 : 1.5));
            CHECK(r2 > 2.5);
        }
    }
}
