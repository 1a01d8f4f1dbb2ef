// Lattice gradients (<bccray/gradients.hpp>, --gradients lattice): the estimators against linear
// functions (exact), their normals against ML's analytic gradient, Vulkan == CPU bit for bit with
// them, their image against the default shading's (PSNR and largest 8-bit difference bounded),
// and the renderer's refusal of a frame whose volume was uploaded without them.
#include <doctest/doctest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "gradients.hpp"
#include "prefilter.hpp"
#include "renderer.hpp"
#include "support.hpp"

using namespace bccray;

namespace {

// f(p) = a . p + 7 sampled on `grid` with n samples along each axis, spacing h (float samples).
Volume linearVolume(Grid grid, glm::dvec3 a, double h)
{
    Volume vol;
    vol.lattice.grid = grid;
    vol.lattice.dims = grid == Grid::CC ? glm::ivec3(9, 8, 7) : glm::ivec3(6, 7, 12);
    vol.lattice.spacing = glm::dvec3(h, 1.5 * h, h);
    vol.lattice.origin = glm::dvec3(-0.3, 0.2, 0.1);
    vol.boxMin = vol.lattice.boundsMin();
    vol.boxMax = vol.lattice.boundsMax();
    vol.allocate(VoxelType::Float32);
    for (std::size_t i = 0; i < vol.lattice.sampleCount(); ++i)
        vol.floats()[i] = float(glm::dot(a, vol.lattice.position(vol.lattice.indexOf(i))) + 7.0);
    vol.updateRange();
    return vol;
}

// Samples in [-1, 1) from rng on `grid` at the origin, spacing h: with h = 1 on CC and 2 on BCC, a
// world point's lattice coordinates are the point itself.
Volume noiseVolume(Grid grid, glm::ivec3 dims, double h, test::Lcg& rng)
{
    Volume vol;
    vol.lattice.grid = grid;
    vol.lattice.dims = dims;
    vol.lattice.spacing = glm::dvec3(h);
    vol.lattice.origin = glm::dvec3(0.0);
    vol.boxMin = vol.lattice.boundsMin();
    vol.boxMax = vol.lattice.boundsMax();
    vol.allocate(VoxelType::Float32);
    for (std::size_t i = 0; i < vol.lattice.sampleCount(); ++i)
        vol.floats()[i] = float(2.0 * rng.uniform01() - 1.0);
    vol.updateRange();
    return vol;
}

// What composite.h's gradientAt computes without a joint form (and computed for CC trilinear and
// BCC sheared before theirs), at lattice scale 1: each neighbour's coordinate q +- 1.0f rounded,
// reconstructed on its own.
glm::vec3 sixReconstructions(const Volume& vol, Scheme scheme, glm::vec3 q, ShearFrame shear = {})
{
    glm::vec3 g;
    for (int a = 0; a < 3; ++a) {
        glm::vec3 up = q;
        glm::vec3 down = q;
        up[a] = up[a] + 1.0f;
        down[a] = down[a] - 1.0f;
        const float d = reconstructAtLattice(vol, scheme, up, shear) - reconstructAtLattice(vol, scheme, down, shear);
        g[a] = d * (0.5f * 1.0f);
    }
    return g;
}

bool interior(const Lattice& lat, glm::ivec3 idx)
{
    // Where no neighbour of the estimators is clamped: CC two samples from every face; BCC one
    // storage index in x and y, two planes in z.
    const int m = lat.grid == Grid::CC ? 2 : 1;
    return idx.x >= m && idx.y >= m && idx.z >= 2 && idx.x < lat.dims.x - m && idx.y < lat.dims.y - m &&
           idx.z < lat.dims.z - 2;
}

double psnr8(const RenderOutput& a, const RenderOutput& b, int& max8)
{
    double se = 0.0;
    max8 = 0;
    for (std::size_t i = 0; i < a.pixels.size(); ++i)
        for (int c = 0; c < 3; ++c) {
            auto q = [](float v) { return int(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); };
            const int d = q(a.pixels[i][c]) - q(b.pixels[i][c]);
            se += double(d) * double(d);
            max8 = std::max(max8, std::abs(d));
        }
    const double mse = se / double(3 * a.pixels.size());
    return mse > 0.0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : 1e9;
}

} // namespace

TEST_CASE("gradients: halfToFloat decodes every half exactly")
{
    // An independent decoder: sign * m * 2^(e - 25) with the implicit bit, subnormals m * 2^-24.
    for (std::uint32_t h = 0; h < 65536; ++h) {
        const int e = int(h >> 10) & 31;
        const int m = int(h & 1023);
        const float sign = (h & 0x8000) ? -1.0f : 1.0f;
        const float got = halfToFloat(std::uint16_t(h));
        if (e == 31) {
            CHECK((m ? std::isnan(got) : got == sign * INFINITY));
            continue;
        }
        const float want = e == 0 ? sign * std::ldexp(float(m), -24) : sign * std::ldexp(float(m + 1024), e - 25);
        if (got != want || std::signbit(got) != std::signbit(want))
            FAIL_CHECK("half " << h << " decodes to " << got << ", expected " << want);
    }
}

TEST_CASE("gradients: a gradient's word decodes exactly, and rounds to the nearest of its exponent")
{
    // Every exponent and mantissa: m * 2^(e - 38), sign-extended, each component on its own.
    for (std::uint32_t e = 0; e < 32; ++e)
        for (int m = -256; m < 256; ++m)
            for (int c = 0; c < 3; ++c) {
                const std::uint32_t w = e << 27 | (std::uint32_t(m) & 0x1FFu) << (9 * c);
                const float want = std::ldexp(float(m), int(e) - 38);
                if (gradientComponent(w, c) != want || gradientComponent(w, (c + 1) % 3) != 0.0f)
                    FAIL_CHECK("word " << w << " component " << c << " decodes to " << gradientComponent(w, c)
                                       << ", expected " << want);
            }
    // Encoding: the largest component keeps a mantissa in [128, 255], each is the nearest multiple
    // of its word's unit 2^(e - 39), so within half of it.
    test::Lcg rng{99u};
    for (int i = 0; i < 20000; ++i) {
        const double s = std::ldexp(1.0, -int(rng.uniform01() * 30.0)); // magnitudes 1 .. 2^-30
        const glm::dvec3 g((rng.uniform01() * 2.0 - 1.0) * s, (rng.uniform01() * 2.0 - 1.0) * s,
                           (rng.uniform01() * 2.0 - 1.0) * s);
        const std::uint32_t w = encodeGradient(g);
        const double unit = std::ldexp(1.0, int(w >> 27) - 38);
        const double top = std::max({std::abs(g.x), std::abs(g.y), std::abs(g.z)});
        if ((w >> 27) > 0u)
            CHECK(top / unit >= 127.5);
        for (int c = 0; c < 3; ++c)
            CHECK(std::abs(double(gradientComponent(w, c)) - g[c]) <= 0.5 * unit);
    }
    CHECK(encodeGradient(glm::dvec3(0.0)) == 0u);
    const std::uint32_t unitBox = encodeGradient(glm::dvec3(1.0, -1.0, 0.5));
    CHECK(gradientComponent(unitBox, 0) == 1.0f);
    CHECK(gradientComponent(unitBox, 1) == -1.0f);
    CHECK(gradientComponent(unitBox, 2) == 0.5f);
}

TEST_CASE("gradients: CC trilinear's joint central differences equal six reconstructions, bit for bit")
{
    test::Lcg rng{12345u};
    const Volume vol = noiseVolume(Grid::CC, glm::ivec3(9, 10, 11), 1.0, rng);
    // Where q +- 1 rounds onto the next integer (the neighbour's fraction is then 0, its cube a
    // row further): the float just below 1, 2, 4, 8 (plus) and just below 0, -1, -3 (minus, the
    // ray outside the volume); and the borders, where rows and planes are clamped.
    const std::vector<float> special = {std::nextafter(1.0f, 0.0f), std::nextafter(2.0f, 0.0f),
                                        std::nextafter(4.0f, 0.0f), std::nextafter(8.0f, 0.0f),
                                        -std::ldexp(1.0f, -25), -1.0f - std::ldexp(1.0f, -23),
                                        -3.0f - std::ldexp(1.0f, -22), 0.0f, 8.5f, 9.25f, -0.75f};
    std::vector<glm::vec3> points;
    for (float x : special)
        for (float y : special)
            for (float z : special)
                points.emplace_back(x, y, z);
    for (int i = 0; i < 4000; ++i)
        points.emplace_back(float(-2.0 + 13.0 * rng.uniform01()), float(-2.0 + 14.0 * rng.uniform01()),
                            float(-2.0 + 15.0 * rng.uniform01()));
    int rounded = 0;
    int mismatches = 0;
    for (const glm::vec3 q : points) {
        for (int a = 0; a < 3; ++a)
            rounded += std::floor(q[a] + 1.0f) != std::floor(q[a]) + 1.0f ||
                       std::floor(q[a] - 1.0f) != std::floor(q[a]) - 1.0f;
        const glm::vec3 got = gradientCpu(vol, Scheme::CCTrilinear, q);
        const glm::vec3 want = sixReconstructions(vol, Scheme::CCTrilinear, q);
        for (int a = 0; a < 3; ++a)
            if (std::bit_cast<std::uint32_t>(got[a]) != std::bit_cast<std::uint32_t>(want[a]) && mismatches++ < 5)
                MESSAGE("q = (" << q.x << ", " << q.y << ", " << q.z << ") axis " << a << ": " << got[a]
                                << " != " << want[a]);
    }
    CHECK(mismatches == 0);
    CHECK(rounded >= 7 * 121 * 3); // the rounding cases are exercised, on every axis
}

TEST_CASE("gradients: BCC sheared's joint central differences equal six reconstructions, bit for bit")
{
    test::Lcg rng{4242u};
    const Volume vol = noiseVolume(Grid::BCC, glm::ivec3(6, 7, 13), 2.0, rng); // half cube sides
    const glm::vec3 hi(12.0f, 14.0f, 13.0f); // the lattice's extent in half units
    int mismatches = 0;
    for (int axis = 0; axis < 3; ++axis)
        for (int signs = 0; signs < 4; ++signs) {
            const ShearFrame shear{axis, (signs & 1) ? -1 : 1, (signs & 2) ? -1 : 1};
            const int b = axis == 2 ? 0 : axis + 1;
            const int c = axis == 0 ? 2 : axis - 1;
            CAPTURE(axis);
            CAPTURE(signs);
            // Both neighbours along B leave q's cell where u's fraction lies within rounding of 1/2
            // (reconBCCSheared's arithmetic: u = (q_B - sB*w)/2): that case is reconstructed on its
            // own, and is searched for here among the floats next to such points.
            auto leavesBoth = [](float qb, float w, int s) {
                const float u = (qb - float(s) * w) * 0.5f;
                const float up = ((qb + 1.0f) - float(s) * w) * 0.5f;
                const float down = ((qb - 1.0f) - float(s) * w) * 0.5f;
                return std::floor(up) > std::floor(u) && std::floor(down) < std::floor(u);
            };
            std::vector<glm::vec3> points;
            int both = 0;
            for (int i = 0; i < 3000; ++i) {
                glm::vec3 q(float(-2.0 + (hi.x + 4.0) * rng.uniform01()), float(-2.0 + (hi.y + 4.0) * rng.uniform01()),
                            float(-2.0 + (hi.z + 4.0) * rng.uniform01()));
                if (i % 3 == 1) {
                    // u (or v) at a half-integer, q_B - sB*w odd, and the floats around it: the
                    // case needs q_B + 1 to round up, q_B just below a power of two.
                    const int k = (i % 2 == 0) ? b : c;
                    const int s = k == b ? shear.signB : shear.signC;
                    const float w = q[axis];
                    const float x = 2.0f * std::floor(q[k] * 0.5f) + 1.0f + float(s) * w;
                    float below = x;
                    float above = x;
                    for (int j = 0; j < 12; ++j) {
                        below = std::nextafter(below, -1e9f);
                        above = std::nextafter(above, 1e9f);
                        for (float y : {below, above}) {
                            glm::vec3 r = q;
                            r[k] = y;
                            both += leavesBoth(y, w, s);
                            points.push_back(r);
                        }
                    }
                    continue;
                }
                points.push_back(q);
            }
            // The borders, where quads are clamped, and q +- 1 rounding onto an integer.
            for (float x : {0.0f, -0.5f, 11.75f, 12.0f, std::nextafter(8.0f, 0.0f), std::nextafter(1.0f, 0.0f),
                            -std::ldexp(1.0f, -25), -1.0f - std::ldexp(1.0f, -23)})
                for (float y : {0.0f, 13.5f, std::nextafter(4.0f, 0.0f), -0.25f})
                    for (float z : {0.0f, 12.5f, std::nextafter(2.0f, 0.0f), 6.0f})
                        points.emplace_back(x, y, z);
            for (const glm::vec3 q : points) {
                const glm::vec3 got = gradientCpu(vol, Scheme::BCCSheared, q, shear);
                const glm::vec3 want = sixReconstructions(vol, Scheme::BCCSheared, q, shear);
                for (int k = 0; k < 3; ++k)
                    if (std::bit_cast<std::uint32_t>(got[k]) != std::bit_cast<std::uint32_t>(want[k]) &&
                        mismatches++ < 5)
                        MESSAGE("axis " << axis << " signs " << signs << " q = (" << q.x << ", " << q.y << ", "
                                        << q.z << ") component " << k << ": " << got[k] << " != " << want[k]);
            }
            CHECK(both > 0); // the case reconstructed on its own is exercised
        }
    CHECK(mismatches == 0);
}

TEST_CASE("gradients: the lattice estimators are exact for linear functions, in lattice units")
{
    const glm::dvec3 a(0.7, -1.3, 2.1);
    for (Grid grid : {Grid::CC, Grid::BCC}) {
        CAPTURE(std::string(gridName(grid)));
        const Volume vol = linearVolume(grid, a, 0.25);
        const LatticeGradients g = latticeGradients(vol);
        REQUIRE(g.words.size() == vol.sampleCount());
        REQUIRE(g.scale > 0.0);
        // In lattice units: world gradient / latticeScale (CC: times T; BCC: times a/2).
        const glm::dvec3 expect = a / vol.lattice.latticeScale();
        const double top = std::max({std::abs(expect.x), std::abs(expect.y), std::abs(expect.z)});
        CHECK(g.scale >= top * (1.0 - 1e-5)); // the border's clamped differences may be larger
        int checked = 0;
        for (std::size_t i = 0; i < vol.sampleCount(); ++i) {
            if (!interior(vol.lattice, vol.lattice.indexOf(i)))
                continue;
            for (int c = 0; c < 3; ++c) {
                const double got = double(gradientComponent(g.words[i], c)) * g.scale;
                // The word rounds to half a unit of the largest component's 8-bit mantissa (at least
                // 128 units): at most top / 256; the float samples add ~1e-6 relative.
                CHECK(std::abs(got - expect[c]) <= top / 256.0 + 1e-5 * top);
            }
            ++checked;
        }
        CHECK(checked > 50);
    }
    // A constant volume has no gradient anywhere, and says so by a zero scale.
    Volume flat = linearVolume(Grid::CC, glm::dvec3(0.0), 0.25);
    const LatticeGradients z = latticeGradients(flat);
    CHECK(z.scale == 0.0);
    CHECK(std::all_of(z.words.begin(), z.words.end(), [](std::uint32_t w) { return w == 0u; }));
}

TEST_CASE("gradients: lattice normals follow ML's analytic gradient more closely than the reconstruction's")
{
    // The points of test_features.cpp's normal test: 4000 random points in [-0.8, 0.8]^3, the 2000
    // of larger |grad f| kept.
    test::Lcg rng{2024u};
    std::vector<glm::dvec3> cand;
    for (int i = 0; i < 4000; ++i)
        cand.emplace_back(rng.uniform01() * 1.6 - 0.8, rng.uniform01() * 1.6 - 0.8, rng.uniform01() * 1.6 - 0.8);
    std::vector<double> mags;
    for (const auto& p : cand)
        mags.push_back(glm::length(test::mlGradient(p)));
    std::vector<double> sorted = mags;
    std::nth_element(sorted.begin(), sorted.begin() + 2000, sorted.end());
    std::vector<glm::dvec3> pts;
    for (std::size_t i = 0; i < cand.size(); ++i)
        if (mags[i] > sorted[2000])
            pts.push_back(cand[i]);

    struct Bound
    {
        Scheme scheme;
        double mean, p95; // asserted for the lattice gradients at N = 64
    };
    // Measured at N = 64, mean / 95th percentile in degrees, lattice (reconstruction): cc trilinear
    // 3.28 / 6.34 (6.88 / 11.87), bcc sheared 7.85 / 18.65 (11.39 / 25.08), barycentric
    // 3.64 / 7.44 (4.19 / 9.50), trilinear 4.01 / 7.82 (4.49 / 9.33): the fourth-order lattice
    // estimators beat the second-order differences of the reconstruction. The bounds add about
    // 25% to the lattice figures and stay below the reconstruction's.
    const Bound bounds[] = {
        {Scheme::CCTrilinear, 4.1, 8.0},
        {Scheme::BCCSheared, 9.8, 23.0},
        {Scheme::BCCBarycentric, 4.15, 9.3},
        {Scheme::BCCTrilinear, 4.45, 9.3},
    };
    for (const Bound& b : bounds) {
        CAPTURE(interpName(b.scheme));
        auto vol = synthMarschnerLobb(schemeGrid(b.scheme), 64);
        REQUIRE(vol.ok());
        const LatticeGradients lg = latticeGradients(*vol);
        std::vector<double> lat, rec;
        for (const glm::dvec3& p : pts) {
            const glm::dvec3 an = test::mlGradient(glm::dvec3(glm::vec3(p)));
            auto angle = [&](glm::dvec3 g) {
                REQUIRE(glm::length(g) > 0.0);
                const double c = glm::dot(g, an) / (glm::length(g) * glm::length(an));
                return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / std::numbers::pi;
            };
            lat.push_back(angle(glm::dvec3(gradientCpu(*vol, b.scheme, glm::vec3(p), {}, &lg))));
            rec.push_back(angle(glm::dvec3(gradientCpu(*vol, b.scheme, glm::vec3(p)))));
        }
        const test::AngleStats sl = test::angleStats(lat), sr = test::angleStats(rec);
        MESSAGE(gridName(schemeGrid(b.scheme)) << " " << interpName(b.scheme) << ": normal angle error at N=64, lattice "
                                               << sl.mean << " / " << sl.p95 << " deg (mean / p95), reconstruction "
                                               << sr.mean << " / " << sr.p95 << " deg");
        CHECK(sl.mean < b.mean);
        CHECK(sl.p95 < b.p95);
        CHECK(sl.mean < sr.mean); // closer to the truth than the default's normals
    }
}

TEST_CASE("gradients: shading from lattice gradients, vulkan == cpu, within a bound of the default image")
{
    const TransferFunction tf = TransferFunction::defaultPreset();
    struct Case
    {
        Scheme scheme;
        double dvrPsnr, isoPsnr; // least PSNR against the default (reconstruction) shading, 8-bit rgb
        int dvrMax, isoMax;      // largest 8-bit difference
    };
    // Measured on ML N = 24 (badly undersampled: the normals of the two differ most) at 48x48, dvr
    // (with and without skipping and jitter, pre-classified) and iso: PSNR / max 8-bit difference
    // cc trilinear 39.5-42.4 dB / 23 and iso 31.3 / 57, cc bilinear-mid 39.1-41.7 / 27 and
    // 31.4 / 47, bcc sheared 31.5-34.8 / 76 and 21.9 / 140, barycentric 30.9-34.1 / 77 and
    // 21.4 / 190, trilinear 30.8-34.0 / 76 and 21.3 / 195, bilinear 28.0-31.2 / 104 and 22.1 / 157.
    // The lattice normals are the closer to ML's gradient (the test above), so the differences
    // are mostly the default's error; the bounds leave 2 dB and about 25%.
    // (cc bilinear-mid and bcc trilinear, measured above, are not rendered here: the four below
    // cover both grids, free-step and plane-locked, and keep the suite's time down.)
    const Case cases[] = {
        {Scheme::CCTrilinear, 37.0, 29.0, 29, 72},
        {Scheme::BCCSheared, 29.0, 19.5, 96, 176},
        {Scheme::BCCBarycentric, 28.5, 19.0, 97, 238},
        {Scheme::BCCBilinear, 26.0, 20.0, 130, 197},
    };
    for (const Case& c : cases) {
        CAPTURE(interpName(c.scheme));
        auto vol = synthMarschnerLobb(schemeGrid(c.scheme), 24);
        REQUIRE(vol.ok());
        struct Setting
        {
            const char* name;
            RenderMode mode;
            bool preclassify, jitter, skip;
        };
        for (const Setting& st : {Setting{"dvr", RenderMode::DVR, false, false, true},
                                  Setting{"dvr-noskip-jitter", RenderMode::DVR, false, true, false},
                                  Setting{"preclass", RenderMode::DVR, true, false, true},
                                  Setting{"iso", RenderMode::ISO, false, false, true}}) {
            CAPTURE(std::string(st.name));
            if (st.jitter && planeLocked(c.scheme))
                continue; // nothing to jitter
            RenderSettings rs;
            rs.width = rs.height = 48;
            rs.camera = orbitCamera(*vol, OrbitView{});
            rs.mode = st.mode;
            rs.preclassify = st.preclassify;
            rs.skipEmpty = st.skip;
            rs.isoValue = 0.5;
            if (st.jitter)
                rs.jitterSeed = 77u;
            auto def = prepareFrame(*vol, tf, rs, c.scheme);
            REQUIRE_MESSAGE(def.ok(), def.error());
            rs.shading.gradients = Gradients::Lattice;
            auto lat = prepareFrame(*vol, tf, rs, c.scheme);
            REQUIRE_MESSAGE(lat.ok(), lat.error());
            CHECK(lat->latticeGradients());
            const RenderOutput cpuDef = renderCpu(*vol, *def);
            const RenderOutput cpuLat = renderCpu(*vol, *lat);
            CHECK(cpuLat.samples == cpuDef.samples); // the same march, other normals
            int max8 = 0;
            const double psnr = psnr8(cpuLat, cpuDef, max8);
            MESSAGE(gridName(schemeGrid(c.scheme)) << " " << interpName(c.scheme) << " " << std::string(st.name)
                                                   << ": lattice vs reconstruction gradients, PSNR " << psnr
                                                   << " dB, max 8-bit difference " << max8);
            const bool iso = st.mode == RenderMode::ISO;
            CHECK(psnr >= (iso ? c.isoPsnr : c.dvrPsnr));
            CHECK(max8 <= (iso ? c.isoMax : c.dvrMax));
            if (VulkanSession* vk = test::vulkan()) {
                auto gpu = renderVulkan(*vk, *vol, *lat);
                REQUIRE_MESSAGE(gpu.ok(), gpu.error());
                test::checkValidationClean();
                const test::ImageDiff d = test::compareImages(gpu->output, cpuLat);
                CHECK(d.maxFloat == 0.0f);
                CHECK(d.samplesEqual);
            }
        }
    }
}

TEST_CASE("gradients: a lattice-gradient frame needs a volume uploaded with them")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    auto vol = synthMarschnerLobb(Grid::BCC, 12);
    REQUIRE(vol.ok());
    RenderSettings rs;
    rs.width = rs.height = 16;
    rs.camera = orbitCamera(*vol, OrbitView{});
    rs.shading.gradients = Gradients::Lattice;
    auto frame = prepareFrame(*vol, TransferFunction::defaultPreset(), rs, Scheme::BCCSheared);
    REQUIRE(frame.ok());
    Renderer& r = *vk->renderer;
    auto plain = r.createVolume(*vol, VolumeUpload{.queue = vk->context->queue()});
    REQUIRE(plain.ok());
    auto refused = r.createFrame(*plain, *frame, {});
    REQUIRE_FALSE(refused.ok());
    CHECK(refused.error().find("lattice gradients") != std::string::npos);
    auto with = r.createVolume(*vol, VolumeUpload{.queue = vk->context->queue(), .latticeGradients = true});
    REQUIRE(with.ok());
    auto info = r.volumeInfo(*with);
    REQUIRE(info.ok());
    CHECK(info->deviceBytes >= 8 * vol->sampleCount()); // the gradients are on the device
    auto made = r.createFrame(*with, *frame, {});
    REQUIRE_MESSAGE(made.ok(), made.error());
    r.destroyFrame(*made);
    r.destroyVolume(*with);
    r.destroyVolume(*plain);
    test::checkValidationClean();
}
