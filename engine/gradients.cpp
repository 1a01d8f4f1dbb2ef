#include <bccray/gradients.hpp>

#include <algorithm>
#include <cmath>
#include <variant>

#include <glm/gtc/packing.hpp>

#include "shared/voxel.h"

#include "parallel.hpp"

namespace bccray {

namespace {

// The unscaled gradient of every sample, in lattice units (double), for samples of type T.
template <class T>
std::vector<glm::dvec3> rawGradients(const Lattice& lat, const std::vector<T>& v, int threads)
{
    const int nx = lat.dims.x, ny = lat.dims.y, nz = lat.dims.z;
    std::vector<glm::dvec3> g(lat.sampleCount());
    auto at = [&](int i, int j, int k) {
        i = std::clamp(i, 0, nx - 1);
        j = std::clamp(j, 0, ny - 1);
        k = std::clamp(k, 0, nz - 1);
        return double(v[(std::size_t(k) * std::size_t(ny) + std::size_t(j)) * std::size_t(nx) + std::size_t(i)]);
    };
    const bool bcc = lat.grid == Grid::BCC;
    parallelFor(nz, threadCount(threads), [&](int k) {
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                glm::dvec3 d(0.0);
                if (!bcc) {
                    // Fourth-order central differences, (8 (f(+1) - f(-1)) - (f(+2) - f(-2))) / 12.
                    auto cd = [](double m2, double m1, double p1, double p2) { return (8.0 * (p1 - m1) - (p2 - m2)) / 12.0; };
                    d.x = cd(at(i - 2, j, k), at(i - 1, j, k), at(i + 1, j, k), at(i + 2, j, k));
                    d.y = cd(at(i, j - 2, k), at(i, j - 1, k), at(i, j + 1, k), at(i, j + 2, k));
                    d.z = cd(at(i, j, k - 2), at(i, j, k - 1), at(i, j, k + 1), at(i, j, k + 2));
                } else {
                    // The point p = (2i + o, 2j + o, k), o = k & 1, in half cube sides. Three shells
                    // of neighbours, each a second-order estimate g_s = sum_n n f(p + n) / sum_n n_x^2:
                    //   G1: the 8 nearest, n in {-1, 1}^3 (p + n in planes k +- 1, the other coset);
                    //   G2: the 6 along the axes, n = +-2 e (planes k, k +- 2);
                    //   G3: the 12 at n = (+-2, +-2, 0) and permutations.
                    // Their third-order errors (Taylor) are G1: D_xxx/6 + (D_xyy + D_xzz)/2,
                    // G2: 2 D_xxx/3, G3: 2 D_xxx/3 + D_xyy + D_xzz; (4 G1 + G2 - 2 G3) / 3 cancels
                    // both, a fourth-order estimate from 26 neighbours. The nearest neighbour's
                    // storage index is where shaders/shared/lattice.h: fetchBCC finds it.
                    const int o = k & 1;
                    glm::dvec3 g1(0.0);
                    for (int sz = -1; sz <= 1; sz += 2)
                        for (int sy = -1; sy <= 1; sy += 2)
                            for (int sx = -1; sx <= 1; sx += 2)
                                g1 += glm::dvec3(sx, sy, sz) * at((2 * i + o + sx) >> 1, (2 * j + o + sy) >> 1, k + sz);
                    g1 *= 1.0 / 8.0;
                    const glm::dvec3 g2(0.25 * (at(i + 1, j, k) - at(i - 1, j, k)), 0.25 * (at(i, j + 1, k) - at(i, j - 1, k)),
                                        0.25 * (at(i, j, k + 2) - at(i, j, k - 2)));
                    glm::dvec3 g3(0.0);
                    for (int s = -1; s <= 1; s += 2) {
                        g3.x += at(i + 1, j + s, k) - at(i - 1, j + s, k) + at(i + 1, j, k + 2 * s) - at(i - 1, j, k + 2 * s);
                        g3.y += at(i + s, j + 1, k) - at(i + s, j - 1, k) + at(i, j + 1, k + 2 * s) - at(i, j - 1, k + 2 * s);
                        g3.z += at(i + s, j, k + 2) - at(i + s, j, k - 2) + at(i, j + s, k + 2) - at(i, j + s, k - 2);
                    }
                    g3 *= 2.0 / 32.0;
                    d = (4.0 * g1 + g2 - 2.0 * g3) / 3.0;
                }
                g[(std::size_t(k) * std::size_t(ny) + std::size_t(j)) * std::size_t(nx) + std::size_t(i)] = d;
            }
    });
    return g;
}

} // namespace

LatticeGradients latticeGradients(const Volume& vol, int threads)
{
    const std::vector<glm::dvec3> g =
        std::visit([&](const auto& v) { return rawGradients(vol.lattice, v, threads); }, vol.samples);
    double top = 0.0;
    for (const glm::dvec3& d : g)
        top = std::max({top, std::abs(d.x), std::abs(d.y), std::abs(d.z)});
    LatticeGradients out;
    out.words.assign(g.size(), 0u);
    if (!(top > 0.0) || !std::isfinite(top))
        return out;
    // The divisor: the power of two at or above the largest component. Dividing by it is exact, and
    // the words' mantissas do not depend on it: a block of a distributed render, whose largest
    // component may be smaller, holds the same mantissas as the whole volume, only other exponents,
    // and the shading normal (normalised) is the same.
    int x = 0;
    std::frexp(top, &x);
    out.scale = std::ldexp(1.0, x);
    const double inv = 1.0 / out.scale;
    parallelFor(int(std::min<std::size_t>(g.size(), 1u << 30) + 4095) / 4096, threadCount(threads), [&](int block) {
        const std::size_t end = std::min(g.size(), std::size_t(block + 1) * 4096);
        for (std::size_t s = std::size_t(block) * 4096; s < end; ++s)
            out.words[s] = encodeGradient(g[s] * inv);
    });
    return out;
}

std::uint32_t encodeGradient(glm::dvec3 g)
{
    const double top = std::max({std::abs(g.x), std::abs(g.y), std::abs(g.z)});
    if (!(top > 0.0) || !std::isfinite(top))
        return 0u;
    // The exponent that puts the largest mantissa in [128, 256): top = f 2^x, f in [0.5, 1), and
    // m = top 2^(38 - e) = f 2^8 for e = x + 30 (top = 1: e = 31, m = 128). Below 2^-31 the
    // exponent stops at 0 and the mantissas keep fewer bits; rounding up to 256 takes the next one.
    int x = 0;
    std::frexp(top, &x);
    int e = std::clamp(x + 30, 0, 31);
    auto mantissa = [&](double v) { return std::lround(std::ldexp(v, 38 - e)); };
    if (e < 31 && mantissa(top) > 255)
        ++e;
    std::uint32_t w = std::uint32_t(e) << 27;
    for (int c = 0; c < 3; ++c) {
        const long m = std::clamp(mantissa(g[c]), -255L, 255L);
        w |= (std::uint32_t(m) & 0x1FFu) << (9 * c);
    }
    return w;
}

float gradientComponent(std::uint32_t word, int c)
{
    return sh::decodeGradient(word, c);
}

float halfToFloat(std::uint16_t h)
{
    return glm::unpackHalf1x16(h);
}

} // namespace bccray
