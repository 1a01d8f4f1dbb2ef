#include "prefilter.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "parallel.hpp"
#include "resample.hpp"

namespace bccray {

namespace {

std::string dimsText(glm::ivec3 d)
{
    return std::to_string(d.x) + "x" + std::to_string(d.y) + "x" + std::to_string(d.z);
}

// Storage index of BCC point (x, y, z) in half units, each index clamped as the renderer clamps it
// (shaders/shared/lattice.h: fetchBCC), so that the coefficients belong to the extended data that is
// rendered.
struct BccIndex
{
    glm::ivec3 n;
    std::size_t operator()(int x, int y, int z) const
    {
        const int k = std::clamp(z, 0, n.z - 1);
        const int i = std::clamp(x >> 1, 0, n.x - 1);
        const int j = std::clamp(y >> 1, 0, n.y - 1);
        return (std::size_t(k) * std::size_t(n.y) + std::size_t(j)) * std::size_t(n.x) + std::size_t(i);
    }
};

// The sum of v over the 8 nearest neighbours (+-1, +-1, +-1) of (x, y, z).
double nearestSum(const std::vector<double>& v, const BccIndex& at, int x, int y, int z)
{
    double nb = 0.0;
    for (int dz = -1; dz <= 1; dz += 2)
        for (int dy = -1; dy <= 1; dy += 2)
            for (int dx = -1; dx <= 1; dx += 2)
                nb += v[at(x + dx, y + dy, z + dz)];
    return nb;
}

// out[j] = stencil(j) at every lattice point j, the planes on `threads` threads.
template <class F>
void forEachPoint(glm::ivec3 n, int threads, std::vector<double>& out, const F& stencil)
{
    const BccIndex at{n};
    parallelFor(n.z, threadCount(threads), [&](int k) {
        for (int j = 0; j < n.y; ++j)
            for (int i = 0; i < n.x; ++i) {
                const int x = 2 * i + (k & 1), y = 2 * j + (k & 1);
                out[at(x, y, k)] = stencil(at, x, y, k);
            }
    });
}

// out = the quasi-interpolant's coefficients of v (see prefilter.hpp).
void quasiInterpolate(const std::vector<double>& v, glm::ivec3 n, int threads, std::vector<double>& out)
{
    forEachPoint(n, threads, out, [&](const BccIndex& at, int x, int y, int z) {
        const double f = v[at(x, y, z)];
        return f - (nearestSum(v, at, x, y, z) - 8.0 * f) / 12.0;
    });
}

// out = the spline with coefficients c at every lattice point: phi is 2/5 at 0, 1/20 at the 8
// nearest neighbours, 1/30 at the 6 second ones, 0 at every other lattice point.
void sampleSpline(const std::vector<double>& c, glm::ivec3 n, int threads, std::vector<double>& out)
{
    forEachPoint(n, threads, out, [&](const BccIndex& at, int x, int y, int z) {
        const double second = c[at(x + 2, y, z)] + c[at(x - 2, y, z)] + c[at(x, y + 2, z)] + c[at(x, y - 2, z)] +
                              c[at(x, y, z + 2)] + c[at(x, y, z - 2)];
        return 0.4 * c[at(x, y, z)] + nearestSum(c, at, x, y, z) / 20.0 + second / 30.0;
    });
}

Result<Volume> boxSplineCoefficientVolume(const Volume& bcc, bool interpolating, int threads)
{
    if (bcc.sampleCount() != bcc.lattice.sampleCount())
        return fail("the volume has " + std::to_string(bcc.sampleCount()) + " samples for a lattice of " +
                    dimsText(bcc.lattice.dims));
    const std::size_t bytes = bcc.sampleCount() * sizeof(double) * (interpolating ? 3 : 2);
    if (bytes > kMaxResampleCoefficientBytes)
        return fail("box-spline prefiltering of " + dimsText(bcc.lattice.dims) + " samples needs " +
                    std::to_string(bytes >> 20) + " MiB, over the limit of " +
                    std::to_string(kMaxResampleCoefficientBytes >> 20) + " MiB");
    const glm::ivec3 n = bcc.lattice.dims;
    const std::size_t count = bcc.sampleCount();
    std::vector<double> f(count), c(count);
    double scale = 0.0;
    for (std::size_t i = 0; i < count; ++i) {
        f[i] = bcc.value(i);
        if (std::isfinite(f[i]))
            scale = std::max(scale, std::abs(f[i]));
    }
    quasiInterpolate(f, n, threads, c);
    if (interpolating) {
        // Richardson iteration on A c = f (A: sampleSpline), from the quasi-interpolant. A's symbol
        // 2/5 + (2/5) cos w1 cos w2 cos w3 + (1/15)(cos 2w1 + cos 2w2 + cos 2w3) lies in [1/5, 1], so
        // the step 5/3 contracts the error by 2/3 per pass; stop when every residual is below
        // 1e-9 of the largest sample (well below float rounding), or fail after 200 passes.
        std::vector<double> ac(count);
        constexpr double kStep = 5.0 / 3.0;
        const double tol = 1e-9 * std::max(scale, 1e-300);
        bool converged = false;
        for (int pass = 0; pass < 200 && !converged; ++pass) {
            sampleSpline(c, n, threads, ac);
            double worst = 0.0;
            for (std::size_t i = 0; i < count; ++i) {
                const double r = f[i] - ac[i];
                if (std::isfinite(r))
                    worst = std::max(worst, std::abs(r));
                c[i] += kStep * r;
            }
            converged = worst <= tol;
        }
        if (!converged)
            return fail("box-spline interpolation did not converge on " + dimsText(n) + " samples");
    }
    Volume out;
    out.lattice = bcc.lattice;
    out.boxMin = bcc.boxMin;
    out.boxMax = bcc.boxMax;
    auto& dst = out.samples.emplace<std::vector<float>>(count);
    for (std::size_t i = 0; i < count; ++i)
        dst[i] = float(c[i]);
    out.updateRange();
    return out;
}

} // namespace

Result<Volume> prefilterFor(const Volume& vol, Scheme scheme, int threads)
{
    if (!schemeNeedsPrefilter(scheme))
        return vol;
    if (vol.lattice.grid != schemeGrid(scheme))
        return fail("scheme " + std::string(interpName(scheme)) + " is for grid " +
                    std::string(gridName(schemeGrid(scheme))) + ", the volume is " +
                    std::string(gridName(vol.lattice.grid)));
    if (scheme == Scheme::BCCBoxSpline || scheme == Scheme::BCCBoxSplineQI)
        return boxSplineCoefficientVolume(vol, scheme == Scheme::BCCBoxSpline, threads);
    return bsplineCoefficientVolume(vol, threads);
}

} // namespace bccray
