// resample.hpp - CC -> BCC (or any lattice) resampling: a separable reconstruction of the CC volume
// evaluated at every sample of a target lattice (the paper's BCC datasets were resampled from CC
// ones).
//
// Filters, all interpolating and evaluated in double:
//  - Linear: trilinear (2 taps per axis); reproduces polynomials of degree 1.
//  - CatmullRom: Keys' cubic with a = -1/2 (4 taps per axis); reproduces degree 2.
//  - CubicBSpline (default): cubic B-spline interpolation (4 taps per axis) of coefficients from
//    the exact recursive prefilter of Unser et al. (1991): per axis, a causal and an anti-causal
//    first-order filter with pole z = sqrt(3) - 2 and gain 6; reproduces degree 3.
//
// Borders. Target positions are clamped to the CC sample box per axis, so beyond it the
// reconstruction is extended constantly (bccLatticeFor's lattice reaches at most 0.29 T past it).
// Inside the box, taps beyond the last sample read
//  - the border sample (Linear, CatmullRom: constant extension, as shaders/shared/lattice.h);
//  - the mirrored coefficient (CubicBSpline): the prefilter's initial values assume the
//    mirror-symmetric extension f[-k] = f[k] (whole-sample symmetry, the standard), and evaluating
//    with the same extension is what makes the spline interpolate the border samples. The price:
//    near the border the spline is that of the mirrored data (a ramp does not stay a ramp); the
//    deviation decays by |z| = 0.268 per sample inward (1e-7 of it after 12 samples).
//
// Memory: CubicBSpline keeps one float coefficient per CC sample (the prefilter runs in double
// along each line; the three passes round to float), besides the input and the output; inputs
// whose coefficients would exceed kMaxResampleCoefficientBytes are refused.
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>

#include "lattice.hpp"
#include "result.hpp"
#include "volume.hpp"

namespace bccray {

enum class ResampleFilter
{
    Linear,
    CatmullRom,
    CubicBSpline,
};

inline constexpr ResampleFilter kResampleFilters[] = {ResampleFilter::Linear, ResampleFilter::CatmullRom,
                                                      ResampleFilter::CubicBSpline};

std::string_view resampleFilterName(ResampleFilter f); // "linear", "catmull-rom", "bspline3"
std::optional<ResampleFilter> resampleFilterFromName(std::string_view name);

// Largest B-spline coefficient copy resample() allocates: 2 GiB of float, 2^29 samples (812^3).
inline constexpr std::size_t kMaxResampleCoefficientBytes = std::size_t(2) << 30;

// The BCC lattice for a CC lattice by the paper's dimension rule (docs/reference.md#equivalent-resolution): dims
// (Nx, Ny, Nz) -> floor(Nx/sqrt2) x floor(Ny/sqrt2) x floor(sqrt2*Nz) (z counts the planes of both
// cosets), cube side a = sqrt2*T per axis, same origin: about the same physical extent at 70.7% of
// the samples. Errors: not a CC lattice, a resulting dim < 2, more than kMaxSamples samples.
Result<Lattice> bccLatticeFor(const Lattice& cc);

// Evaluates the filter's reconstruction of the CC volume `cc` at every sample of `target` (CC or
// BCC). The output has voxel type `outType` (default: the input's); integer outputs are rounded to
// nearest (ties away from zero), clamped to the type's range, NaN -> 0; float outputs are the double
// result rounded to float. threads: 0 (or negative) = hardware_concurrency, at most 8; the work is
// split by target planes (and by lines for the prefilter); the result does not depend on it. The
// result keeps cc's rendered box (boxMin/boxMax) and has its range updated.
// Errors: cc not CC or inconsistent (sample count, spacing), target empty or over kMaxSamples,
// B-spline coefficients over kMaxResampleCoefficientBytes.
Result<Volume> resample(const Volume& cc, const Lattice& target, ResampleFilter filter = ResampleFilter::CubicBSpline,
                        std::optional<VoxelType> outType = std::nullopt, int threads = 0);

// The cubic B-spline interpolation coefficients of a CC volume as a float32 volume on the same
// lattice and box: the prefilter above (pole sqrt(3) - 2, gain 6, mirror boundary) along x, y and z,
// in double throughout, rounded to float once. Evaluated with the cubic B-spline and the same mirror
// extension (the CC bspline scheme) it interpolates the samples. Errors: not a CC volume, more than
// kMaxResampleCoefficientBytes of double coefficients (2^28 samples).
Result<Volume> bsplineCoefficientVolume(const Volume& cc, int threads = 0);

// resample(cc, bccLatticeFor(cc.lattice), ...).
Result<Volume> resampleToBcc(const Volume& cc, ResampleFilter filter = ResampleFilter::CubicBSpline,
                             std::optional<VoxelType> outType = std::nullopt, int threads = 0);

// Resampling error on Marschner-Lobb: (resampled - f) over the target samples inside [-1,1]^3, f
// evaluated in double at those points (what synthMarschnerLobb stores there, before its rounding
// to float).
struct ResampleError
{
    double rms = 0.0;
    double max = 0.0;
    std::size_t points = 0;
};

// `ccMl` is a CC Marschner-Lobb volume (synthMarschnerLobb(Grid::CC, N)); the output is float32.
Result<ResampleError> resampleErrorOnMarschnerLobb(const Volume& ccMl, const Lattice& target, ResampleFilter filter,
                                                   int threads = 0);

// The table in docs/benchmarks.md#real-volumes-colin27-and-resampling: ML sampled on the fine CC
// lattice at resolution N, resampled to the BCC lattice syntheticLattice(Grid::BCC, N) (the one
// synthMarschnerLobb(Grid::BCC, N) samples), error against ML at those BCC points inside [-1,1]^3.
Result<ResampleError> resampleErrorOnMarschnerLobb(int N, ResampleFilter filter);

} // namespace bccray
