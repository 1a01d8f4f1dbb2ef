// The library API of distributed rendering (<bccray/mpi.hpp>) on an application's own
// communicator: MPI_COMM_WORLD split in two, each half rendering its own scene (CPU backend,
// each rank its block), composited by direct send and by gather, against the single render that
// every rank also makes of the whole volume; and mpi::agree, one rank's failure reported alike on
// every rank. Run by test_mpi.sh under mpirun; prints one line per check, exit status 1 on a failure.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <mpi.h>

#include <bccray/cpu_raycaster.hpp>
#include <bccray/distributed.hpp>
#include <bccray/mpi.hpp>
#include <bccray/render_setup.hpp>
#include <bccray/volume.hpp>

using namespace bccray;

namespace {

int failures = 0;

void check(bool ok, int worldRank, const std::string& what)
{
    if (!ok) {
        std::printf("FAIL (world rank %d): %s\n", worldRank, what.c_str());
        ++failures;
    } else if (worldRank == 0) {
        std::printf("ok: %s\n", what.c_str());
    }
}

// One scene on this rank: the single render of the whole volume, and this rank's block of a
// decomposition into `size` blocks, its frame and its segment.
struct Scene
{
    RenderOutput single;
    Decomposition d;
    Volume block;
    Result<Frame> frame = fail("not prepared");
    RenderOutput seg;
};

Scene setUp(const Volume& vol, const TransferFunction& tf, const RenderSettings& rs, Scheme scheme, int rank, int size)
{
    Scene sc;
    auto whole = prepareFrame(vol, tf, rs, scheme);
    sc.single = renderCpu(vol, *whole, 1);
    auto ghost = ghostSamples(vol.lattice, scheme, rs);
    sc.d = *decompose(vol.lattice, vol.boxMin, vol.boxMax, size, *ghost);
    sc.block = *extractBlock(vol, sc.d, rank);
    sc.frame = prepareBlockFrame(sc.block, sc.d, rank, tf, rs, scheme);
    if (sc.frame)
        sc.seg = renderCpu(sc.block, *sc.frame, 1);
    return sc;
}

} // namespace

int main(int argc, char** argv)
{
    MPI_Init(&argc, &argv);
    int worldRank = 0, worldSize = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &worldRank);
    MPI_Comm_size(MPI_COMM_WORLD, &worldSize);
    // The application's communicator: the even and the odd world ranks.
    MPI_Comm comm;
    MPI_Comm_split(MPI_COMM_WORLD, worldRank % 2, worldRank, &comm);
    int rank = 0, size = 1;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    const Grid grid = worldRank % 2 == 0 ? Grid::BCC : Grid::CC;
    const RenderMode mode = worldRank % 2 == 0 ? RenderMode::MIP : RenderMode::ISO;

    auto vol = synthMarschnerLobb(grid, 20);
    TransferFunction tf;
    tf.points = {{0.0, {0, 0, 0, 0}}, {0.4, {0.2, 0.4, 0.9, 0.1}}, {1.0, {1, 0.9, 0.7, 0.8}}};
    RenderSettings rs;
    rs.width = 48;
    rs.height = 40;
    rs.mode = mode;
    rs.background = glm::dvec3(0.1, 0.2, 0.3);
    rs.camera = orbitCamera(*vol, OrbitView{});
    const Scheme scheme = defaultScheme(grid);
    const Scene sc = setUp(*vol, tf, rs, scheme, rank, size);
    const RenderOutput& single = sc.single;
    const Decomposition* d = &sc.d;
    const Result<Frame>& frame = sc.frame;
    check(frame.ok(), worldRank, "a block frame on each rank");
    const RenderOutput& seg = sc.seg;
    for (mpi::Method method : {mpi::Method::DirectSend, mpi::Method::Gather}) {
        std::vector<glm::vec4> image(rank == 0 ? single.pixels.size() : 0);
        auto st = mpi::composite(comm, *d, *frame, rs.background, rs.camera.eye, seg.pixels, image, 0, method);
        check(st.ok(), worldRank, std::string("composite ") + (method == mpi::Method::Gather ? "gather" : "direct send"));
        if (rank == 0 && st) {
            bool same = image.size() == single.pixels.size();
            for (std::size_t i = 0; same && i < image.size(); ++i)
                same = image[i] == single.pixels[i];
            check(same, worldRank, std::string(modeName(mode)) + " on " + std::to_string(size) +
                                       " ranks of a split communicator equals the single render bit for bit");
        }
    }

    // dvr with early termination: the restart pass through the application's rerender, by both
    // methods alike, within the rounding bound of the single render (docs/distributed.md); a
    // rerender that fails on one rank fails the composite on every rank.
    {
        RenderSettings dr = rs;
        dr.mode = RenderMode::DVR;
        dr.ert = 0.9;
        TransferFunction opaque = tf;
        opaque.points[2].rgba.a = 1.0;
        const Scene ds = setUp(*vol, opaque, dr, scheme, rank, size);
        const RenderOutput& dSingle = ds.single;
        const Decomposition* dd = &ds.d;
        const Volume* dBlock = &ds.block;
        const Result<Frame>& dFrame = ds.frame;
        const RenderOutput& dSeg = ds.seg;
        const mpi::Rerender rerender = [&](const Frame& again, int) -> Result<std::vector<glm::vec4>> {
            return renderCpu(*dBlock, again, 1).pixels;
        };
        std::vector<std::vector<glm::vec4>> images;
        std::uint64_t restarted = 0;
        for (mpi::Method method : {mpi::Method::DirectSend, mpi::Method::Gather}) {
            std::vector<glm::vec4> image(rank == 0 ? dSingle.pixels.size() : 0);
            auto st = mpi::composite(comm, *dd, *dFrame, dr.background, dr.camera.eye, dSeg.pixels, image, 0, method,
                                     rerender);
            check(st.ok(), worldRank, "dvr composite with the restart pass");
            std::uint64_t mine = st ? st->restartedPixels : 0, sum = 0;
            MPI_Allreduce(&mine, &sum, 1, MPI_UINT64_T, MPI_SUM, comm);
            restarted = sum;
            images.push_back(std::move(image));
        }
        if (rank == 0) {
            const std::uint32_t n = *std::max_element(dSingle.samples.begin(), dSingle.samples.end());
            const float bound = 4.0f * float(n + std::uint32_t(size)) * 0x1p-24f;
            float worst = 0.0f;
            for (std::size_t i = 0; i < dSingle.pixels.size(); ++i)
                for (int c = 0; c < 4; ++c)
                    worst = std::max(worst, std::abs(images[0][i][c] - dSingle.pixels[i][c]));
            check(images[0] == images[1], worldRank, "dvr: direct send and gather alike after the restart pass");
            check(size == 1 || restarted > 0, worldRank,
                  "dvr: " + std::to_string(restarted) + " pixels rendered again on " + std::to_string(size) + " ranks");
            check(worst <= bound, worldRank,
                  "dvr with early termination within " + std::to_string(bound) + " of the single render (" +
                      std::to_string(worst) + ")");
        }
        const mpi::Rerender failing = [&](const Frame&, int) -> Result<std::vector<glm::vec4>> {
            return fail(ErrorCode::out_of_device_memory, "no memory for the restart");
        };
        std::vector<glm::vec4> image(rank == 0 ? dSingle.pixels.size() : 0);
        auto bad = mpi::composite(comm, *dd, *dFrame, dr.background, dr.camera.eye, dSeg.pixels, image, 0,
                                  mpi::Method::DirectSend, failing);
        check(restarted == 0 || (!bad.ok() && bad.code() == ErrorCode::out_of_device_memory &&
                                 bad.error().find(": no memory for the restart") != std::string::npos),
              worldRank, "composite: a failing rerender reported on every rank, with its code");
    }

    // Blocks held twice, or by no rank, are refused on every rank.
    if (size > 1) {
        const mpi::LocalBlock first{0, &*frame, seg.pixels};
        std::vector<glm::vec4> img(rank == 0 ? single.pixels.size() : 0);
        auto twice = mpi::composite(comm, *d, std::span<const mpi::LocalBlock>(&first, 1), rs.background,
                                    rs.camera.eye, img);
        check(!twice.ok() && twice.error().find("block 0 is held by ranks 0 and 1") != std::string::npos, worldRank,
              "composite: a block held by two ranks refused on every rank (" +
                  (twice.ok() ? std::string("ok") : twice.error()) + ")");
    }

    // One rank fails: every rank gets its error.
    const Result<void> local = rank == size - 1 ? Result<void>(fail("disk on fire")) : Result<void>();
    auto agreed = mpi::agree(comm, local);
    check(!agreed.ok() && agreed.error() == "rank " + std::to_string(size - 1) + ": disk on fire", worldRank,
          "agree: the failing rank's error on every rank");
    check(mpi::agree(comm, Result<void>()).ok(), worldRank, "agree: success where every rank succeeded");
    // A segment of the wrong size is refused on every rank, not left to hang a collective.
    std::vector<glm::vec4> shortSeg(rank == 0 ? 3 : seg.pixels.size());
    std::vector<glm::vec4> image(rank == 0 ? single.pixels.size() : 0);
    auto bad = mpi::composite(comm, *d, *frame, rs.background, rs.camera.eye, shortSeg, image);
    check(!bad.ok() && bad.error().find("rank 0: the segment holds 3 pixels") == 0, worldRank,
          "composite: a wrong segment refused on every rank (" + (bad.ok() ? std::string("ok") : bad.error()) + ")");

    int all = 0;
    MPI_Allreduce(&failures, &all, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    MPI_Comm_free(&comm);
    MPI_Finalize();
    return all == 0 ? 0 : 1;
}
