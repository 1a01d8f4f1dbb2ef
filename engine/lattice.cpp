#include "lattice.hpp"

#include <cmath>

namespace bccray {

std::string_view gridName(Grid g)
{
    return g == Grid::CC ? "cc" : "bcc";
}

std::size_t Lattice::sampleCount() const
{
    return std::size_t(dims.x) * std::size_t(dims.y) * std::size_t(dims.z);
}

std::size_t Lattice::linearIndex(glm::ivec3 idx) const
{
    return (std::size_t(idx.z) * std::size_t(dims.y) + std::size_t(idx.y)) * std::size_t(dims.x) +
           std::size_t(idx.x);
}

glm::ivec3 Lattice::indexOf(std::size_t linear) const
{
    const std::size_t nx = std::size_t(dims.x), ny = std::size_t(dims.y);
    return glm::ivec3(int(linear % nx), int((linear / nx) % ny), int(linear / (nx * ny)));
}

glm::dvec3 Lattice::position(glm::ivec3 idx) const
{
    if (grid == Grid::CC)
        return origin + spacing * glm::dvec3(idx);
    const double odd = (idx.z & 1) ? 0.5 : 0.0;
    return origin + spacing * glm::dvec3(idx.x + odd, idx.y + odd, 0.5 * idx.z);
}

glm::dvec3 Lattice::latticeScale() const
{
    return grid == Grid::CC ? 1.0 / spacing : 2.0 / spacing;
}

glm::dvec3 Lattice::ccEquivalentSpacing() const
{
    return grid == Grid::CC ? spacing : spacing / std::sqrt(2.0);
}

glm::dvec3 Lattice::boundsMin() const
{
    return origin;
}

glm::dvec3 Lattice::boundsMax() const
{
    if (grid == Grid::CC)
        return origin + spacing * glm::dvec3(dims - 1);
    // Secondary points reach half a cube beyond the last primary column in x and y.
    const double half = dims.z > 1 ? 0.5 : 0.0;
    return origin + spacing * glm::dvec3(dims.x - 1 + half, dims.y - 1 + half, 0.5 * (dims.z - 1));
}

} // namespace bccray
