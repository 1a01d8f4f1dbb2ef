// macrocells.hpp - empty-space skipping: a coarse grid of blocks over the lattice, each holding the
// range of the samples that a reconstruction anywhere in the block can read, and from it, per
// frame, which blocks a ray may leap over without changing the image, as a distance map.
//
// Blocks are cubes of cellSize lattice units (CC voxels, or BCC half cube sides) in lattice
// coordinates q: block c covers c*cellSize <= q < (c+1)*cellSize on each axis; the first and the
// last block of an axis extend to infinity (points outside the lattice read its border samples).
// A block's range is the minimum and maximum of every stored sample whose lattice position lies
// within the margins of the block: the reach of the scheme's footprint from a point of the block,
// per axis (macrocellMargins; docs/design.md#empty-space-skipping has the table). Nothing is added
// for rounding: a ray leaves out only samples whose own lattice coordinates, as their
// reconstruction computes them, lie in the blocks it leaps (shared/skipping.h checks each leap). A
// grid built with the grid's margins, the widest of its schemes', serves every scheme of the volume
// and every view; one built for a scheme skips more, and one built for a scheme and a stack axis
// more still (the BCC schemes that interpolate between the planes of a stack: sheared, bilinear,
// bilinear-mid). The range is widened by a relative 1e-5 so that interpolation rounding stays
// inside it too. A scheme with negative weights (catmull-rom) can leave its samples' range:
// macrocellRange() widens a block's range about its centre by the scheme's weight bound
// (schemeWeightBound).
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include <bccray/volume.hpp>

namespace bccray {

struct Frame;
enum class Scheme;

// Lattice units a block's range reaches below and above the block, per axis.
struct MacrocellMargins
{
    glm::ivec3 below{0}, above{0};

    bool operator==(const MacrocellMargins&) const = default;
    // Whether a grid with these margins holds what `need` reads (at least as wide on every axis).
    bool holds(const MacrocellMargins& need) const
    {
        return glm::all(glm::greaterThanEqual(below, need.below)) && glm::all(glm::greaterThanEqual(above, need.above));
    }
};

struct MacrocellGrid
{
    glm::ivec3 cells{0}; // blocks along x, y, z
    int cellSize = 0;    // lattice units per block edge
    MacrocellMargins margins; // what the ranges reach beyond each block (buildMacrocells)
    std::vector<float> lo, hi; // widened range per block, index (z*cells.y + y)*cells.x + x
                               // (-inf/+inf for a block that reads a NaN or an infinity)

    std::size_t count() const { return lo.size(); }
};

// Block edge for a grid (lattice units).
int macrocellSize(Grid g);
// A scheme's margins: the reach of its footprint. The schemes that interpolate between the planes
// of a stack (BCC sheared, bilinear, bilinear-mid) reach less along the stack axis, the frame's
// shear axis (Frame::shear.axis, shearFrameWithOverrides); stackAxis -1 (any view) gives their
// widest, and other schemes ignore it.
MacrocellMargins macrocellMargins(Scheme s, int stackAxis = -1);
// The largest of the grid's schemes' margins: a grid built with them serves every scheme.
MacrocellMargins macrocellMargins(Grid g);
// Blocks along each axis for a lattice (at least one).
glm::ivec3 macrocellCount(const Lattice& l);

// One pass over the samples, with the grid's margins (for every scheme of the grid), one scheme's
// for any view (narrower where its footprint is: more cells can be skipped), or one scheme's for
// one stack axis (stackAxis 0, 1, 2; narrower still for the schemes with a stack). prepareFrame
// accepts a grid whose margins hold the scheme's for the frame's stack axis.
MacrocellGrid buildMacrocells(const Volume& vol);
MacrocellGrid buildMacrocells(const Volume& vol, Scheme scheme, int stackAxis = -1);

// What the render shader tests per block for the frame's mode (RenderParams.macro):
//   dvr: 1 where some point of the block can get a non-zero opacity at any refinement level of the
//        frame's table (post-classified: an interpolated value in the range; pre-classified: a
//        sample in the range), else 0;
//   iso: 1 where the isovalue lies in the block's range, else 0 (a ray crossing no surface there);
//   mip: the block's maximum (a ray skips blocks that cannot raise its maximum).
// A block is skipped where its entry is below the ray's threshold (0.5 for dvr and iso, the running
// maximum for mip).
std::vector<float> macrocellOccupancy(const MacrocellGrid& grid, const Frame& frame, Scheme scheme);

// The range of the values that `scheme` can reconstruct anywhere in block `cell`: the block's
// sample range [c - h, c + h], widened to [c - L h, c + L h] for L = schemeWeightBound(scheme) > 1
// (and by a further relative 1e-5 for the rounding of such a sum). x: low, y: high.
glm::vec2 macrocellRange(const MacrocellGrid& grid, std::size_t cell, Scheme scheme);

// The distance map the render shader leaps with (dvr, iso), from an occupancy of 0 (skippable)
// and 1 per cell: -d for a skippable cell whose nearest occupied cell is d cells away in the
// Chebyshev metric (every cell within d - 1 of it on each axis is skippable, so that one lookup
// gives a leap across that cube), +e for an occupied cell whose nearest skippable cell is e away
// (the ray marches at least to the edge of that cube before it tests again). Without a cell of
// the other kind, the distance is the largest cell count of an axis (a cube over the whole grid).
// Distances are capped at kMacrocellDistanceCap (a smaller distance vouches for fewer cells, so
// the map stays true). Empty where the occupancy does not hold one entry per cell.
inline constexpr int kMacrocellDistanceCap = 254;
std::vector<float> macrocellDistances(const std::vector<float>& occupancy, glm::ivec3 cells);

// The box, in lattice coordinates, of the occupied cells (the outer cells extending to infinity):
// every sample that can change the image lies inside it. An occupancy without one entry per cell
// gives an empty box.
struct MacrocellBounds
{
    bool empty = true; // no cell is occupied
    glm::vec3 lo{0.0f}, hi{0.0f};
};
MacrocellBounds macrocellBounds(const std::vector<float>& occupancy, const MacrocellGrid& grid);

} // namespace bccray
