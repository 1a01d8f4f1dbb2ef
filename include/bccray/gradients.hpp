// gradients.hpp - the lattice gradients: one gradient per lattice sample, estimated from its
// nearest neighbours. Shading with them (RenderSettings::gradients = Gradients::Lattice,
// `--gradients lattice`) reconstructs the three components with the render's scheme, at the same
// weights as the value, instead of six more reconstructions for central differences; the images
// differ from the default's within the bound that tests/test_gradients.cpp checks
// (docs/design.md#lattice-gradients).
#pragma once

#include <cstdint>
#include <vector>

#include <bccray/volume.hpp>

namespace bccray {

// Per stored sample, in storage order, one 32-bit word: x, y, z of the gradient in lattice units
// divided by `scale`, the power of two at or above the largest |component| over the volume
// (shading needs the direction only; a power of two, so that a block of the volume, whose own may
// be another, keeps the same mantissas and normals), as three
// 9-bit two's-complement mantissas with a shared exponent (encodeGradient): the largest component
// of each sample keeps 8 bits, the others as many as it leaves them, from 1 down to 2^-32 of the
// volume's largest. The device reads them as an R32_UINT texel buffer, the CPU reference decodes
// the same bits (gradientComponent, shaders/shared/voxel.h: decodeGradient): the two agree exactly.
// Both estimators are fourth-order (errors O(h^4) for smooth data), from the samples alone:
//  - CC: (8 (f(i+1) - f(i-1)) - (f(i+2) - f(i-2))) / 12 per axis;
//  - BCC: (4 G1 + G2 - 2 G3) / 3 of the second-order estimates of three shells of neighbours
//    (the 8 nearest, the 6 along the axes, the 12 at (2, 2, 0); engine/gradients.cpp derives it).
// On Marschner-Lobb N = 64 their normals are closer to the analytic gradient than the default's
// central differences of the reconstruction (tests/test_gradients.cpp). Neighbours outside the
// lattice are clamped to its border, as the schemes clamp. Built on the CPU, on every core.
struct LatticeGradients
{
    std::vector<std::uint32_t> words; // 1 per sample
    double scale = 0.0;                // the divisor (0: a constant volume, every gradient is 0)
};

LatticeGradients latticeGradients(const Volume& vol, int threads = 0);

// One gradient's word: mantissas m_c (bits 9c .. 9c + 8) and exponent e (bits 27-31), each
// component m_c 2^(e - 38), rounded to nearest. g's components must lie in [-1, 1].
std::uint32_t encodeGradient(glm::dvec3 g);
// Component c (0: x, 1: y, 2: z) of such a word, exactly.
float gradientComponent(std::uint32_t word, int c);

// An IEEE half float's value (exact: every half is a float).
float halfToFloat(std::uint16_t h);

} // namespace bccray
