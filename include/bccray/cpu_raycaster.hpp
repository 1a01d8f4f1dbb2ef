// cpu_raycaster.hpp - the CPU reference backend: the shared raymarch and schemes
// (shaders/shared/) compiled as C++, one thread per image band.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <bccray/gradients.hpp>
#include <bccray/render_setup.hpp>

namespace bccray {

struct RenderOutput
{
    int width = 0;
    int height = 0;
    std::vector<glm::vec4> pixels;      // row 0 at the top; rgb over the background, a: opacity
    std::vector<std::uint32_t> samples; // reconstructions evaluated per pixel
    std::vector<std::uint32_t> leapt;   // macrocells leapt over per pixel (empty-space skipping)

    std::uint64_t totalSamples() const;
    std::uint64_t totalLeapt() const;
};

// Renders `frame` (from prepareFrame, with the scheme it was prepared for, Frame::scheme) on
// `threads` threads (0: every core), at most one per 1024 rays: a small image is cast on the calling
// thread. The image does not depend on them.
RenderOutput renderCpu(const Volume& vol, const Frame& frame, int threads = 0);

// Ground truth: the same raymarch with the function `f` evaluated (in double) at every sample
// instead of a reconstruction. `frame` must be of a free-step scheme; it is post-classified even if
// the frame asks for pre-classification (the function has no lattice samples).
RenderOutput renderAnalytic(const Volume& vol, const Frame& frame, double (*f)(glm::dvec3), int threads = 0);

// The samples a post-classified dvr render classifies, and how many of them classify as fully
// transparent: what skipping perfect to the sample would leave out (bench --skipping reports it
// beside what the macrocells leave out). Counted without skipping, on one thread; zero for other
// modes and for pre-classification.
struct TransparencyCount
{
    std::uint64_t classified = 0, transparent = 0;
};
TransparencyCount countTransparentSamples(const Volume& vol, const Frame& frame);

// The transfer function's colour and opacity for `value` at the frame's step (rgb not yet
// opacity-weighted), as the shaders classify: what mip makes of a ray's maximum
// (compositeSegments).
glm::vec4 classifyCpu(const Frame& frame, float value);
// The same for a batch: out[i] for values[i] (min of the two sizes).
void classifyCpu(const Frame& frame, std::span<const float> values, std::span<glm::vec4> out);

// Evaluates `scheme` at world positions (for tests and probing) with the lattice and shear frame of
// `at` (probeFrame()); threads = 0 uses every core. With a frame: its scheme (Frame::scheme())
// in its lattice and shear frame.
std::vector<float> probeCpu(const Volume& vol, const ProbeFrame& at, Scheme scheme,
                            const std::vector<glm::vec3>& worldPoints, int threads = 0);
std::vector<float> probeCpu(const Volume& vol, const Frame& frame, const std::vector<glm::vec3>& worldPoints);

// The scheme evaluated at lattice coordinates q directly (CC voxels, or BCC half cube sides), so
// tests can probe exact lattice points without a world-to-lattice rounding.
float reconstructAtLattice(const Volume& vol, Scheme scheme, glm::vec3 q, ShearFrame shear = {});

// The gradient the shading uses (the box spline's analytic one; for the other schemes central
// differences one lattice unit apart; in world units) at a world position, with the lattice and shear frame of probeFrame(vol, shear).
// With `lattice` (latticeGradients(vol)): the lattice gradients reconstructed by the scheme, as
// Gradients::Lattice shades (their scale divided out).
glm::vec3 gradientCpu(const Volume& vol, Scheme scheme, glm::vec3 worldPoint, ShearFrame shear = {},
                      const LatticeGradients* lattice = nullptr);

} // namespace bccray
