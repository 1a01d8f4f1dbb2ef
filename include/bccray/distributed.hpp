// <bccray/distributed.hpp> - sort-last data-parallel rendering (docs/distributed.md): the lattice
// split into blocks by a k-d tree of axis-aligned planes, each block rendered on its own, on either
// backend, from its samples and the ghost samples around them, and the blocks' ray segments
// composited in visibility order. Nothing here communicates: <bccray/mpi.hpp> runs it over MPI,
// and a test or an application may render every block in one process.
//
// What a block renders is what the whole lattice would, sample for sample: a block's frame keeps
// the whole lattice's positions and clamps (its samples are read at index - storedLo,
// shaders/shared/params.h: storage), the whole volume's rendered box and camera, and takes the
// samples of each ray that lie in its owned box (shaders/shared/ray_range.h: ownedRange), so the
// blocks of a decomposition take every sample of every ray exactly once. Per mode:
//  - mip: each block's maximum; the largest is classified once: the single render's pixel, bit
//    for bit.
//  - iso: each block finds the first crossing among its samples (the sample before its first one
//    opens the interval); the front-most block's hit is the single render's, bit for bit.
//  - dvr: each block composites its samples front to back from zero opacity; the segments are
//    composited front to back. Float rounding differs from the single render's sample-by-sample
//    sum by a few ulps. Early ray termination applies within a block and between segments. Where
//    the single render stops inside a segment that has segments in front of it, the segment also
//    holds what the single render left out behind that point (at most 1 - ert in each channel):
//    restartOpacities finds those pixels, and the block renders them again with the opacity at
//    which the whole ray stops (restartFrame, mergeRestart); then the segment holds the single
//    render's samples (docs/distributed.md derives the bounds; the tests check them).
// Prefiltered schemes (schemeNeedsPrefilter): a block's coefficients come from its own samples
// with a wider margin (ghostSamples); they match the whole volume's within the prefilter's decay.
#pragma once

#include <cstddef>
#include <span>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include <bccray/error.hpp>
#include <bccray/lattice.hpp>
#include <bccray/render_setup.hpp>
#include <bccray/volume.hpp>

namespace bccray {

// One block of a decomposition.
struct Block
{
    glm::ivec3 lo{0}, hi{0};             // the lattice indices whose cells it owns, [lo, hi)
    glm::ivec3 storedLo{0}, storedHi{0}; // with the ghost samples: what its volume holds, [lo, hi)
    glm::dvec3 ownedMin{0.0};            // the world box whose ray samples it takes, [min, max) per
    glm::dvec3 ownedMax{0.0};            // axis; +-kUnbounded on the lattice's outer faces
};

inline constexpr double kUnbounded = 3.0e38;

// A k-d tree node: a split (axis >= 0) of its region at a world plane into the low side (below
// the plane) and the high side, or a leaf (axis < 0) holding one block.
struct KdNode
{
    int axis = -1;
    double plane = 0.0;
    int low = -1, high = -1; // child nodes
    int block = -1;          // leaf: its block
};

struct Decomposition
{
    Lattice lattice;                     // the whole lattice
    glm::dvec3 boxMin{0.0}, boxMax{0.0}; // the whole volume's rendered box
    glm::ivec3 ghost{0};                 // ghost samples per side, as asked
    std::vector<Block> blocks;
    std::vector<KdNode> nodes; // nodes[0]: the root
};

// The ghost samples per side (storage indices: for BCC, x and y count both cosets' columns, z
// planes) a block needs for `scheme` under `s`: the scheme's support, the central differences of
// its normals and of lattice gradients, the sample before a block's first (iso, refinement) one
// step away, one more for rounding, and for prefiltered schemes the prefilter's margin. Errors: a
// step that is not a positive number, a scheme not of the lattice's grid.
Result<glm::ivec3> ghostSamples(const Lattice& lattice, Scheme scheme, const RenderSettings& s);

// Splits the lattice into `blocks` blocks (1..4096) by recursive bisection along the longest
// axis (world extent), each split dividing the samples in proportion to the blocks on each side
// (BCC z splits fall between plane pairs). Errors: a count outside 1..4096, or more blocks than
// the lattice has cells to give (every block owns at least one index per axis).
Result<Decomposition> decompose(const Lattice& lattice, glm::dvec3 boxMin, glm::dvec3 boxMax, int blocks,
                                glm::ivec3 ghost);

// The blocks [first, last) of `blocks` that rank `rank` of `ranks` renders where each rank takes
// a run of consecutive blocks (neighbours in the k-d tree), as evenly as the counts allow.
std::pair<int, int> blocksOfRank(int blocks, int ranks, int rank);

// The blocks front to back as seen from `eye` (the camera's position): valid for every ray from
// it, each ray meeting the blocks in this order (a ray crosses each split plane once).
std::vector<int> visibilityOrder(const Decomposition& d, glm::dvec3 eye);

// The lattice of block `b`'s stored samples (dims storedHi - storedLo, origin at storedLo's
// position), and the block's volume from a whole one: its samples copied, the whole volume's
// rendered box and range kept (tests, and a process that holds the whole volume).
Lattice blockLattice(const Decomposition& d, int b);
Result<Volume> extractBlock(const Volume& whole, const Decomposition& d, int b);

// The frame block `b` renders: prepareFrame's for its volume (a Volume on blockLattice(d, b),
// with the whole volume's rendered box and, for the same transfer-function table, range), with
// the whole lattice's positions, the block's storage and owned box, and no background
// (compositeSegments adds it). Errors: prepareFrame's, and a volume that is not the block's.
Result<Frame> prepareBlockFrame(const Volume& block, const Decomposition& d, int b, const TransferFunction& tf,
                                const RenderSettings& s, Scheme scheme, const MacrocellGrid* cells = nullptr);

// Composites the segments of one image (or of one band of its pixels: every span the same
// length), given front to back, into `out`: the single render's pixels, over `background` (the
// RenderSettings'). `frame`: any block's frame of this render (its mode, early-termination
// opacity and, for mip, transfer function). Errors: spans of different lengths, none.
Result<void> compositeSegments(const Frame& frame, glm::dvec3 background,
                               std::span<const std::span<const glm::vec4>> frontToBack, std::span<glm::vec4> out);

// dvr with early termination (ert < 1). The opacity at which a segment composited behind `front`
// brings the ray to ert: 1 - (1 - front)(1 - a) >= ert where a >= this (0 where front >= ert;
// above 1 without early termination). compositeSegments stops after the segment that reaches it.
float segmentStopOpacity(float front, float ert);

// The restart pass. For segments front to back (as compositeSegments takes them), fills
// `opacities[j]` (one span per segment, of its size) with, per pixel, the opacity at which segment
// j's block must stop when it renders that pixel again, or -1 where the segment stands as it is;
// returns whether any pixel must be rendered again (never for mip, iso, or without early
// termination). `frame`: any block frame of the render.
Result<bool> restartOpacities(const Frame& frame, std::span<const std::span<const glm::vec4>> frontToBack,
                              std::span<const std::span<float>> opacities);

// The frame that renders block frame `blockFrame`'s pixels again with their own early-termination
// opacities (width * height, from restartOpacities; negative: the pixel takes no sample), and the
// segment with those pixels replaced by the restarted ones. Errors: not a dvr block frame, sizes,
// opacities outside (0, 1].
Result<Frame> restartFrame(const Frame& blockFrame, std::span<const float> opacities);
Result<void> mergeRestart(std::span<glm::vec4> segment, std::span<const glm::vec4> restarted,
                          std::span<const float> opacities);

} // namespace bccray
