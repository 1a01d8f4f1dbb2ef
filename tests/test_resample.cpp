// test_resample.cpp - CC -> BCC resampling (engine/resample.hpp): the paper's dimension rule
// (docs/reference.md#equivalent-resolution), interpolation, polynomial precision of each filter, the Marschner-Lobb
// resampling error (docs/reference.md#marschner-lobb), voxel-type conversion and bad input.
//
// Polynomial precision, from the theory: trilinear reproduces degree 1; Catmull-Rom (Keys' cubic,
// a = -1/2) reproduces degree 2 but not 3; cubic B-spline interpolation reproduces degree 3 where
// the mirror boundary of its prefilter has decayed (|z|^d, z = sqrt3 - 2, d samples from the border).
// The negative checks ("does not reproduce") make sure the test data can tell the degrees apart.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "resample.hpp"
#include "volume.hpp"

using namespace bccray;

namespace {

const double kSqrt2 = std::sqrt(2.0);

Lattice ccLattice(glm::ivec3 dims, glm::dvec3 origin = glm::dvec3(0.0), glm::dvec3 spacing = glm::dvec3(1.0))
{
    Lattice lat;
    lat.grid = Grid::CC;
    lat.dims = dims;
    lat.origin = origin;
    lat.spacing = spacing;
    return lat;
}

Volume sampled(const Lattice& lat, const std::function<double(glm::dvec3)>& f)
{
    Volume vol;
    vol.lattice = lat;
    vol.boxMin = lat.boundsMin();
    vol.boxMax = lat.boundsMax();
    auto& v = vol.samples.emplace<std::vector<float>>(lat.sampleCount());
    for (std::size_t i = 0; i < v.size(); ++i)
        v[i] = float(f(lat.position(lat.indexOf(i))));
    vol.updateRange();
    return vol;
}

// Max |resampled - f| over target samples at least `margin` CC samples inside the CC sample box.
double interiorError(const Volume& out, const Lattice& cc, double margin, const std::function<double(glm::dvec3)>& f,
                     std::size_t* points = nullptr)
{
    double err = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < out.sampleCount(); ++i) {
        const glm::dvec3 p = out.lattice.position(out.lattice.indexOf(i));
        const glm::dvec3 u = (p - cc.origin) / cc.spacing;
        if (glm::any(glm::lessThan(u, glm::dvec3(margin))) ||
            glm::any(glm::greaterThan(u, glm::dvec3(cc.dims - 1) - margin)))
            continue;
        err = std::max(err, std::abs(out.value(i) - f(p)));
        ++n;
    }
    if (points)
        *points = n;
    return err;
}

std::string fmt(double v)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3e", v);
    return buf;
}

} // namespace

TEST_CASE("resample: filter names round trip")
{
    CHECK(resampleFilterName(ResampleFilter::Linear) == "linear");
    CHECK(resampleFilterName(ResampleFilter::CatmullRom) == "catmull-rom");
    CHECK(resampleFilterName(ResampleFilter::CubicBSpline) == "bspline3");
    for (ResampleFilter f : kResampleFilters)
        CHECK(resampleFilterFromName(resampleFilterName(f)) == f);
    CHECK(!resampleFilterFromName("cubic").has_value());
}

TEST_CASE("resample: BCC dimensions by the paper's rule")
{
    struct Row
    {
        int n;
        glm::ivec3 bcc;
    };
    // The paper's Table 1 (docs/reference.md#equivalent-resolution) for 64 and 256; 41/sqrt2 = 28.99, sqrt2*41 = 57.98.
    for (Row r : {Row{64, {45, 45, 90}}, Row{41, {28, 28, 57}}, Row{256, {181, 181, 362}}}) {
        CAPTURE(r.n);
        const Lattice cc = ccLattice(glm::ivec3(r.n), glm::dvec3(-1.0, 2.0, 0.5), glm::dvec3(0.25));
        auto b = bccLatticeFor(cc);
        REQUIRE(b.ok());
        CHECK(b->grid == Grid::BCC);
        CHECK(b->dims == r.bcc);
        CHECK(b->dims.x == int(std::floor(r.n / kSqrt2)));
        CHECK(b->dims.z == int(std::floor(kSqrt2 * r.n)));
        CHECK(b->origin == cc.origin);
        CHECK(b->spacing.x == doctest::Approx(kSqrt2 * 0.25).epsilon(1e-15));
        // Sample ratio 1/sqrt2 less what the floors take: (fx/(N/sqrt2))^2 * (fz/(sqrt2 N)) of it.
        const double ratio = double(b->sampleCount()) / double(cc.sampleCount());
        const double n = r.n;
        const double lower = (1.0 - kSqrt2 / n) * (1.0 - kSqrt2 / n) * (1.0 - 1.0 / (kSqrt2 * n)) / kSqrt2;
        CHECK(ratio <= 1.0 / kSqrt2);
        CHECK(ratio >= lower);
        MESSAGE(r.n, "^3 -> ", b->dims.x, "x", b->dims.y, "x", b->dims.z, ", sample ratio ", ratio);
        // The extent: the BCC samples end within 0.29 T of the CC ones (floor(N/sqrt2) <= N/sqrt2).
        const glm::dvec3 over = (b->boundsMax() - cc.boundsMax()) / cc.spacing;
        CHECK(over.x <= 1.0 - 1.0 / kSqrt2 + 1e-12);
        CHECK(over.z <= 1.0 - 1.0 / kSqrt2 + 1e-12);
        CHECK(over.x > -kSqrt2);
        CHECK(over.z > -kSqrt2);
    }
    SUBCASE("anisotropic data, the paper's 256x256x161")
    {
        const glm::dvec3 T(0.5, 0.75, 1.25);
        auto b = bccLatticeFor(ccLattice(glm::ivec3(256, 256, 161), glm::dvec3(0.0), T));
        REQUIRE(b.ok());
        CHECK(b->dims == glm::ivec3(181, 181, 227));
        for (int a = 0; a < 3; ++a)
            CHECK(b->spacing[a] == doctest::Approx(kSqrt2 * T[a]).epsilon(1e-15));
    }
}

TEST_CASE("resample: onto the same CC lattice every filter reproduces the samples")
{
    // Lines shorter than the prefilter's horizon (28: exact mirrored initial sum) and longer
    // (truncated sum), and axes of 2 and 1 samples.
    const Lattice lattices[] = {
        ccLattice(glm::ivec3(13, 11, 9), glm::dvec3(-0.3, 0.1, 2.0), glm::dvec3(0.1, 0.07, 0.13)),
        ccLattice(glm::ivec3(40, 2, 1), glm::dvec3(1.0, 0.0, 0.0), glm::dvec3(0.05, 0.5, 1.0)),
    };
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    for (const Lattice& cc : lattices) {
        CAPTURE(cc.dims.x);
        // Smooth data, and white noise in [0, 1] (B-spline coefficients of noise are the largest).
        const Volume smooth =
            sampled(cc, [](glm::dvec3 p) { return std::sin(3.0 * p.x) * std::cos(2.0 * p.y) + p.z; });
        const Volume noise = sampled(cc, [&](glm::dvec3) { return uni(rng); });
        for (const Volume* in : {&smooth, &noise}) {
            double scale = 0.0;
            for (std::size_t i = 0; i < in->sampleCount(); ++i)
                scale = std::max(scale, std::abs(in->value(i)));
            for (ResampleFilter f : kResampleFilters) {
                CAPTURE(resampleFilterName(f));
                auto out = resample(*in, cc, f);
                REQUIRE(out.ok());
                REQUIRE(out->type() == VoxelType::Float32);
                double err = 0.0;
                for (std::size_t i = 0; i < in->sampleCount(); ++i)
                    err = std::max(err, std::abs(out->value(i) - in->value(i)));
                MESSAGE(std::string(in == &smooth ? "smooth" : "noise"), " ", resampleFilterName(f),
                        ": max rel. error ", fmt(err / scale));
                CHECK(err <= 1e-6 * scale);
            }
        }
    }
}

TEST_CASE("resample: polynomial precision at interior BCC points")
{
    // Anisotropic CC lattice over [-2, 2]^3 (T about 0.09: coarse enough that the next degree up
    // shows above the tolerance); values up to about 60.
    const Lattice cc =
        ccLattice(glm::ivec3(48, 52, 44), glm::dvec3(-2.0), glm::dvec3(4.0 / 47, 4.0 / 51, 4.0 / 43));
    auto target = bccLatticeFor(cc);
    REQUIRE(target.ok());
    auto linear = [](glm::dvec3 p) { return 0.5 + 0.3 * p.x - 0.2 * p.y + 0.4 * p.z; };
    auto quadratic = [&](glm::dvec3 p) {
        return linear(p) + 0.5 * p.x * p.x - 0.3 * p.x * p.y + 0.4 * p.y * p.z + 0.6 * p.z * p.z;
    };
    // Catmull-Rom, a tensor product, reproduces every monomial of degree <= 2 per axis (xyz, y^2 z
    // too); only x^3 and z^3 show: in 1D its error on x^3 is T^3 t(1-t)(1-2t), up to 0.096 T^3,
    // here 4.7e-4 in all.
    auto cubic = [&](glm::dvec3 p) {
        return quadratic(p) + 4.0 * p.x * p.x * p.x - 0.7 * p.x * p.y * p.z + 0.5 * p.y * p.y * p.z -
               3.0 * p.z * p.z * p.z;
    };
    struct Poly
    {
        std::string name;
        std::function<double(glm::dvec3)> f;
    };
    const Poly polys[] = {{"linear", linear}, {"quadratic", quadratic}, {"cubic", cubic}};
    // Margins in CC samples: every tap inside (1), or the B-spline mirror boundary decayed (12).
    auto margin = [](ResampleFilter f) { return f == ResampleFilter::CubicBSpline ? 12.0 : 1.0; };
    auto degree = [](ResampleFilter f) {
        return f == ResampleFilter::Linear ? 1 : f == ResampleFilter::CatmullRom ? 2 : 3;
    };
    for (int d = 0; d < 3; ++d) {
        const Volume in = sampled(cc, polys[d].f);
        for (ResampleFilter f : kResampleFilters) {
            CAPTURE(polys[d].name);
            CAPTURE(resampleFilterName(f));
            auto out = resample(in, *target, f);
            REQUIRE(out.ok());
            std::size_t points = 0;
            const double err = interiorError(*out, cc, margin(f), polys[d].f, &points);
            REQUIRE(points > 1000);
            MESSAGE(polys[d].name, " data, ", resampleFilterName(f), ": max error ", fmt(err), " at ", points,
                    " interior BCC points");
            if (d + 1 <= degree(f))
                CHECK(err <= 1e-5);
            else
                CHECK(err > 1e-4); // the next degree up is visibly not reproduced
        }
    }
    SUBCASE("the B-spline's mirror boundary: a ramp bends near the border, not inside")
    {
        const Volume in = sampled(cc, linear);
        auto out = resample(in, *target, ResampleFilter::CubicBSpline);
        REQUIRE(out.ok());
        const double nearBorder = interiorError(*out, cc, 0.0, linear);
        const double inside = interiorError(*out, cc, 12.0, linear);
        MESSAGE("B-spline ramp: max error ", fmt(nearBorder), " over all points, ", fmt(inside), " 12 samples in");
        CHECK(nearBorder > 1e-3);
        CHECK(inside <= 1e-5);
    }
}

TEST_CASE("resample: Marschner-Lobb error, fine CC -> BCC")
{
    struct Row
    {
        ResampleError synth[3], paper[3];
    };
    Row rows[2];
    const int Ns[2] = {64, 128};
    for (int r = 0; r < 2; ++r) {
        auto cc = synthMarschnerLobb(Grid::CC, Ns[r]);
        REQUIRE(cc.ok());
        auto synth = syntheticLattice(Grid::BCC, Ns[r]);
        REQUIRE(synth.ok());
        auto paper = bccLatticeFor(cc->lattice);
        REQUIRE(paper.ok());
        for (int f = 0; f < 3; ++f) {
            auto e = resampleErrorOnMarschnerLobb(*cc, *synth, kResampleFilters[f]);
            REQUIRE(e.ok());
            rows[r].synth[f] = *e;
            auto p = resampleErrorOnMarschnerLobb(*cc, *paper, kResampleFilters[f]);
            REQUIRE(p.ok());
            rows[r].paper[f] = *p;
        }
    }
    std::string table = "\nML resampling error, CC(N) -> BCC (a = sqrt2 T), points inside [-1,1]^3\n"
                        "   N  filter        synthetic BCC(N): rms / max (points)     paper rule: rms / max (points)\n";
    for (int r = 0; r < 2; ++r)
        for (int f = 0; f < 3; ++f) {
            const ResampleError& s = rows[r].synth[f];
            const ResampleError& p = rows[r].paper[f];
            char line[200];
            std::snprintf(line, sizeof line, "%4d  %-12s  %.3e / %.3e (%zu)    %.3e / %.3e (%zu)\n", Ns[r],
                          std::string(resampleFilterName(kResampleFilters[f])).c_str(), s.rms, s.max, s.points, p.rms,
                          p.max, p.points);
            table += line;
        }
    for (int f = 0; f < 3; ++f) {
        char line[120];
        std::snprintf(line, sizeof line, "rms factor 64 -> 128, %-12s: %.2f (synthetic), %.2f (paper rule)\n",
                      std::string(resampleFilterName(kResampleFilters[f])).c_str(),
                      rows[0].synth[f].rms / rows[1].synth[f].rms, rows[0].paper[f].rms / rows[1].paper[f].rms);
        table += line;
    }
    MESSAGE(table);

    for (int r = 0; r < 2; ++r) {
        CAPTURE(Ns[r]);
        const ResampleError* s = rows[r].synth;
        CHECK(s[2].rms < s[1].rms);
        CHECK(s[1].rms < s[0].rms);
        for (int f = 0; f < 3; ++f) {
            CAPTURE(resampleFilterName(kResampleFilters[f]));
            // The paper's rule: the same a, another offset; errors of the same order.
            const double ratio = rows[r].paper[f].rms / s[f].rms;
            CHECK(ratio > 0.5);
            CHECK(ratio < 2.0);
        }
    }
    // Halving T shrinks the error by about 2^L for approximation order L (2, 3, 4). Measured on
    // the synthetic lattice: 3.74, 11.25, 26.5 in RMS; required: at least 0.75 * 2^L.
    const double order[3] = {2.0, 3.0, 4.0};
    // Bounds: the measured figures (linear, Catmull-Rom, B-spline) times about 1.25:
    //   N = 64:  rms 1.577e-2, 5.963e-3, 1.436e-3; max 3.856e-2, 1.940e-2, 5.921e-3
    //   N = 128: rms 4.217e-3, 5.300e-4, 5.419e-5; max 1.040e-2, 1.593e-3, 2.286e-4
    // The data and points are fixed, so they only move with the code.
    const double rmsBound[2][3] = {{2.0e-2, 7.5e-3, 1.8e-3}, {5.3e-3, 6.7e-4, 6.8e-5}};
    const double maxBound[2][3] = {{4.8e-2, 2.4e-2, 7.4e-3}, {1.3e-2, 2.0e-3, 2.9e-4}};
    for (int f = 0; f < 3; ++f) {
        CAPTURE(resampleFilterName(kResampleFilters[f]));
        CHECK(rows[1].synth[f].rms < rows[0].synth[f].rms);
        CHECK(rows[1].synth[f].max < rows[0].synth[f].max);
        CHECK(rows[0].synth[f].rms / rows[1].synth[f].rms > 0.75 * std::pow(2.0, order[f]));
        for (int r = 0; r < 2; ++r) {
            CAPTURE(Ns[r]);
            CHECK(rows[r].synth[f].rms < rmsBound[r][f]);
            CHECK(rows[r].synth[f].max < maxBound[r][f]);
            CHECK(rows[r].paper[f].rms < rmsBound[r][f]);
            CHECK(rows[r].paper[f].max < maxBound[r][f]);
        }
    }
    // The entry point behind the documented table (docs/benchmarks.md) is the same computation.
    auto e = resampleErrorOnMarschnerLobb(64, ResampleFilter::CubicBSpline);
    REQUIRE(e.ok());
    CHECK(e->rms == rows[0].synth[2].rms);
    CHECK(e->max == rows[0].synth[2].max);
    CHECK(e->points == rows[0].synth[2].points);
}

TEST_CASE("resample: integer output rounds to nearest and clamps to the type")
{
    // Data varying along x only; the target is the CC lattice shifted by half a voxel in x, so each
    // output is the 1D midpoint of samples i, i+1: linear (f[i] + f[i+1])/2, Catmull-Rom
    // (-f[i-1] + 9 f[i] + 9 f[i+1] - f[i+2])/16 with border samples repeated.
    const std::vector<int> f = {0, 255, 255, 255, 0, 0, 2, 3};
    const Lattice cc = ccLattice(glm::ivec3(8, 3, 2));
    Volume in;
    in.lattice = cc;
    in.boxMin = glm::dvec3(-1.0);
    in.boxMax = glm::dvec3(1.0);
    auto& v = in.samples.emplace<std::vector<std::uint8_t>>(cc.sampleCount());
    for (std::size_t i = 0; i < v.size(); ++i)
        v[i] = std::uint8_t(f[std::size_t(cc.indexOf(i).x)]);
    in.updateRange();
    const Lattice target = ccLattice(glm::ivec3(7, 3, 2), glm::dvec3(0.5, 0.0, 0.0));

    auto row = [](const Volume& out) {
        std::vector<double> r;
        for (int i = 0; i < out.lattice.dims.x; ++i)
            r.push_back(out.value(out.lattice.linearIndex(glm::ivec3(i, 1, 1))));
        return r;
    };
    auto lin = resample(in, target, ResampleFilter::Linear);
    REQUIRE(lin.ok());
    CHECK(lin->type() == VoxelType::UInt8);
    CHECK(row(*lin) == std::vector<double>{128, 255, 255, 128, 0, 1, 3}); // 127.5 -> 128, 2.5 -> 3

    auto crf = resample(in, target, ResampleFilter::CatmullRom, VoxelType::Float32);
    REQUIRE(crf.ok());
    CHECK(crf->type() == VoxelType::Float32);
    CHECK(row(*crf) == std::vector<double>{127.5, 270.9375, 270.9375, 127.5, -16.0625, 0.9375, 2.625});
    CHECK(crf->minValue == -16.0625f);
    CHECK(crf->maxValue == 270.9375f);

    auto cr8 = resample(in, target, ResampleFilter::CatmullRom);
    REQUIRE(cr8.ok());
    CHECK(cr8->type() == VoxelType::UInt8);
    CHECK(row(*cr8) == std::vector<double>{128, 255, 255, 128, 0, 1, 3}); // overshoot clamped to 0 / 255
    CHECK(cr8->minValue == 0.0f);
    CHECK(cr8->maxValue == 255.0f);

    auto cr16 = resample(in, target, ResampleFilter::CatmullRom, VoxelType::Int16);
    REQUIRE(cr16.ok());
    CHECK(row(*cr16) == std::vector<double>{128, 271, 271, 128, -16, 1, 3});

    auto bs = resample(in, target, ResampleFilter::CubicBSpline);
    REQUIRE(bs.ok());
    CHECK(bs->type() == VoxelType::UInt8);
    CHECK(bs->boxMin == in.boxMin);
    CHECK(bs->boxMax == in.boxMax);
}

TEST_CASE("resample: the result does not depend on the thread count")
{
    auto cc = synthMarschnerLobb(Grid::CC, 24);
    REQUIRE(cc.ok());
    for (ResampleFilter f : kResampleFilters) {
        CAPTURE(resampleFilterName(f));
        auto one = resampleToBcc(*cc, f, std::nullopt, 1);
        auto three = resampleToBcc(*cc, f, std::nullopt, 3);
        REQUIRE(one.ok());
        REQUIRE(three.ok());
        REQUIRE(one->byteSize() == three->byteSize());
        CHECK(std::memcmp(one->bytes(), three->bytes(), one->byteSize()) == 0);
        CHECK(one->lattice.grid == Grid::BCC);
        CHECK(one->boxMin == glm::dvec3(-1.0));
        CHECK(one->boxMax == glm::dvec3(1.0));
        const auto& s = one->floats();
        CHECK(one->minValue == *std::min_element(s.begin(), s.end()));
        CHECK(one->maxValue == *std::max_element(s.begin(), s.end()));
    }
}

TEST_CASE("resample: bad input")
{
    auto isOneLine = [](const std::string& m) { return !m.empty() && m.find('\n') == std::string::npos; };
    SUBCASE("BCC input")
    {
        auto bcc = synthMarschnerLobb(Grid::BCC, 8);
        REQUIRE(bcc.ok());
        auto r = resampleToBcc(*bcc, ResampleFilter::Linear);
        REQUIRE(!r.ok());
        CHECK(isOneLine(r.error()));
        auto r2 = resample(*bcc, bcc->lattice, ResampleFilter::CubicBSpline);
        REQUIRE(!r2.ok());
        MESSAGE(r2.error());
        CHECK(isOneLine(r2.error()));
        CHECK(!bccLatticeFor(bcc->lattice).ok());
    }
    SUBCASE("too small for a BCC lattice")
    {
        for (glm::ivec3 d : {glm::ivec3(2, 2, 2), glm::ivec3(1, 8, 8), glm::ivec3(8, 2, 8), glm::ivec3(3, 3, 1)}) {
            CAPTURE(d.x);
            CAPTURE(d.y);
            CAPTURE(d.z);
            Volume in;
            in.lattice = ccLattice(d);
            in.allocate(VoxelType::Float32);
            auto r = resampleToBcc(in, ResampleFilter::CubicBSpline);
            REQUIRE(!r.ok());
            MESSAGE(r.error());
            CHECK(isOneLine(r.error()));
        }
        // The smallest that works: 3x3x2 -> 2x2x2.
        auto b = bccLatticeFor(ccLattice(glm::ivec3(3, 3, 2)));
        REQUIRE(b.ok());
        CHECK(b->dims == glm::ivec3(2, 2, 2));
    }
    SUBCASE("inconsistent volumes and lattices")
    {
        Volume in;
        in.lattice = ccLattice(glm::ivec3(4, 4, 4));
        in.samples = std::vector<float>(10);
        auto r = resample(in, in.lattice, ResampleFilter::Linear);
        REQUIRE(!r.ok());
        CHECK(isOneLine(r.error()));
        in.allocate(VoxelType::Float32);
        CHECK(resample(in, in.lattice, ResampleFilter::Linear).ok());
        Lattice empty = in.lattice;
        empty.dims.y = 0;
        CHECK(!resample(in, empty, ResampleFilter::Linear).ok());
        Lattice flat = in.lattice;
        flat.spacing.z = 0.0;
        CHECK(!resample(in, flat, ResampleFilter::Linear).ok());
    }
}
