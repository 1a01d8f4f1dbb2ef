// lattice.hpp - CC and BCC lattices: dimensions, placement and the one index <-> position mapping.
//
// CC: sample (i,j,k) at origin + spacing*(i,j,k).
// BCC (stack of planes along z, Theussl et al. 2001): with cube side a = spacing,
//   even k: primary point   at origin + a*(i,       j,       k/2)
//   odd k:  secondary point at origin + a*(i + 1/2, j + 1/2, k/2)
// Both: linear index (k*ny + j)*nx + i. The shaders use the same mapping (shaders/shared/lattice.h),
// in lattice units: CC voxels for CC, half cube sides for BCC.
#pragma once

#include <cstddef>
#include <string_view>

#include <glm/glm.hpp>

namespace bccray {

enum class Grid
{
    CC,
    BCC,
};

std::string_view gridName(Grid g);

struct Lattice
{
    Grid grid = Grid::CC;
    glm::ivec3 dims{0};      // stored samples along x, y, z (for BCC, z counts planes of both cosets)
    glm::dvec3 origin{0.0};  // world position of index (0,0,0)
    glm::dvec3 spacing{1.0}; // CC: voxel spacing T; BCC: cube side a (per axis, for anisotropic data)

    std::size_t sampleCount() const;
    std::size_t linearIndex(glm::ivec3 idx) const;
    glm::ivec3 indexOf(std::size_t linear) const;
    // World position of the stored sample idx.
    glm::dvec3 position(glm::ivec3 idx) const;
    // Factor from world offsets to lattice units: 1/T for CC, 2/a for BCC.
    glm::dvec3 latticeScale() const;
    // The CC spacing this lattice is equivalent to (a = sqrt(2)*T), per axis. Steps are expressed in
    // multiples of it (docs/reference.md#equivalent-resolution, #steps).
    glm::dvec3 ccEquivalentSpacing() const;
    // Bounding box of the stored samples.
    glm::dvec3 boundsMin() const;
    glm::dvec3 boundsMax() const;
};

} // namespace bccray
