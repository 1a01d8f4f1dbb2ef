// prefilter.hpp - the volume a scheme renders. Most schemes interpolate the lattice samples
// themselves; three interpolate coefficients computed once on the CPU from the samples, in double,
// stored as float32:
//  - CC bspline: cubic B-spline coefficients (bsplineCoefficientVolume, engine/resample.hpp:
//    Unser's recursive prefilter, pole z = sqrt(3) - 2, per axis, mirror boundary);
//  - BCC box-spline-qi: quasi-interpolation coefficients for the quintic 8-direction box spline
//    (shaders/shared/recon_box.h), c_k = f_k - (1/12) sum over the 8 nearest neighbours n of
//    (f_n - f_k), i.e. (1 - (s^2/2) Lap) f with the spline's per-axis variance s^2 = a^2/6 and
//    the neighbours' discrete Laplacian (exact for cubics). Then the reconstruction reproduces every
//    cubic polynomial (the spline's smoothing is undone to second order): fourth-order
//    approximation. It does not interpolate.
//  - BCC box-spline: interpolation coefficients for the same spline, the solution of
//    sum_k c_k phi(j - k) = f_j at every lattice point j (phi: 2/5 at 0, 1/20 at the 8 nearest
//    neighbours, 1/30 at the 6 second ones), by Richardson iteration from the quasi-interpolant
//    (step 5/3; the system's symbol lies in [1/5, 1], so each pass removes a third of the error),
//    until every residual is below 1e-9 of the largest sample: about 40 passes of a 15-point
//    stencil (38 for Marschner-Lobb N = 64). Also fourth order (it reproduces cubics too), with a far smaller error constant.
//  For both, neighbours beyond the border are the clamped ones the renderer reads. Both
// backends render the same coefficient volume, so Vulkan and CPU images stay bit-identical; the
// bccray command (render, probe, accuracy, bench) prepares it wherever it pairs a volume with a
// scheme, and so must an embedding application.
#pragma once

#include <bccray/render_setup.hpp>
#include <bccray/error.hpp>
#include <bccray/volume.hpp>

namespace bccray {

// `vol` unchanged (a copy) for a scheme without prefilter, its float32 B-spline coefficient volume
// for one with (schemeNeedsPrefilter). threads: 0 = every core (the result does not depend on it).
Result<Volume> prefilterFor(const Volume& vol, Scheme scheme, int threads = 0);

} // namespace bccray
