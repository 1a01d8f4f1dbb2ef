// test_schemes.cpp - the paper's other schemes (Theussl et al. 2003, sections 3.1-3.3) against the
// brute-force oracles of scheme_oracles.hpp (tolerances explained there): CC nearest and slices
// (bilinear, bilinear-mid), BCC nearest, planes (bilinear, bilinear-mid), fitted-cube trilinear and
// barycentric, through bccray::reconstructAtLattice. CC trilinear and BCC sheared are
// test_kernels.cpp's; BCC-specific geometry (Delaunay tetrahedra, box spline, planes vs sheared) is
// in test_schemes_bcc.cpp.
#include <doctest/doctest.h>

#include "scheme_oracles.hpp"

using namespace bccray;
using namespace bccray::scheme_oracles;

TEST_CASE("schemes: exact at every interior lattice point")
{
    for (const Case& c : allCases()) {
        const Volume& vol = volumeFor(c.grid);
        const glm::ivec3 hi(extent(vol.lattice));
        INFO(c.name);
        int tested = 0, wrong = 0;
        // Interior: 2 lattice units from the border, so that nothing the scheme reads is clamped.
        for (int z = 2; z <= hi.z - 2; ++z)
            for (int y = 2; y <= hi.y - 2; ++y)
                for (int x = 2; x <= hi.x - 2; ++x) {
                    const glm::ivec3 h(x, y, z);
                    if (c.grid == Grid::BCC && !isBCC(h))
                        continue;
                    ++tested;
                    const double want = at(vol, h), got = recon(vol, c, glm::dvec3(h));
                    if (got != want && wrong++ < 5) {
                        INFO("q = " << str(glm::dvec3(h)) << ": got " << got << ", sample " << want);
                        CHECK(got == want);
                    }
                }
        CHECK(wrong == 0);
        CHECK(tested > int(vol.sampleCount()) / 4);
    }
}

TEST_CASE("schemes: nearest neighbour against every candidate lattice point")
{
    for (const Case& c : allCases()) {
        if (c.kind != Kind::Nearest)
            continue;
        const Volume& vol = volumeFor(c.grid);
        const bool bcc = c.grid == Grid::BCC;
        INFO(c.name);
        std::vector<float> sorted(vol.floats());
        std::sort(sorted.begin(), sorted.end());
        gUnstored = 0;
        auto pts = randomPoints(vol.lattice, 10000, 0.0, 11);
        const auto adv = adversarialPoints(vol, c, 12);
        pts.insert(pts.end(), adv.begin(), adv.end());
        int fails = 0, notSample = 0, nearTies = 0, nearOther = 0;
        int ties = 0, tiesMixed = 0, tiesDecidable = 0, tiesMixedDecidable = 0, ruleFails = 0, roundingPicked = 0;
        for (const glm::dvec3& q : pts) {
            const double got = recon(vol, c, q);
            if (!std::binary_search(sorted.begin(), sorted.end(), float(got)) && notSample++ < 5)
                CHECK_MESSAGE(false, "value " << got << " at " << str(q) << " is no stored sample");
            const Oracle o = oracleNearest(vol, q);
            if (o.gap < kTie) {
                // Exact tie: skipped for agreement. The value names the winner (the samples are
                // distinct random floats), which must be a tied point. The rule - BCC: primary over
                // secondary; within a coset, and on CC: round half up on every axis - is decidable on
                // CC everywhere (floor(q + 1/2), no distances) and on BCC at coarse points, where the
                // float squared distances are exact; elsewhere their rounding may pick either.
                ++ties;
                std::vector<glm::ivec3> tied;
                for (const auto& [d, h] : o.close)
                    if (d - o.close[0].first < kTie)
                        tied.push_back(h);
                const auto won =
                    std::find_if(tied.begin(), tied.end(), [&](glm::ivec3 h) { return at(vol, h) == got; });
                if (won == tied.end()) {
                    if (fails++ < 5)
                        CHECK_MESSAGE(false, "tie at " << str(q) << ": value " << got << " is no tied point");
                    continue;
                }
                const bool anyPrimary = std::any_of(tied.begin(), tied.end(), isPrimary);
                const bool mixed = bcc && anyPrimary && !std::all_of(tied.begin(), tied.end(), isPrimary);
                bool rule = !(bcc && anyPrimary && !isPrimary(*won));
                for (const glm::ivec3& h : tied)
                    if (isPrimary(h) == isPrimary(*won))
                        rule = rule && h.x <= won->x && h.y <= won->y && h.z <= won->z;
                const bool decidable = !bcc || glm::all(glm::equal(glm::round(q * kCoarse), q * kCoarse));
                tiesMixed += mixed ? 1 : 0;
                tiesDecidable += decidable ? 1 : 0;
                tiesMixedDecidable += mixed && decidable ? 1 : 0;
                roundingPicked += !decidable && !rule ? 1 : 0;
                if (decidable && !rule && ruleFails++ < 5)
                    CHECK_MESSAGE(false, "tie at " << str(q) << " (" << tied.size() << " points) won by "
                                                   << str(glm::dvec3(*won)));
                continue;
            }
            if (o.gap < kNearTie) {
                // Within the float rounding of the scheme's squared distances: either may win.
                ++nearTies;
                bool any = false;
                for (const auto& [d, h] : o.close)
                    any = any || at(vol, h) == got;
                nearOther += got != o.value ? 1 : 0;
                if (!any && fails++ < 5)
                    CHECK_MESSAGE(false, "near tie at " << str(q) << ": value " << got << " is no close candidate");
                continue;
            }
            if (got != o.value && fails++ < 5)
                CHECK_MESSAGE(false, "q = " << str(q) << ": got " << got << ", nearest "
                                            << str(glm::dvec3(o.close[0].second)) << " holds " << o.value << " (gap "
                                            << o.gap << ")");
        }
        CHECK(fails == 0);
        CHECK(notSample == 0);
        CHECK(ruleFails == 0);
        CHECK(gUnstored == 0);
        // The adversarial points reach the Voronoi faces, edges and corners (measured: CC 6126 ties;
        // BCC 249 decidable, 172 of them primary-secondary).
        CHECK(tiesDecidable > (bcc ? 150 : 1000));
        CHECK(tiesMixedDecidable >= (bcc ? 100 : 0));
        MESSAGE(c.name << ": " << pts.size() << " points (" << adv.size() << " adversarial): exact ties skipped "
                       << ties << " (primary-secondary " << tiesMixed << "); tie rule checked at " << tiesDecidable
                       << " (primary-secondary " << tiesMixedDecidable << "), broken " << ruleFails
                       << "; elsewhere float rounding picked against the rule " << roundingPicked
                       << " times; near ties (gap < " << kNearTie << ") " << nearTies << ", won by the second best "
                       << nearOther);
    }
}

TEST_CASE("schemes: continuous schemes against their oracles")
{
    for (const Case& c : allCases()) {
        if (c.kind == Kind::Nearest)
            continue;
        const Volume& vol = volumeFor(c.grid);
        const double M = maxAbs(vol), tol = kLerpTol * M;
        INFO(c.name);
        gUnstored = 0;
        double worstRandom = 0.0, worstAdv = 0.0, maxSpread = 0.0;
        int fails = 0, structure = 0, notEight = 0, notOne = 0, maxContaining = 0, midDiffers = 0;
        double worstTrilinear = 0.0;
        // The plane schemes' twin: bilinear and bilinear-mid share one reconstruction function.
        const Scheme twin = c.scheme == Scheme::CCBilinear      ? Scheme::CCBilinearMid
                            : c.scheme == Scheme::CCBilinearMid ? Scheme::CCBilinear
                            : c.scheme == Scheme::BCCBilinear   ? Scheme::BCCBilinearMid
                                                                : Scheme::BCCBilinear;
        const auto compare = [&](glm::dvec3 q, bool generic, double& worst) {
            const double got = recon(vol, c, q);
            if (c.kind == Kind::Slices) {
                const glm::vec3 qf(q);
                if (got != double(reconstructAtLattice(vol, twin, qf, ShearFrame{c.axis, 1, 1})) && midDiffers++ < 5)
                    CHECK_MESSAGE(false, str(q) << ": bilinear and bilinear-mid differ");
                if (c.grid == Grid::CC) {
                    // Slices are trilinear with the axes in another order; each within kLerpTol*M.
                    const double d = std::abs(got - double(reconstructAtLattice(vol, Scheme::CCTrilinear, qf)));
                    worstTrilinear = std::max(worstTrilinear, d / M);
                    if (d > 2.0 * tol && fails++ < 5)
                        CHECK_MESSAGE(false, str(q) << ": slices " << got << " vs cc trilinear, difference " << d);
                }
            }
            const Oracle o = oracle(vol, c, q);
            if (!o.structure.empty() && structure++ < 5)
                CHECK_MESSAGE(false, "oracle construction at " << str(q) << ": " << o.structure);
            if (c.kind == Kind::Fitted && o.distinct != 8 && notEight++ < 5)
                CHECK_MESSAGE(false, "fitted cube at " << str(q) << " uses " << o.distinct << " samples");
            if (c.kind == Kind::Barycentric) {
                // Tiling: a generic point lies in exactly one tetrahedron; on shared faces all agree.
                if (generic && o.containing != 1 && notOne++ < 5)
                    CHECK_MESSAGE(false, str(q) << " lies in " << o.containing << " tetrahedra");
                maxContaining = std::max(maxContaining, o.containing);
                maxSpread = std::max(maxSpread, o.spread);
            }
            const double err = std::abs(got - o.value);
            worst = std::max(worst, err / M);
            if (err > tol && fails++ < 5)
                CHECK_MESSAGE(false, "q = " << str(q) << ": oracle " << o.value << ", error " << err << " > " << tol);
        };
        for (const glm::dvec3& q : randomPoints(vol.lattice, 10000, 0.0, 21))
            compare(q, true, worstRandom);
        const auto adv = adversarialPoints(vol, c, 22);
        for (const glm::dvec3& q : adv)
            compare(q, false, worstAdv);
        CHECK(fails == 0);
        CHECK(structure == 0);
        CHECK(notEight == 0);
        CHECK(notOne == 0);
        CHECK(maxSpread < 1e-12); // double rounding only: barycentric interpolation is continuous
        CHECK(midDiffers == 0);
        CHECK(gUnstored == 0);
        std::ostringstream extra;
        if (c.kind == Kind::Barycentric)
            extra << "; at most " << maxContaining << " tetrahedra share a point";
        if (c.kind == Kind::Slices)
            extra << "; bilinear == bilinear-mid everywhere";
        if (c.kind == Kind::Slices && c.grid == Grid::CC)
            extra << "; max |slices - cc trilinear| / max|sample| " << worstTrilinear;
        MESSAGE(c.name << ": max |scheme - oracle| / max|sample|: 10^4 random " << worstRandom << ", " << adv.size()
                       << " adversarial " << worstAdv << extra.str());
    }
}

TEST_CASE("schemes: linear precision")
{
    // f = c0 + g.h with dyadic c0, g: every sample is exact in float.
    const double c0 = 1.0;
    const glm::dvec3 g(0.0625, -0.03125, 0.046875);
    for (const Case& c : allCases()) {
        INFO(c.name);
        if (c.kind == Kind::Nearest) {
            MESSAGE(c.name << ": skipped, nearest neighbour is piecewise constant (not linear-precise)");
            continue;
        }
        Volume vol = volumeFor(c.grid);
        const glm::ivec3 hi(extent(vol.lattice));
        for (int z = 0; z <= hi.z; ++z)
            for (int y = 0; y <= hi.y; ++y)
                for (int x = 0; x <= hi.x; ++x) {
                    const glm::ivec3 h(x, y, z);
                    if (c.grid == Grid::CC || isBCC(h)) {
                        const glm::ivec3 i = c.grid == Grid::CC ? h : glm::ivec3(x >> 1, y >> 1, z);
                        vol.floats()[(std::size_t(i.z) * std::size_t(vol.lattice.dims.y) + std::size_t(i.y)) *
                                     std::size_t(vol.lattice.dims.x) +
                                 std::size_t(i.x)] = float(c0 + glm::dot(g, glm::dvec3(h)));
                    }
                }
        vol.updateRange();
        const double M = maxAbs(vol), tol = kLerpTol * M;
        auto pts = randomPoints(vol.lattice, 10000, 0.0, 51);
        const auto adv = adversarialPoints(vol, c, 52);
        pts.insert(pts.end(), adv.begin(), adv.end());
        double worst = 0.0;
        int fails = 0;
        for (const glm::dvec3& q : pts) {
            const double err = std::abs(recon(vol, c, q) - (c0 + glm::dot(g, q)));
            worst = std::max(worst, err);
            if (err > tol && fails++ < 5)
                CHECK_MESSAGE(false, str(q) << ": error " << err << " > " << tol);
        }
        CHECK(fails == 0);
        MESSAGE(c.name << ": linear precision at " << pts.size() << " points, max |error| " << worst << " (M = " << M
                       << ", tolerance " << tol << ")");
    }
}

TEST_CASE("schemes: continuity across faces")
{
    for (const Case& c : allCases()) {
        const Volume& vol = volumeFor(c.grid);
        const double M = maxAbs(vol), L = double(vol.maxValue) - double(vol.minValue);
        INFO(c.name);
        std::mt19937_64 rng(61);
        double worst = 0.0;
        int fails = 0, tested = 0;
        for (const Face& f : facesFor(c))
            for (int n = 0; n < 1000; ++n) {
                const glm::dvec3 q = snap(randomPoint(vol.lattice, rng), f);
                const glm::dvec3 dq = kFaceEps * glm::dvec3(f.n);
                const double jump = std::abs(recon(vol, c, q + dq) - recon(vol, c, q - dq));
                // Slope bound: every continuous scheme here has |df/dq_a| <= L (trilinear and plane
                // interpolation of samples or of means of samples, cell side >= 1; barycentric weights
                // change by 1/2 per unit, summing to <= 1 on either sign); with a factor 2 margin.
                const double bound = 2.0 * L * (std::abs(dq.x) + std::abs(dq.y) + std::abs(dq.z)) + 2.0 * kLerpTol * M;
                ++tested;
                worst = std::max(worst, jump / bound);
                if (c.kind != Kind::Nearest && jump > bound && fails++ < 5)
                    CHECK_MESSAGE(false, "face n = " << str(glm::dvec3(f.n)) << " at " << str(q) << ": jump " << jump
                                                     << " > " << bound);
            }
        CHECK(fails == 0);
        CHECK(tested >= 3000);
        if (c.kind == Kind::Nearest) {
            // Discontinuous by design (its values are stored samples: see the nearest test). As a
            // control for this test, the jumps across its Voronoi faces must show.
            CHECK(worst > 100.0);
            MESSAGE(c.name << ": discontinuous by design; max jump across Voronoi faces / slope bound " << worst);
        } else {
            MESSAGE(c.name << ": " << tested << " face points, max |f(q+eps n) - f(q-eps n)| / bound " << worst);
        }
    }
}

TEST_CASE("schemes: convergence on Marschner-Lobb")
{
    // RMS and max error against marschnerLobb() at 10^4 uniform points of [-1,1]^3, world -> lattice
    // in double with the lattice's origin and latticeScale(); the synthetic lattices are padded, so
    // no scheme reaches their border.
    std::mt19937_64 rng(31337);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<glm::dvec3> pts(10000);
    for (auto& p : pts)
        p = glm::dvec3(u(rng), u(rng), u(rng));
    std::vector<double> exact;
    for (const auto& p : pts)
        exact.push_back(marschnerLobb(p));
    std::vector<Case> cases;
    for (const Case& c : allCases())
        if (c.scheme != Scheme::CCBilinearMid && c.scheme != Scheme::BCCBilinearMid) // same function as bilinear
            cases.push_back(c);
    std::vector<std::array<double, 3>> rms(cases.size()), mx(cases.size());
    const int resolutions[3] = {32, 64, 128};
    for (std::size_t r = 0; r < 3; ++r)
        for (Grid g : {Grid::CC, Grid::BCC}) {
            auto vol = synthMarschnerLobb(g, resolutions[r]);
            REQUIRE(vol.ok());
            for (std::size_t k = 0; k < cases.size(); ++k) {
                if (cases[k].grid != g)
                    continue;
                double s = 0.0, m = 0.0;
                for (std::size_t i = 0; i < pts.size(); ++i) {
                    const glm::dvec3 q = (pts[i] - vol->lattice.origin) * vol->lattice.latticeScale();
                    const double d = recon(*vol, cases[k], q) - exact[i];
                    s += d * d;
                    m = std::max(m, std::abs(d));
                }
                rms[k][r] = std::sqrt(s / double(pts.size()));
                mx[k][r] = m;
            }
        }
    for (std::size_t k = 0; k < cases.size(); ++k) {
        const Case& c = cases[k];
        INFO(c.name);
        const double r1 = rms[k][0] / rms[k][1], r2 = rms[k][1] / rms[k][2];
        MESSAGE(c.name << ": RMS N=32 " << rms[k][0] << ", N=64 " << rms[k][1] << ", N=128 " << rms[k][2] << "; ratios "
                       << r1 << ", " << r2 << " (max " << mx[k][0] << " -> " << mx[k][1] << " -> " << mx[k][2] << ")");
        CHECK(rms[k][1] < rms[k][0]);
        CHECK(rms[k][2] < rms[k][1]);
        if (c.kind == Kind::Nearest) {
            // First order: the error halves per doubling (measured 1.80-2.03).
            CHECK(r1 > 1.5);
            CHECK(r2 > 1.5);
            CHECK(r2 < 2.6);
        } else {
            // Second order (4 per doubling asymptotically), but ML with f_M = 6 is not asymptotic at
            // N = 32: measured 2.33 (bcc planes along z) to 3.11 from 32 to 64, 3.45 to 3.81 from 64 to 128.
            CHECK(r1 > 2.0);
            CHECK(r2 > 3.0);
        }
    }
}
