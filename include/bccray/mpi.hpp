// <bccray/mpi.hpp> - distributed rendering over MPI (target bccray::mpi, built where MPI is found):
// the compositing of <bccray/distributed.hpp>'s segments between the ranks of the application's
// communicator, and agreement on errors, so that a rank that fails ends every rank with its one
// error line instead of leaving the others waiting in a collective.
//
// Each rank renders one or more blocks of the decomposition (on its own device, or the CPU
// backend; blocksOfRank is one assignment) and passes their segments here. The calls are
// collective over `comm`: every rank calls them in the same order.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <mpi.h>

#include <bccray/distributed.hpp>
#include <bccray/error.hpp>

namespace bccray::mpi {

// How the segments reach the ranks that composite them (docs/distributed.md measures both):
//  - DirectSend: the image is cut into one band of rows per rank; every rank sends each band of
//    its segment to the band's rank (MPI_Alltoallv), which composites that band; the root gathers
//    the bands. Each rank sends and receives about one image; the compositing is spread.
//  - Gather: every segment goes to the root, which composites the whole image.
enum class Method
{
    DirectSend,
    Gather,
};

struct CompositeStats
{
    double seconds = 0.0;          // this rank, from the call to the image being at the root
    double exchangeSeconds = 0.0;  // of which in MPI calls
    double restartSeconds = 0.0;   // of which rendering pixels again (the restart pass)
    std::uint64_t bytesSent = 0;   // by this rank
    std::uint64_t bytesReceived = 0;
    std::uint64_t restartedPixels = 0; // this rank's pixels rendered again
};

// Renders a restart frame (<bccray/distributed.hpp>: restartFrame) of block `block`, one of this
// rank's, on the rank's backend as it rendered the block's frame: its pixels (width * height).
using Rerender = std::function<Result<std::vector<glm::vec4>>(const Frame& restart, int block)>;

// One of this rank's blocks: its index in the decomposition, its frame (prepareBlockFrame) and
// the segment rendered from it (width * height pixels, renderCpu or Renderer::readback).
struct LocalBlock
{
    int block = -1;
    const Frame* frame = nullptr;
    std::span<const glm::vec4> segment;
};

// Every rank's local outcome made common: if any rank failed, every rank returns the failure of
// the lowest failing rank (its message prefixed "rank N: "); else success everywhere.
Result<void> agree(MPI_Comm comm, const Result<void>& local);

// Composites the segments of every block of `d`, each held by one rank (`mine`: this rank's, at
// least one), in the visibility order for `eye` into `image` at `root` (width * height pixels
// there; ignored elsewhere). `background`: the render's. dvr with early termination: with
// `rerender` (on every rank), the pixels whose segment holds samples the single render leaves out
// are rendered again (restartOpacities) and sent again, so that the image is the single render's
// within rounding; without it, within 1 - ert. Errors (agreed on every rank): a block held twice
// or by no rank, a rank without blocks, a segment that does not fit, MPI failures, a failing
// rerender.
Result<CompositeStats> composite(MPI_Comm comm, const Decomposition& d, std::span<const LocalBlock> mine,
                                 glm::dvec3 background, glm::dvec3 eye, std::span<glm::vec4> image, int root = 0,
                                 Method method = Method::DirectSend, const Rerender& rerender = {});

// One block per rank: rank r holds block r (`frame` and `segment`) of a decomposition into as
// many blocks as ranks.
Result<CompositeStats> composite(MPI_Comm comm, const Decomposition& d, const Frame& frame, glm::dvec3 background,
                                 glm::dvec3 eye, std::span<const glm::vec4> segment, std::span<glm::vec4> image,
                                 int root = 0, Method method = Method::DirectSend, const Rerender& rerender = {});

} // namespace bccray::mpi
