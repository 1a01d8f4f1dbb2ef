// accuracy.hpp - reconstruction error against the Marschner-Lobb function (docs/reference.md#error-protocol):
// RMS and max of (reconstruction - f) over uniform random points in [-1,1]^3, fixed seed.
#pragma once

#include <cstdint>
#include <vector>

#include "render_setup.hpp"

namespace bccray {

struct ReconstructionError
{
    double rms = 0.0;
    double max = 0.0;
    std::size_t points = 0;
};

// Uniform random points in [-1,1]^3 from a fixed 64-bit generator (splitmix64), identical on
// every platform for a given seed.
std::vector<glm::vec3> randomDomainPoints(std::size_t count, std::uint64_t seed);

// Error of `scheme` on `vol` (a synthetic ML volume) at `points`, given the values the scheme
// produced there (from either backend).
ReconstructionError reconstructionError(const std::vector<glm::vec3>& points, const std::vector<float>& values);

// The cube side factor that gives a BCC lattice the CC lattice's sample density (a^3 = 2 T^3),
// relative to the equivalent a = sqrt(2) T: 2^(1/3) / sqrt(2).
double bccSameSamplesScale();

} // namespace bccray
