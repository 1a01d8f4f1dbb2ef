// prefilter.hpp - the volume a scheme renders. Most schemes interpolate the lattice samples
// themselves; the CC bspline scheme interpolates cubic B-spline coefficients, computed once on the
// CPU from the samples (bsplineCoefficientVolume, engine/resample.hpp: Unser's recursive
// prefilter, pole z = sqrt(3) - 2, per axis, mirror boundary, in double, stored as float32). Both
// backends render the same coefficient volume, so Vulkan and CPU images stay bit-identical; the
// bccray command (render, probe, accuracy, bench) prepares it wherever it pairs a volume with a
// scheme, and so must an embedding application.
#pragma once

#include "render_setup.hpp"
#include "result.hpp"
#include "volume.hpp"

namespace bccray {

// `vol` unchanged (a copy) for a scheme without prefilter, its float32 B-spline coefficient volume
// for one with (schemeNeedsPrefilter). threads: 0 = every core (the result does not depend on it).
Result<Volume> prefilterFor(const Volume& vol, Scheme scheme, int threads = 0);

} // namespace bccray
