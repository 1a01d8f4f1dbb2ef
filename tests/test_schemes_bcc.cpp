// test_schemes_bcc.cpp - BCC geometry behind the oracles and schemes of test_schemes.cpp: the
// enumerated tetrahedra are the Delaunay tetrahedralization, barycentric interpolation is the
// linear box spline (docs/reference.md#scheme-identities), and on a plane the sheared scheme equals the planes'
// bilinear interpolation (paper section 3.4). Tolerances: scheme_oracles.hpp.
#include <doctest/doctest.h>

#include "scheme_oracles.hpp"

using namespace bccray;
using namespace bccray::scheme_oracles;

TEST_CASE("schemes bcc: the oracle tetrahedra are Delaunay (shape and volume and empty circumspheres)")
{
    const Volume& vol = volumeFor(Grid::BCC);
    std::mt19937_64 rng(71);
    int tets = 0, bad = 0;
    for (int n = 0; n < 40; ++n)
        for (const Tet& t : tetsNear(randomPoint(vol.lattice, rng, 0.0))) {
            ++tets;
            // A primary edge and a secondary edge of length 2, the other four sqrt 3.
            int two = 0, three = 0;
            for (int i = 0; i < 4; ++i)
                for (int j = i + 1; j < 4; ++j) {
                    const glm::ivec3 d = t[std::size_t(i)] - t[std::size_t(j)];
                    const int d2 = idot(d, d);
                    two += d2 == 4 ? 1 : 0;
                    three += d2 == 3 ? 1 : 0;
                }
            bool ok = two == 2 && three == 4 && isPrimary(t[0]) && isPrimary(t[1]) && !isPrimary(t[2]) &&
                      !isPrimary(t[3]) && isBCC(t[2]) && isBCC(t[3]);
            // Volume 2/3: 12 tetrahedra per primary point fill its cube of volume 8.
            const glm::dvec3 v0(t[0]), a = glm::dvec3(t[1]) - v0, b = glm::dvec3(t[2]) - v0, e = glm::dvec3(t[3]) - v0;
            const double D = det3(a, b, e);
            ok = ok && std::abs(std::abs(D) / 6.0 - 2.0 / 3.0) < 1e-12;
            // Delaunay: no other lattice point on or inside the circumsphere.
            const glm::dvec3 centre = v0 + (glm::dot(a, a) * glm::cross(b, e) + glm::dot(b, b) * glm::cross(e, a) +
                                            glm::dot(e, e) * glm::cross(a, b)) /
                                               (2.0 * D);
            const double r2 = glm::dot(centre - v0, centre - v0);
            const glm::ivec3 c(glm::floor(centre));
            for (int dz = -3; dz <= 3; ++dz)
                for (int dy = -3; dy <= 3; ++dy)
                    for (int dx = -3; dx <= 3; ++dx) {
                        const glm::ivec3 p = c + glm::ivec3(dx, dy, dz);
                        const bool vertex = std::find(t.begin(), t.end(), p) != t.end();
                        const double d2 = glm::dot(glm::dvec3(p) - centre, glm::dvec3(p) - centre);
                        if (isBCC(p) && (vertex ? std::abs(d2 - r2) > 1e-9 : d2 <= r2 + 1e-9))
                            ok = false;
                    }
            if (!ok && bad++ < 5)
                CHECK_MESSAGE(false, "tetrahedron " << str(glm::dvec3(t[0])) << " " << str(glm::dvec3(t[1])) << " "
                                                    << str(glm::dvec3(t[2])) << " " << str(glm::dvec3(t[3])));
        }
    CHECK(bad == 0);
    MESSAGE(tets << " enumerated tetrahedra: edges 2, 2, sqrt3 x4, volume 2/3, empty circumspheres");
}

TEST_CASE("schemes bcc: on a plane sheared trilinear equals bilinear in that plane")
{
    // Paper section 3.4: with the stack axis A as shear axis, a sheared cell's face q_A = m is the
    // plane's bilinear cell, for every shear orientation. At dyadic points the sheared coordinates
    // (q_B - s_B q_A)/2 are exact, so each side is within kLerpTol*M of the exact value; at general
    // float points q_B - s_B q_A rounds by <= 2^-24 * 2 max|q|, which moves the sheared value by
    // <= slope L per unit of (q_B - s_B q_A)/2: 2 * 2^-24 * max|q| * L for two coordinates, doubled.
    const Volume& vol = volumeFor(Grid::BCC);
    const double M = maxAbs(vol), L = double(vol.maxValue) - double(vol.minValue);
    for (int A = 0; A < 3; ++A) {
        const Case c{"bcc bilinear", Scheme::BCCBilinear, Grid::BCC, Kind::Slices, A};
        CAPTURE(A);
        std::mt19937_64 rng(33);
        int fails = 0, tested = 0;
        double worst = 0.0, worstDyadic = 0.0;
        for (int n = 0; n < 10000; ++n) {
            const bool dyadicPoint = n % 2 == 0;
            glm::dvec3 q = randomPoint(vol.lattice, rng, dyadicPoint ? kDyadic : 0.0);
            q[A] = std::round(q[A]);
            const double qmax = std::max({q.x, q.y, q.z});
            const double tol = 2.0 * kLerpTol * M + (dyadicPoint ? 0.0 : 4.0 * kEps24 * qmax * L);
            const double onPlane = recon(vol, c, q);
            for (int sb : {1, -1})
                for (int sc : {1, -1}) {
                    const double sheared =
                        double(reconstructAtLattice(vol, Scheme::BCCSheared, glm::vec3(q), ShearFrame{A, sb, sc}));
                    const double d = std::abs(onPlane - sheared);
                    double& w = dyadicPoint ? worstDyadic : worst;
                    w = std::max(w, d / M);
                    ++tested;
                    if (d > tol && fails++ < 5)
                        CHECK_MESSAGE(false, str(q) << " signs " << sb << ", " << sc << ": planes " << onPlane
                                                    << ", sheared " << sheared);
                }
        }
        CHECK(fails == 0);
        CHECK(worstDyadic == 0.0); // measured: bit-identical (the same lerps in the same order)
        MESSAGE("stack axis " << A << ": " << tested << " on-plane comparisons with bcc sheared (4 orientations), "
                              << "max |difference| / max|sample|: dyadic points " << worstDyadic << ", float points "
                              << worst);
    }
}

namespace {

// The box spline's cell of q: floor((q_a +- q_b) / 2) for the six knot-plane families.
std::array<int, 6> boxSplineCell(glm::dvec3 q, bool& onKnot)
{
    std::array<int, 6> key{};
    onKnot = false;
    int n = 0;
    for (int a = 0; a < 3; ++a)
        for (int s : {-1, 1}) {
            const double v = (q[a] + s * q[(a + 1) % 3]) / 2.0;
            onKnot = onKnot || v == std::floor(v);
            key[std::size_t(n++)] = int(std::floor(v));
        }
    return key;
}

} // namespace

TEST_CASE("schemes bcc: barycentric is linear in every cell of the knot planes x+-y and x+-z and y+-z in 2Z")
{
    const Case c{"bcc barycentric", Scheme::BCCBarycentric, Grid::BCC, Kind::Barycentric};
    const Volume& vol = volumeFor(c.grid);
    const double M = maxAbs(vol);
    // Three evaluations, each within kLerpTol*M of the exact value.
    const double tol = 2.0 * kLerpTol * M;
    std::mt19937_64 rng(41);
    std::uniform_real_distribution<double> off(-0.25, 0.25);
    int same = 0, crossOctant = 0, fails = 0, across = 0, acrossKinked = 0;
    double worst = 0.0;
    while (same < 10000) {
        // Dyadic endpoints, so that their midpoint is exact in float too.
        const glm::dvec3 q1 = randomPoint(vol.lattice, rng);
        const glm::dvec3 q2 = q1 + glm::dvec3(dyadic(off(rng)), dyadic(off(rng)), dyadic(off(rng)));
        const glm::dvec3 mid = 0.5 * (q1 + q2);
        bool k1 = false, k2 = false;
        const bool sameCell = boxSplineCell(q1, k1) == boxSplineCell(q2, k2);
        if (k1 || k2)
            continue;
        const double dev = std::abs(recon(vol, c, mid) - 0.5 * (recon(vol, c, q1) + recon(vol, c, q2)));
        if (!sameCell) {
            ++across;
            acrossKinked += dev > 1e-3 ? 1 : 0;
            continue;
        }
        ++same;
        worst = std::max(worst, dev / M);
        // Pairs on both sides of an octant boundary or primary cube face (an integer coordinate),
        // where the scheme's case split changes, inside one box-spline cell.
        crossOctant += glm::any(glm::notEqual(glm::floor(q1), glm::floor(q2))) ? 1 : 0;
        if (dev > tol && fails++ < 5)
            CHECK_MESSAGE(false, str(q1) << " - " << str(q2) << ": midpoint off the mean by " << dev);
    }
    CHECK(fails == 0);
    CHECK(crossOctant > 2000); // measured 3487
    // Control: across knot planes the function bends, mostly visibly (random samples).
    CHECK(acrossKinked > across / 2);
    MESSAGE("box spline linearity: " << same << " same-cell pairs (" << crossOctant
                                     << " across an octant boundary), max |f(mid) - mean| / max|sample| " << worst
                                     << "; control: " << acrossKinked << " of " << across
                                     << " pairs across a knot plane deviate by > 1e-3");
}
