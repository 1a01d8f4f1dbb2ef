// scenes.hpp - test volumes and transfer functions that several test files render: a ball of
// data in air (most of the box empty, most macrocells skippable) and a function that keeps the air
// transparent.
#pragma once

#include <cmath>
#include <vector>

#include <doctest/doctest.h>

#include "transfer_function.hpp"
#include "volume.hpp"

namespace bccray::test {

// A ball of data in air: inside r < 0.55 a rippled ramp, outside zero, so that most of the box is
// empty space and most macrocells can be skipped.
inline double ball(glm::dvec3 p)
{
    const double r = glm::length(p);
    if (r >= 0.55)
        return 0.0;
    return (1.0 - r / 0.55) * (0.7 + 0.3 * std::sin(7.0 * p.x) * std::cos(5.0 * p.y));
}

inline Volume ballVolume(Grid grid, int N)
{
    auto lat = syntheticLattice(grid, N);
    REQUIRE(lat.ok());
    Volume vol;
    vol.lattice = *lat;
    vol.boxMin = glm::dvec3(-1.0);
    vol.boxMax = glm::dvec3(1.0);
    auto& data = vol.samples.emplace<std::vector<float>>(vol.lattice.sampleCount());
    for (std::size_t i = 0; i < data.size(); ++i)
        data[i] = float(ball(vol.lattice.position(vol.lattice.indexOf(i))));
    vol.updateRange();
    return vol;
}

// Air transparent: zero opacity up to 0.05, then a ramp.
inline TransferFunction airTransparent(double scale = 1.0)
{
    TransferFunction tf;
    tf.points = {{0.0, {0, 0, 0, 0}},
                 {0.05 * scale, {0, 0, 0, 0}},
                 {0.3 * scale, {1.0, 0.6, 0.3, 0.15}},
                 {0.6 * scale, {0.9, 0.9, 0.5, 0.5}},
                 {1.0 * scale, {1, 1, 1, 0.9}}};
    return tf;
}

} // namespace bccray::test
