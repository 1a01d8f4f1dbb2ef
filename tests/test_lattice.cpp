// test_lattice.cpp - the lattice index <-> position mapping (<bccray/lattice.hpp>) against the layout
// documented in docs/reference.md#lattices, and the synthetic Marschner-Lobb lattices (<bccray/volume.hpp>)
// against docs/reference.md#marschner-lobb.
#include <cmath>
#include <limits>
#include <cstddef>
#include <random>
#include <vector>

#include <doctest/doctest.h>

#include "lattice.hpp"
#include "volume.hpp"

using namespace bccray;

namespace {

// A small lattice with a non-trivial origin and anisotropic, dyadic spacing: every position is exact.
Lattice testLattice(Grid g, glm::ivec3 dims)
{
    Lattice lat;
    lat.grid = g;
    lat.dims = dims;
    lat.origin = glm::dvec3(0.25, -1.5, 3.0);
    lat.spacing = glm::dvec3(0.5, 0.75, 1.25);
    return lat;
}

// Floor division and modulo for possibly negative ints (the test's own, not the shared `>>`).
int floorDiv2(int x)
{
    return x >= 0 ? x / 2 : -((1 - x) / 2);
}

int mod2(int x)
{
    return ((x % 2) + 2) % 2;
}

} // namespace

TEST_CASE("lattice: linearIndex / indexOf round trip (CC and BCC)")
{
    for (Grid g : {Grid::CC, Grid::BCC}) {
        const Lattice lat = testLattice(g, glm::ivec3(5, 4, 7));
        CAPTURE(gridName(g));
        REQUIRE(lat.sampleCount() == std::size_t(5 * 4 * 7));
        std::vector<bool> seen(lat.sampleCount(), false);
        for (int k = 0; k < lat.dims.z; ++k)
            for (int j = 0; j < lat.dims.y; ++j)
                for (int i = 0; i < lat.dims.x; ++i) {
                    const glm::ivec3 idx(i, j, k);
                    const std::size_t l = lat.linearIndex(idx);
                    CAPTURE(i);
                    CAPTURE(j);
                    CAPTURE(k);
                    // The documented layout: (k*ny + j)*nx + i.
                    CHECK(l == std::size_t((k * lat.dims.y + j) * lat.dims.x + i));
                    REQUIRE(l < lat.sampleCount());
                    CHECK(!seen[l]);
                    seen[l] = true;
                    CHECK(lat.indexOf(l) == idx);
                }
        for (std::size_t l = 0; l < lat.sampleCount(); ++l)
            CHECK(lat.linearIndex(lat.indexOf(l)) == l);
    }
}

TEST_CASE("lattice: CC positions are origin + T*(i,j,k)")
{
    const Lattice lat = testLattice(Grid::CC, glm::ivec3(6, 5, 4));
    for (std::size_t l = 0; l < lat.sampleCount(); ++l) {
        const glm::ivec3 idx = lat.indexOf(l);
        const glm::dvec3 p = lat.position(idx);
        CAPTURE(l);
        for (int c = 0; c < 3; ++c)
            CHECK(p[c] == doctest::Approx(lat.origin[c] + lat.spacing[c] * idx[c]).epsilon(1e-14));
        // Lattice coordinates are the index itself.
        const glm::dvec3 q = (p - lat.origin) * lat.latticeScale();
        for (int c = 0; c < 3; ++c)
            CHECK(std::abs(q[c] - idx[c]) < 1e-12);
    }
    CHECK(lat.latticeScale().x == doctest::Approx(1.0 / 0.5));
    CHECK(lat.boundsMin() == lat.origin);
    CHECK(lat.boundsMax() == lat.position(lat.dims - 1));
}

TEST_CASE("lattice: BCC positions follow the stack-of-planes layout")
{
    const Lattice lat = testLattice(Grid::BCC, glm::ivec3(5, 4, 9));
    const glm::dvec3 a = lat.spacing;
    glm::dvec3 lo(1e300), hi(-1e300);
    for (std::size_t l = 0; l < lat.sampleCount(); ++l) {
        const glm::ivec3 idx = lat.indexOf(l);
        const int i = idx.x, j = idx.y, k = idx.z;
        const glm::dvec3 p = lat.position(idx);
        CAPTURE(i);
        CAPTURE(j);
        CAPTURE(k);
        // docs/reference.md#bcc-storage: even k primary at o + a*(i, j, k/2); odd k secondary at
        // o + a*(i+1/2, j+1/2, k/2).
        const double off = (k % 2 == 0) ? 0.0 : 0.5;
        const glm::dvec3 expect = lat.origin + a * glm::dvec3(i + off, j + off, 0.5 * k);
        for (int c = 0; c < 3; ++c)
            CHECK(std::abs(p[c] - expect[c]) < 1e-12);
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);

        // Half-unit lattice coordinates: integers with x = y = z (mod 2), z = k, x>>1 = i, y>>1 = j.
        const glm::dvec3 q = (p - lat.origin) * lat.latticeScale();
        const glm::ivec3 h(int(std::lround(q.x)), int(std::lround(q.y)), int(std::lround(q.z)));
        for (int c = 0; c < 3; ++c)
            CHECK(std::abs(q[c] - h[c]) < 1e-12);
        CHECK(mod2(h.x) == mod2(h.y));
        CHECK(mod2(h.y) == mod2(h.z));
        CHECK(h.z == k);
        CHECK(floorDiv2(h.x) == i);
        CHECK(floorDiv2(h.y) == j);
        // Primary points (even k) are exactly the coset with all coordinates even.
        CHECK((mod2(h.x) == 0) == (k % 2 == 0));
    }
    CHECK(lat.latticeScale().x == doctest::Approx(2.0 / a.x));
    CHECK(lat.latticeScale().z == doctest::Approx(2.0 / a.z));
    // The bounding box is exactly that of the stored samples.
    for (int c = 0; c < 3; ++c) {
        CHECK(lat.boundsMin()[c] == doctest::Approx(lo[c]).epsilon(1e-14));
        CHECK(lat.boundsMax()[c] == doctest::Approx(hi[c]).epsilon(1e-14));
    }
}

TEST_CASE("lattice: ccEquivalentSpacing")
{
    Lattice cc = testLattice(Grid::CC, glm::ivec3(2));
    Lattice bcc = testLattice(Grid::BCC, glm::ivec3(2));
    for (int c = 0; c < 3; ++c) {
        CHECK(cc.ccEquivalentSpacing()[c] == doctest::Approx(cc.spacing[c]).epsilon(1e-15));
        CHECK(bcc.ccEquivalentSpacing()[c] == doctest::Approx(bcc.spacing[c] / std::sqrt(2.0)).epsilon(1e-15));
    }
    // The equivalent BCC of a synthetic resolution maps back to its CC spacing T = 2/N.
    for (int N : {16, 40, 64}) {
        auto l = syntheticLattice(Grid::BCC, N);
        REQUIRE(l.ok());
        CHECK(l->ccEquivalentSpacing().x == doctest::Approx(2.0 / N).epsilon(1e-14));
    }
}

TEST_CASE("synthetic lattice: CC spacing, exact -1 sample and padding")
{
    for (int N : {2, 7, 16, 40, 64, 256}) {
        CAPTURE(N);
        auto r = syntheticLattice(Grid::CC, N);
        REQUIRE(r.ok());
        const Lattice& lat = *r;
        const double T = 2.0 / N;
        const double pad = kSyntheticPadCC * T;
        const int p = int(kSyntheticPadCC);
        CHECK(lat.grid == Grid::CC);
        for (int c = 0; c < 3; ++c)
            CHECK(lat.spacing[c] == doctest::Approx(T).epsilon(1e-15));
        // The sample at -1 + T*i for i = 0 is index p; the domain end +1 is index p + N.
        const glm::dvec3 m1 = lat.position(glm::ivec3(p));
        const glm::dvec3 p1 = lat.position(glm::ivec3(p + N));
        for (int c = 0; c < 3; ++c) {
            CHECK(std::abs(m1[c] + 1.0) < 1e-12);
            CHECK(std::abs(p1[c] - 1.0) < 1e-12);
        }
        // Every sample -1 + T*i, i in [-p, N + p], is stored: the padded box is covered.
        for (int c = 0; c < 3; ++c) {
            CHECK(lat.boundsMin()[c] <= -1.0 - pad + 1e-12);
            CHECK(lat.boundsMax()[c] >= 1.0 + pad - 1e-12);
            CHECK(lat.dims[c] == N + 1 + 2 * p);
        }
    }
}

TEST_CASE("synthetic lattice: BCC cube side, exact -1 primary point and padding")
{
    for (int N : {2, 7, 16, 32, 40, 64, 256}) {
        CAPTURE(N);
        auto r = syntheticLattice(Grid::BCC, N);
        REQUIRE(r.ok());
        const Lattice& lat = *r;
        const double T = 2.0 / N;
        const double a = std::sqrt(2.0) * T;
        const double pad = kSyntheticPadCC * T;
        CHECK(lat.grid == Grid::BCC);
        for (int c = 0; c < 3; ++c)
            CHECK(lat.spacing[c] == doctest::Approx(a).epsilon(1e-14));
        // A primary point sits at (-1,-1,-1): index (i, i, 2i) with i whole cubes of padding.
        const double cubesPad = (-1.0 - lat.origin.x) / a;
        const int ip = int(std::lround(cubesPad));
        CHECK(std::abs(cubesPad - ip) < 1e-9);
        const glm::dvec3 m1 = lat.position(glm::ivec3(ip, ip, 2 * ip));
        for (int c = 0; c < 3; ++c)
            CHECK(std::abs(m1[c] + 1.0) < 1e-12);
        for (int c = 0; c < 3; ++c)
            CHECK(lat.boundsMin()[c] <= -1.0 - pad + 1e-12);
        // Primary points reach 1 + pad on every axis; z's last plane is a primary one.
        CHECK(lat.dims.z % 2 == 1);
        const glm::dvec3 lastPrimary = lat.position(glm::ivec3(lat.dims.x - 1, lat.dims.y - 1, lat.dims.z - 1));
        for (int c = 0; c < 3; ++c)
            CHECK(lastPrimary[c] >= 1.0 + pad - 1e-12);
        // Secondary points reach 1 + pad in x and y.
        const glm::dvec3 lastSecondary = lat.position(glm::ivec3(lat.dims.x - 1, lat.dims.y - 1, lat.dims.z - 2));
        CHECK(lastSecondary.x >= 1.0 + pad - 1e-12);
        CHECK(lastSecondary.y >= 1.0 + pad - 1e-12);
        // Coverage, coset by coset and axis by axis: every lattice point of either coset whose
        // coordinate lies in [-1 - pad, 1 + pad] is stored. (The extreme secondary z planes lie only
        // a*(p - 1/2) beyond the domain, which can be less than pad, but the next secondary plane out
        // lies beyond the padded box, so no secondary point inside it is missing.)
        for (int coset = 0; coset < 2; ++coset)
            for (int c = 0; c < 3; ++c) {
                CAPTURE(coset);
                CAPTURE(c);
                const double off = coset == 0 ? 0.0 : 0.5;
                // Stored index range along this axis for this coset (in cube units m: o + a*(m + off)).
                const int mMax = c < 2 ? lat.dims[c] - 1 : (lat.dims.z - 1 - coset) / 2;
                for (int m = -4; m <= mMax + 4; ++m) {
                    const double x = lat.origin[c] + a * (m + off);
                    const bool inside = x >= -1.0 - pad - 1e-12 && x <= 1.0 + pad + 1e-12;
                    if (inside) {
                        CAPTURE(m);
                        CHECK(m >= 0);
                        CHECK(m <= mMax);
                    }
                }
            }
    }
}

TEST_CASE("synthetic lattice: bad resolutions are errors")
{
    for (int N : {1, 0, -3, 5000}) {
        CAPTURE(N);
        for (Grid g : {Grid::CC, Grid::BCC}) {
            auto l = syntheticLattice(g, N);
            CHECK(!l.ok());
            if (!l.ok())
                CHECK(!l.error().empty());
            auto v = synthMarschnerLobb(g, N);
            CHECK(!v.ok());
        }
    }
    CHECK(!syntheticLattice(Grid::BCC, 16, 0.0).ok());
    CHECK(!syntheticLattice(Grid::BCC, 16, -1.0).ok());
}

TEST_CASE("marschner-lobb: function sanity")
{
    // f(0,0,z) = (1 - sin(pi z/2) + 2 alpha) / (2 (1 + alpha)): 0.6 at the origin, 1 at z = -1, 0.2 at z = 1.
    CHECK(marschnerLobb(glm::dvec3(0.0)) == doctest::Approx(0.6).epsilon(1e-14));
    CHECK(marschnerLobb(glm::dvec3(0.0, 0.0, -1.0)) == doctest::Approx(1.0).epsilon(1e-14));
    CHECK(marschnerLobb(glm::dvec3(0.0, 0.0, 1.0)) == doctest::Approx(0.2).epsilon(1e-14));
    // r = 1: cos(pi r/2) = 0 so rho = 1, same as the axis.
    CHECK(marschnerLobb(glm::dvec3(1.0, 0.0, 0.0)) == doctest::Approx(0.6).epsilon(1e-12));
    CHECK(marschnerLobb(glm::dvec3(0.6, 0.8, 0.0)) == doctest::Approx(0.6).epsilon(1e-12));
    // Radial symmetry in (x, y).
    CHECK(marschnerLobb(glm::dvec3(0.3, 0.4, 0.1)) == doctest::Approx(marschnerLobb(glm::dvec3(0.5, 0.0, 0.1))).epsilon(1e-13));
    std::mt19937_64 rng(12345);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    double lo = 1e9, hi = -1e9;
    for (int n = 0; n < 100000; ++n) {
        const double f = marschnerLobb(glm::dvec3(u(rng), u(rng), u(rng)));
        lo = std::min(lo, f);
        hi = std::max(hi, f);
    }
    MESSAGE("ML range over 1e5 random points: [" << lo << ", " << hi << "]");
    CHECK(lo >= 0.0);
    CHECK(hi <= 1.0);
    CHECK(lo < 0.05); // the range is actually spanned
    CHECK(hi > 0.95);
}

TEST_CASE("synthetic volume: samples equal marschnerLobb(position) in float")
{
    for (Grid g : {Grid::CC, Grid::BCC})
        for (int N : {8, 21}) {
            CAPTURE(gridName(g));
            CAPTURE(N);
            auto r = synthMarschnerLobb(g, N);
            REQUIRE(r.ok());
            const Volume& vol = *r;
            REQUIRE(vol.sampleCount() == vol.lattice.sampleCount());
            CHECK(vol.boxMin == glm::dvec3(-1.0));
            CHECK(vol.boxMax == glm::dvec3(1.0));
            std::size_t bad = 0;
            float lo = 1e30f, hi = -1e30f;
            for (std::size_t l = 0; l < vol.sampleCount(); ++l) {
                const float expect = float(marschnerLobb(vol.lattice.position(vol.lattice.indexOf(l))));
                if (vol.floats()[l] != expect) {
                    if (bad == 0)
                        FAIL_CHECK("sample " << l << " is " << vol.floats()[l] << ", expected " << expect);
                    ++bad;
                }
                lo = std::min(lo, vol.floats()[l]);
                hi = std::max(hi, vol.floats()[l]);
            }
            CHECK(bad == 0);
            CHECK(vol.minValue == lo);
            CHECK(vol.maxValue == hi);
        }
}

namespace {

// Not inlined, so the compiler sees a generic pair of conversions, as in engine code.
[[gnu::noinline]] glm::dvec3 throughFloat(glm::dvec3 q)
{
    return glm::dvec3(glm::vec3(q));
}

} // namespace

TEST_CASE("toolchain: double -> float -> double round trips round to float")
{
    // GCC 12.2 at -O2 folds this round trip away for paired components (SLP vectoriser); the
    // build disables that pass. A failure here means the CPU reference is not IEEE-faithful.
    const glm::dvec3 q(0.1, 0.2, 0.3);
    const glm::dvec3 r = throughFloat(q);
    CHECK(r.x == double(0.1f));
    CHECK(r.y == double(0.2f));
    CHECK(r.z == double(0.3f));
}

TEST_CASE("non-finite samples: rejected naming the first, or replaced by zero, and integer volumes have none")
{
    Volume vol;
    vol.lattice.grid = Grid::CC;
    vol.lattice.dims = glm::ivec3(4, 3, 2);
    vol.allocate(VoxelType::Float32);
    vol.floats()[7] = -std::numeric_limits<float>::infinity(); // index (3, 1, 0)
    vol.floats()[20] = std::numeric_limits<float>::quiet_NaN();
    vol.floats()[2] = 5.0f;
    auto r = treatNonFinite(vol, NonFinite::Reject);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().find("sample 7 (index 3,1,0) is -Inf") != std::string::npos);
    CHECK(std::isinf(vol.floats()[7])); // refused, not changed
    auto z = treatNonFinite(vol, NonFinite::Zero);
    REQUIRE(z.ok());
    CHECK(*z == 2);
    CHECK(vol.floats()[7] == 0.0f);
    CHECK(vol.floats()[20] == 0.0f);
    CHECK(vol.maxValue == 5.0f);
    CHECK(treatNonFinite(vol, NonFinite::Reject).ok());
    Volume u8;
    u8.lattice = vol.lattice;
    u8.allocate(VoxelType::UInt8);
    auto n = treatNonFinite(u8, NonFinite::Reject);
    REQUIRE(n.ok());
    CHECK(*n == 0);
}
