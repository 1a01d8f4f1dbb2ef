#include "resample.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "parallel.hpp"

namespace bccray {

std::string_view resampleFilterName(ResampleFilter f)
{
    switch (f) {
    case ResampleFilter::Linear: return "linear";
    case ResampleFilter::CatmullRom: return "catmull-rom";
    case ResampleFilter::CubicBSpline: return "bspline3";
    }
    return "?";
}

std::optional<ResampleFilter> resampleFilterFromName(std::string_view name)
{
    for (ResampleFilter f : kResampleFilters)
        if (resampleFilterName(f) == name)
            return f;
    return std::nullopt;
}

namespace {

std::string dimsText(glm::ivec3 d)
{
    return std::to_string(d.x) + "x" + std::to_string(d.y) + "x" + std::to_string(d.z);
}

bool finite(glm::dvec3 v)
{
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

Result<void> checkLattice(const Lattice& lat, std::string_view what)
{
    if (glm::any(glm::lessThan(lat.dims, glm::ivec3(1))))
        return fail(std::string(what) + " lattice " + dimsText(lat.dims) + " is empty");
    if (!finite(lat.origin) || !finite(lat.spacing) || glm::any(glm::lessThanEqual(lat.spacing, glm::dvec3(0.0))))
        return fail(std::string(what) + " lattice needs a finite origin and positive, finite spacing");
    if (lat.sampleCount() > kMaxSamples)
        return fail(std::string(what) + " lattice of " + dimsText(lat.dims) + " samples exceeds the limit of " +
                    std::to_string(kMaxSamples) + " samples");
    return {};
}

// --- cubic B-spline prefilter (Unser, Aldroubi, Eden 1991; the form of Thevenaz et al. 2000) ---

constexpr double kPole = -0.26794919243112270; // sqrt(3) - 2
// Terms of the causal initial sum beyond it are below DBL_EPSILON: ceil(log(eps) / log|z|).
constexpr int kHorizon = 28;

// Turns samples into cubic B-spline coefficients along `count` interleaved lines of n samples:
// sample m of line l is d[m*stride + l]. Mirror-symmetric boundaries: f[-k] = f[k],
// f[n-1+k] = f[n-1-k]. The lines run innermost, so strided passes stay cache friendly.
void prefilterLines(double* d, int n, std::size_t stride, std::size_t count, std::vector<double>& sum)
{
    if (n < 2)
        return; // one sample is its own coefficient
    constexpr double z = kPole;
    constexpr double gain = (1.0 - z) * (1.0 - 1.0 / z); // 6
    auto at = [d, stride](int m) { return d + std::size_t(m) * stride; };
    for (int m = 0; m < n; ++m)
        for (std::size_t l = 0; l < count; ++l)
            at(m)[l] *= gain;

    // Causal initial value c+[0] = sum_k z^k f[k] over the mirrored signal.
    sum.assign(count, 0.0);
    if (kHorizon < n) {
        double zk = 1.0;
        for (int m = 0; m < kHorizon; ++m) {
            for (std::size_t l = 0; l < count; ++l)
                sum[l] += zk * at(m)[l];
            zk *= z;
        }
    } else {
        // Exact over the period 2n - 2 of the mirrored signal.
        double zn = z;
        double z2n = std::pow(z, double(n - 1));
        for (std::size_t l = 0; l < count; ++l)
            sum[l] = at(0)[l] + z2n * at(n - 1)[l];
        z2n *= z2n / z;
        for (int m = 1; m <= n - 2; ++m) {
            for (std::size_t l = 0; l < count; ++l)
                sum[l] += (zn + z2n) * at(m)[l];
            zn *= z;
            z2n /= z;
        }
        for (std::size_t l = 0; l < count; ++l)
            sum[l] /= 1.0 - zn * zn;
    }
    for (std::size_t l = 0; l < count; ++l)
        at(0)[l] = sum[l];
    for (int m = 1; m < n; ++m)
        for (std::size_t l = 0; l < count; ++l)
            at(m)[l] += z * at(m - 1)[l];
    // Anti-causal initial value, mirror-symmetric.
    for (std::size_t l = 0; l < count; ++l)
        at(n - 1)[l] = (z / (z * z - 1.0)) * (z * at(n - 2)[l] + at(n - 1)[l]);
    for (int m = n - 2; m >= 0; --m)
        for (std::size_t l = 0; l < count; ++l)
            at(m)[l] = z * (at(m + 1)[l] - at(m)[l]);
}

// The coefficients of the separable interpolating cubic B-spline, pass by pass: x (from the
// samples), y, z, each in double along its lines, stored between the passes as Out (float for
// resampling, to halve its memory; double for prefilterFor, rounded once at the end).
template <class Out = float, class T>
std::vector<Out> bsplineCoefficients(const std::vector<T>& src, glm::ivec3 dims, int threads)
{
    const std::size_t nx = std::size_t(dims.x), ny = std::size_t(dims.y);
    std::vector<Out> c(src.size());
    parallelFor(dims.z, threads, [&](int k) {
        std::vector<double> line(nx), sum;
        for (std::size_t j = 0; j < ny; ++j) {
            const std::size_t base = (std::size_t(k) * ny + j) * nx;
            for (std::size_t i = 0; i < nx; ++i)
                line[i] = double(src[base + i]);
            prefilterLines(line.data(), dims.x, 1, 1, sum);
            for (std::size_t i = 0; i < nx; ++i)
                c[base + i] = Out(line[i]);
        }
    });
    // y: one plane at a time, its nx columns together.
    parallelFor(dims.z, threads, [&](int k) {
        const std::size_t base = std::size_t(k) * ny * nx;
        std::vector<double> plane(c.begin() + std::ptrdiff_t(base), c.begin() + std::ptrdiff_t(base + ny * nx)), sum;
        prefilterLines(plane.data(), dims.y, nx, nx, sum);
        for (std::size_t i = 0; i < ny * nx; ++i)
            c[base + i] = Out(plane[i]);
    });
    // z: one row j at a time, its nx lines along z together.
    const std::size_t nz = std::size_t(dims.z);
    parallelFor(dims.y, threads, [&](int j) {
        std::vector<double> rows(nz * nx), sum;
        for (std::size_t k = 0; k < nz; ++k)
            for (std::size_t i = 0; i < nx; ++i)
                rows[k * nx + i] = double(c[(k * ny + std::size_t(j)) * nx + i]);
        prefilterLines(rows.data(), dims.z, nx, nx, sum);
        for (std::size_t k = 0; k < nz; ++k)
            for (std::size_t i = 0; i < nx; ++i)
                c[(k * ny + std::size_t(j)) * nx + i] = Out(rows[k * nx + i]);
    });
    return c;
}

// --- separable evaluation ---

struct AxisTaps
{
    std::array<int, 4> index{};
    std::array<double, 4> weight{};
};

int clampIndex(int i, int n)
{
    return std::clamp(i, 0, n - 1);
}

// Whole-sample mirror, periodic with 2n - 2 (any i).
int mirrorIndex(int i, int n)
{
    if (n == 1)
        return 0;
    const int period = 2 * (n - 1);
    i %= period;
    if (i < 0)
        i += period;
    return i < n ? i : period - i;
}

int tapCount(ResampleFilter f)
{
    return f == ResampleFilter::Linear ? 2 : 4;
}

// Taps along one axis of n samples at position u (in samples); u is clamped to [0, n - 1].
AxisTaps axisTaps(ResampleFilter f, double u, int n)
{
    AxisTaps a;
    u = std::clamp(u, 0.0, double(n - 1));
    const double fl = std::floor(u);
    const int i = int(fl);
    const double t = u - fl, t2 = t * t, t3 = t2 * t;
    switch (f) {
    case ResampleFilter::Linear:
        a.index = {clampIndex(i, n), clampIndex(i + 1, n), 0, 0};
        a.weight = {1.0 - t, t, 0.0, 0.0};
        return a;
    case ResampleFilter::CatmullRom:
        a.index = {clampIndex(i - 1, n), clampIndex(i, n), clampIndex(i + 1, n), clampIndex(i + 2, n)};
        a.weight = {0.5 * (-t3 + 2.0 * t2 - t), 0.5 * (3.0 * t3 - 5.0 * t2 + 2.0), 0.5 * (-3.0 * t3 + 4.0 * t2 + t),
                    0.5 * (t3 - t2)};
        return a;
    case ResampleFilter::CubicBSpline: {
        const double s = 1.0 - t;
        a.index = {mirrorIndex(i - 1, n), mirrorIndex(i, n), mirrorIndex(i + 1, n), mirrorIndex(i + 2, n)};
        a.weight = {s * s * s / 6.0, (4.0 - 6.0 * t2 + 3.0 * t3) / 6.0, (1.0 + 3.0 * t + 3.0 * t2 - 3.0 * t3) / 6.0,
                    t3 / 6.0};
        return a;
    }
    }
    return a;
}

template <class T>
double evaluate(const T* data, std::size_t nx, std::size_t ny, int taps, const AxisTaps& ax, const AxisTaps& ay,
                const AxisTaps& az)
{
    double s = 0.0;
    for (int c = 0; c < taps; ++c) {
        double sy = 0.0;
        for (int b = 0; b < taps; ++b) {
            const T* row = data + (std::size_t(az.index[c]) * ny + std::size_t(ay.index[b])) * nx;
            double sx = 0.0;
            for (int a = 0; a < taps; ++a)
                sx += ax.weight[a] * double(row[ax.index[a]]);
            sy += ay.weight[b] * sx;
        }
        s += az.weight[c] * sy;
    }
    return s;
}

template <class T>
T toVoxel(double v)
{
    if constexpr (std::is_same_v<T, float>) {
        return float(v);
    } else {
        if (std::isnan(v))
            return T(0);
        const double lo = double(std::numeric_limits<T>::min()), hi = double(std::numeric_limits<T>::max());
        return T(std::round(std::clamp(v, lo, hi)));
    }
}

template <class S, class D>
void resampleInto(const S* data, const Lattice& src, const Lattice& target, ResampleFilter filter, std::vector<D>& out,
                  int threads)
{
    const std::size_t nx = std::size_t(src.dims.x), ny = std::size_t(src.dims.y);
    const int taps = tapCount(filter);
    const glm::dvec3 inv = 1.0 / src.spacing;
    parallelFor(target.dims.z, threads, [&](int k) {
        for (int j = 0; j < target.dims.y; ++j)
            for (int i = 0; i < target.dims.x; ++i) {
                const glm::ivec3 idx(i, j, k);
                const glm::dvec3 u = (target.position(idx) - src.origin) * inv;
                const AxisTaps ax = axisTaps(filter, u.x, src.dims.x);
                const AxisTaps ay = axisTaps(filter, u.y, src.dims.y);
                const AxisTaps az = axisTaps(filter, u.z, src.dims.z);
                out[target.linearIndex(idx)] = toVoxel<D>(evaluate(data, nx, ny, taps, ax, ay, az));
            }
    });
}

} // namespace

Result<Lattice> bccLatticeFor(const Lattice& cc)
{
    if (cc.grid != Grid::CC)
        return fail("the BCC lattice for a lattice needs a CC lattice, not " + std::string(gridName(cc.grid)));
    if (auto e = checkLattice(cc, "CC"); !e)
        return fail(e.error());
    const double r2 = std::sqrt(2.0);
    // N/sqrt2 and sqrt2*N are irrational for N > 0, so floor() has no rounding ambiguity.
    Lattice b;
    b.grid = Grid::BCC;
    b.dims = glm::ivec3(int(std::floor(cc.dims.x / r2)), int(std::floor(cc.dims.y / r2)),
                        int(std::floor(r2 * cc.dims.z)));
    b.origin = cc.origin;
    b.spacing = r2 * cc.spacing;
    if (glm::any(glm::lessThan(b.dims, glm::ivec3(2))))
        return fail("a CC lattice of " + dimsText(cc.dims) + " samples gives a BCC lattice of " + dimsText(b.dims) +
                    " (needs at least 3x3x2 CC samples)");
    if (b.sampleCount() > kMaxSamples)
        return fail("the BCC lattice " + dimsText(b.dims) + " exceeds the limit of " + std::to_string(kMaxSamples) +
                    " samples");
    return b;
}

Result<Volume> resample(const Volume& cc, const Lattice& target, ResampleFilter filter,
                        std::optional<VoxelType> outType, int threads)
{
    if (cc.lattice.grid != Grid::CC)
        return fail("resampling needs a CC volume, not " + std::string(gridName(cc.lattice.grid)));
    if (auto e = checkLattice(cc.lattice, "CC"); !e)
        return fail(e.error());
    if (cc.sampleCount() != cc.lattice.sampleCount())
        return fail("the volume has " + std::to_string(cc.sampleCount()) + " samples for a lattice of " +
                    dimsText(cc.lattice.dims));
    if (auto e = checkLattice(target, "target"); !e)
        return fail(e.error());
    const std::size_t coefBytes = cc.sampleCount() * sizeof(float);
    if (filter == ResampleFilter::CubicBSpline && coefBytes > kMaxResampleCoefficientBytes)
        return fail("B-spline resampling of " + dimsText(cc.lattice.dims) + " samples needs " +
                    std::to_string(coefBytes >> 20) + " MiB of coefficients, over the limit of " +
                    std::to_string(kMaxResampleCoefficientBytes >> 20) + " MiB");

    const int nt = threadCount(threads);
    Volume out;
    out.lattice = target;
    out.boxMin = cc.boxMin;
    out.boxMax = cc.boxMax;
    out.allocate(outType.value_or(cc.type()));

    auto fill = [&](const auto* data) {
        std::visit([&](auto& dst) { resampleInto(data, cc.lattice, target, filter, dst, nt); }, out.samples);
    };
    if (filter == ResampleFilter::CubicBSpline) {
        const std::vector<float> coef =
            std::visit([&](const auto& v) { return bsplineCoefficients(v, cc.lattice.dims, nt); }, cc.samples);
        fill(coef.data());
    } else {
        std::visit([&](const auto& v) { fill(v.data()); }, cc.samples);
    }
    out.updateRange();
    return out;
}

Result<Volume> resampleToBcc(const Volume& cc, ResampleFilter filter, std::optional<VoxelType> outType, int threads)
{
    auto lat = bccLatticeFor(cc.lattice);
    if (!lat)
        return fail(lat.error());
    return resample(cc, *lat, filter, outType, threads);
}

Result<ResampleError> resampleErrorOnMarschnerLobb(const Volume& ccMl, const Lattice& target, ResampleFilter filter,
                                                   int threads)
{
    auto out = resample(ccMl, target, filter, VoxelType::Float32, threads);
    if (!out)
        return fail(out.error());
    const std::vector<float>& v = out->floats();
    // Per plane sums, added in plane order: the figure does not depend on the thread count.
    struct Partial
    {
        double sum = 0.0, max = 0.0;
        std::size_t points = 0;
    };
    std::vector<Partial> planes(std::size_t(target.dims.z));
    const double eps = 1e-9;
    parallelFor(target.dims.z, threadCount(threads), [&](int k) {
        Partial& p = planes[std::size_t(k)];
        for (int j = 0; j < target.dims.y; ++j)
            for (int i = 0; i < target.dims.x; ++i) {
                const glm::ivec3 idx(i, j, k);
                const glm::dvec3 x = target.position(idx);
                if (glm::any(glm::greaterThan(glm::abs(x), glm::dvec3(1.0 + eps))))
                    continue;
                const double d = double(v[target.linearIndex(idx)]) - marschnerLobb(x);
                p.sum += d * d;
                p.max = std::max(p.max, std::abs(d));
                ++p.points;
            }
    });
    ResampleError e;
    double sum = 0.0;
    for (const Partial& p : planes) {
        sum += p.sum;
        e.max = std::max(e.max, p.max);
        e.points += p.points;
    }
    if (e.points == 0)
        return fail("the target lattice has no samples inside [-1,1]^3");
    e.rms = std::sqrt(sum / double(e.points));
    return e;
}

Result<ResampleError> resampleErrorOnMarschnerLobb(int N, ResampleFilter filter)
{
    auto cc = synthMarschnerLobb(Grid::CC, N);
    if (!cc)
        return fail(cc.error());
    auto bcc = syntheticLattice(Grid::BCC, N);
    if (!bcc)
        return fail(bcc.error());
    return resampleErrorOnMarschnerLobb(*cc, *bcc, filter);
}

Result<Volume> bsplineCoefficientVolume(const Volume& cc, int threads)
{
    if (cc.lattice.grid != Grid::CC)
        return fail("B-spline prefiltering needs a CC volume, not " + std::string(gridName(cc.lattice.grid)));
    if (cc.sampleCount() != cc.lattice.sampleCount())
        return fail("the volume has " + std::to_string(cc.sampleCount()) + " samples for a lattice of " +
                    dimsText(cc.lattice.dims));
    const std::size_t coefBytes = cc.sampleCount() * sizeof(double);
    if (coefBytes > kMaxResampleCoefficientBytes)
        return fail("B-spline prefiltering of " + dimsText(cc.lattice.dims) + " samples needs " +
                    std::to_string(coefBytes >> 20) + " MiB of coefficients, over the limit of " +
                    std::to_string(kMaxResampleCoefficientBytes >> 20) + " MiB");
    const int nt = threadCount(threads);
    const std::vector<double> coef =
        std::visit([&](const auto& v) { return bsplineCoefficients<double>(v, cc.lattice.dims, nt); }, cc.samples);
    Volume out;
    out.lattice = cc.lattice;
    out.boxMin = cc.boxMin;
    out.boxMax = cc.boxMax;
    auto& dst = out.samples.emplace<std::vector<float>>(coef.size());
    for (std::size_t i = 0; i < coef.size(); ++i)
        dst[i] = float(coef[i]);
    out.updateRange();
    return out;
}

} // namespace bccray
