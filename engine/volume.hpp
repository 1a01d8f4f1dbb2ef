// volume.hpp - a scalar volume on one lattice, float32 samples in one flat array in the lattice's
// linear order, plus the world box that is rendered.
#pragma once

#include <vector>

#include "lattice.hpp"
#include "result.hpp"

namespace bccray {

struct Volume
{
    Lattice lattice;
    std::vector<float> data;   // lattice.sampleCount() samples, index lattice.linearIndex()
    glm::dvec3 boxMin{0.0};    // rendered region (world); for synthetic volumes the function's domain
    glm::dvec3 boxMax{0.0};
    float minValue = 0.0f;     // range of data, set by updateRange()
    float maxValue = 0.0f;

    void updateRange();
    // Stored samples inside the rendered box (for synthetic volumes: the samples that represent the
    // domain, without the padding).
    std::size_t samplesInBox() const;
    double boundingRadius() const; // half the diagonal of the rendered box
    glm::dvec3 boxCenter() const;
};

// Marschner-Lobb test function (REFERENCE.md section 2): alpha = 0.25, f_M = 6, domain [-1,1]^3.
double marschnerLobb(glm::dvec3 p);

// Padding of synthetic lattices beyond [-1,1]^3, in equivalent CC voxels: wider than the support of
// every reconstruction kernel bccray has or plans (the widest, BCC's quintic box spline, reaches
// 2a = 2.83 T), so reconstruction inside the domain never touches the lattice border.
inline constexpr double kSyntheticPadCC = 4.0;

// Most samples a volume may have: shared code indexes them with 32-bit ints, and 2^30 float samples
// are 4 GiB.
inline constexpr std::size_t kMaxSamples = std::size_t(1) << 30;

// Lattice for the synthetic resolution N over [-1,1]^3: CC spacing T = 2/N with samples at
// -1 + T*i; BCC cube side a = sqrt(2)*T with primary points at -1 + a*i. Padded by kSyntheticPadCC.
// bccScale multiplies a (1 gives the equivalent BCC; 2^(1/3)/sqrt(2) gives the CC sample density).
Result<Lattice> syntheticLattice(Grid grid, int N, double bccScale = 1.0);

// Samples the Marschner-Lobb function on the lattice; the rendered box is [-1,1]^3.
Result<Volume> synthMarschnerLobb(Grid grid, int N, double bccScale = 1.0);

} // namespace bccray
