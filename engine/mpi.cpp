// Compositing over MPI (<bccray/mpi.hpp>).
#include "mpi.hpp"

#include "frame_access.hpp"

#include <algorithm>
#include <chrono>
#include <limits>

namespace bccray::mpi {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string mpiError(int code)
{
    char text[MPI_MAX_ERROR_STRING];
    int len = 0;
    if (MPI_Error_string(code, text, &len) != MPI_SUCCESS)
        return "MPI error " + std::to_string(code);
    return std::string(text, std::size_t(len));
}

// The pixels [begin, end) of band r of n over `count` pixels.
std::pair<std::size_t, std::size_t> band(std::size_t count, int n, int r)
{
    return {count * std::size_t(r) / std::size_t(n), count * std::size_t(r + 1) / std::size_t(n)};
}

constexpr int kFloats = 4; // per pixel

Result<void> checked(int rc, const char* call)
{
    return rc == MPI_SUCCESS ? Result<void>() : fail(std::string(call) + ": " + mpiError(rc));
}

// This rank's segment with the pixels of `opacities` (its block's, the whole image's) rendered
// again, where any is to be.
Result<void> restartMine(const Frame& frame, const Rerender& rerender, std::span<const float> opacities,
                         std::vector<glm::vec4>& segment, CompositeStats& st)
{
    const auto n = std::size_t(std::count_if(opacities.begin(), opacities.end(), [](float o) { return o >= 0.0f; }));
    if (n == 0)
        return {};
    const auto t0 = Clock::now();
    auto again = restartFrame(frame, opacities);
    if (!again)
        return again.failure();
    auto pixels = rerender(*again);
    if (!pixels)
        return pixels.failure();
    if (auto ok = mergeRestart(segment, *pixels, opacities); !ok)
        return ok;
    st.restartedPixels = n;
    st.restartSeconds = secondsSince(t0);
    return {};
}

// Whether the render restarts segments at all: dvr with early termination, given a rerender.
bool restarts(const Frame& frame, const Rerender& rerender, int ranks)
{
    return rerender && ranks > 1 && frame.mode() == RenderMode::DVR && detail::paramsOf(frame).boxMax.w < 1.0f;
}

} // namespace

Result<void> agree(MPI_Comm comm, const Result<void>& local)
{
    int rank = 0, size = 1;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    int mine = local.ok() ? size : rank;
    int first = size;
    if (int rc = MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, comm); rc != MPI_SUCCESS)
        return fail("MPI_Allreduce: " + mpiError(rc));
    if (first == size)
        return {};
    std::string text = first == rank ? local.error() : std::string();
    int len = int(text.size());
    MPI_Bcast(&len, 1, MPI_INT, first, comm);
    text.resize(std::size_t(len));
    MPI_Bcast(text.data(), len, MPI_CHAR, first, comm);
    const ErrorCode code = first == rank ? local.code() : ErrorCode::io_error;
    int c = int(code);
    MPI_Bcast(&c, 1, MPI_INT, first, comm);
    return fail(static_cast<ErrorCode>(c), "rank " + std::to_string(first) + ": " + text);
}

Result<CompositeStats> composite(MPI_Comm comm, const Decomposition& d, const Frame& frame, glm::dvec3 background,
                                 glm::dvec3 eye, std::span<const glm::vec4> segment, std::span<glm::vec4> image,
                                 int root, Method method, const Rerender& rerender)
{
    const auto t0 = Clock::now();
    CompositeStats st;
    int rank = 0, size = 1;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    const std::size_t count = std::size_t(frame.width()) * std::size_t(frame.height());
    Result<void> fits;
    if (d.blocks.size() != std::size_t(size))
        fits = fail("the decomposition has " + std::to_string(d.blocks.size()) + " blocks for " +
                    std::to_string(size) + " ranks");
    else if (segment.size() != count)
        fits = fail("the segment holds " + std::to_string(segment.size()) + " pixels, the frame " +
                    std::to_string(count));
    else if (root < 0 || root >= size)
        fits = fail("root " + std::to_string(root) + " is not a rank");
    else if (rank == root && image.size() != count)
        fits = fail("the image holds " + std::to_string(image.size()) + " pixels, the frame " + std::to_string(count));
    else if (count * kFloats > std::size_t(std::numeric_limits<int>::max()))
        fits = fail("an image of " + std::to_string(count) + " pixels exceeds what one MPI message counts");
    if (auto ok = agree(comm, fits); !ok)
        return ok.failure();
    const std::vector<int> order = visibilityOrder(d, eye); // blocks = ranks, front to back
    const float* mine = &segment.data()->x;

    if (method == Method::Gather) {
        std::vector<glm::vec4> all(rank == root ? count * std::size_t(size) : 0);
        auto tx = Clock::now();
        int rc = MPI_Gather(mine, int(count * kFloats), MPI_FLOAT, rank == root ? &all.data()->x : nullptr,
                            int(count * kFloats), MPI_FLOAT, root, comm);
        st.exchangeSeconds += secondsSince(tx);
        if (auto ok = agree(comm, checked(rc, "MPI_Gather")); !ok)
            return ok.failure();
        if (restarts(frame, rerender, size)) {
            // The root finds the pixels to render again, each rank renders its own, the root
            // gathers the segments again.
            std::vector<float> opacities(rank == root ? count * std::size_t(size) : 0);
            int any = 0;
            Result<void> found;
            if (rank == root) {
                std::vector<std::span<const glm::vec4>> segs;
                std::vector<std::span<float>> op;
                for (int b : order) {
                    segs.emplace_back(all.data() + count * std::size_t(b), count);
                    op.emplace_back(opacities.data() + count * std::size_t(b), count);
                }
                auto r = restartOpacities(frame, segs, op);
                if (r)
                    any = *r ? 1 : 0;
                else
                    found = r.failure();
            }
            if (auto ok = agree(comm, found); !ok)
                return ok.failure();
            tx = Clock::now();
            rc = MPI_Bcast(&any, 1, MPI_INT, root, comm);
            if (auto ok = agree(comm, checked(rc, "MPI_Bcast")); !ok)
                return ok.failure();
            if (any != 0) {
                std::vector<float> mineOpacities(count);
                rc = MPI_Scatter(rank == root ? opacities.data() : nullptr, int(count), MPI_FLOAT,
                                 mineOpacities.data(), int(count), MPI_FLOAT, root, comm);
                st.exchangeSeconds += secondsSince(tx);
                if (auto ok = agree(comm, checked(rc, "MPI_Scatter")); !ok)
                    return ok.failure();
                std::vector<glm::vec4> again(segment.begin(), segment.end());
                if (auto ok = agree(comm, restartMine(frame, rerender, mineOpacities, again, st)); !ok)
                    return ok.failure();
                tx = Clock::now();
                rc = MPI_Gather(&again.data()->x, int(count * kFloats), MPI_FLOAT,
                                rank == root ? &all.data()->x : nullptr, int(count * kFloats), MPI_FLOAT, root, comm);
                st.exchangeSeconds += secondsSince(tx);
                if (auto ok = agree(comm, checked(rc, "MPI_Gather")); !ok)
                    return ok.failure();
                if (rank == root) { // the opacities out, the segments in
                    st.bytesSent += count * sizeof(float) * std::size_t(size - 1);
                    st.bytesReceived += count * sizeof(glm::vec4) * std::size_t(size - 1);
                } else {
                    st.bytesReceived += count * sizeof(float);
                    st.bytesSent += count * sizeof(glm::vec4);
                }
            }
        }
        if (rank != root) {
            st.bytesSent += count * sizeof(glm::vec4);
        } else {
            st.bytesReceived += count * sizeof(glm::vec4) * std::size_t(size - 1);
            std::vector<std::span<const glm::vec4>> segs;
            for (int b : order)
                segs.emplace_back(all.data() + count * std::size_t(b), count);
            if (auto ok = compositeSegments(frame, background, segs, image); !ok)
                return ok.failure();
        }
        st.seconds = secondsSince(t0);
        return st;
    }

    // Direct send: band r of every segment to rank r.
    const std::size_t ranks = std::size_t(size);
    std::vector<int> sendCounts(ranks), sendOffsets(ranks), recvCounts(ranks), recvOffsets(ranks);
    const auto [myBegin, myEnd] = band(count, size, rank);
    const std::size_t myPixels = myEnd - myBegin;
    for (int r = 0; r < size; ++r) {
        const auto [b, e] = band(count, size, r);
        sendCounts[std::size_t(r)] = int((e - b) * kFloats);
        sendOffsets[std::size_t(r)] = int(b * kFloats);
        recvCounts[std::size_t(r)] = int(myPixels * kFloats);
        recvOffsets[std::size_t(r)] = int(myPixels * kFloats * std::size_t(r));
        if (r != rank) {
            st.bytesSent += (e - b) * sizeof(glm::vec4);
            st.bytesReceived += myPixels * sizeof(glm::vec4);
        }
    }
    std::vector<glm::vec4> received(myPixels * std::size_t(size));
    auto tx = Clock::now();
    int rc = MPI_Alltoallv(mine, sendCounts.data(), sendOffsets.data(), MPI_FLOAT, &received.data()->x,
                           recvCounts.data(), recvOffsets.data(), MPI_FLOAT, comm);
    st.exchangeSeconds += secondsSince(tx);
    if (auto ok = agree(comm, checked(rc, "MPI_Alltoallv")); !ok)
        return ok.failure();
    std::vector<std::span<const glm::vec4>> segs;
    for (int b : order)
        segs.emplace_back(received.data() + myPixels * std::size_t(b), myPixels);
    if (restarts(frame, rerender, size)) {
        // Each rank finds the pixels of its band to render again, per block; they go back to the
        // blocks' ranks (band r of block b's opacities to rank b), which render them and send
        // their bands again.
        std::vector<float> opacities(myPixels * ranks);
        std::vector<std::span<float>> op;
        for (int b : order)
            op.emplace_back(opacities.data() + myPixels * std::size_t(b), myPixels);
        auto found = myPixels > 0 ? restartOpacities(frame, segs, op) : Result<bool>(false);
        int any = found && *found ? 1 : 0;
        if (auto ok = agree(comm, found ? Result<void>() : Result<void>(found.failure())); !ok)
            return ok.failure();
        tx = Clock::now();
        rc = MPI_Allreduce(MPI_IN_PLACE, &any, 1, MPI_INT, MPI_MAX, comm);
        if (auto ok = agree(comm, checked(rc, "MPI_Allreduce")); !ok)
            return ok.failure();
        if (any != 0) {
            std::vector<int> oSendCounts(ranks), oSendOffsets(ranks), oRecvCounts(ranks), oRecvOffsets(ranks);
            for (int r = 0; r < size; ++r) {
                const auto [b, e] = band(count, size, r);
                oSendCounts[std::size_t(r)] = int(myPixels);
                oSendOffsets[std::size_t(r)] = int(myPixels * std::size_t(r));
                oRecvCounts[std::size_t(r)] = int(e - b);
                oRecvOffsets[std::size_t(r)] = int(b);
                if (r != rank) {
                    st.bytesSent += myPixels * sizeof(float);
                    st.bytesReceived += (e - b) * sizeof(float);
                }
            }
            std::vector<float> mineOpacities(count);
            rc = MPI_Alltoallv(opacities.data(), oSendCounts.data(), oSendOffsets.data(), MPI_FLOAT,
                               mineOpacities.data(), oRecvCounts.data(), oRecvOffsets.data(), MPI_FLOAT, comm);
            st.exchangeSeconds += secondsSince(tx);
            if (auto ok = agree(comm, checked(rc, "MPI_Alltoallv")); !ok)
                return ok.failure();
            std::vector<glm::vec4> again(segment.begin(), segment.end());
            if (auto ok = agree(comm, restartMine(frame, rerender, mineOpacities, again, st)); !ok)
                return ok.failure();
            tx = Clock::now();
            rc = MPI_Alltoallv(&again.data()->x, sendCounts.data(), sendOffsets.data(), MPI_FLOAT,
                               &received.data()->x, recvCounts.data(), recvOffsets.data(), MPI_FLOAT, comm);
            st.exchangeSeconds += secondsSince(tx);
            if (auto ok = agree(comm, checked(rc, "MPI_Alltoallv")); !ok)
                return ok.failure();
            for (int r = 0; r < size; ++r)
                if (r != rank) {
                    const auto [b, e] = band(count, size, r);
                    st.bytesSent += (e - b) * sizeof(glm::vec4);
                    st.bytesReceived += myPixels * sizeof(glm::vec4);
                }
        }
    }
    std::vector<glm::vec4> mineDone(myPixels);
    Result<void> composited = myPixels > 0 ? compositeSegments(frame, background, segs, mineDone) : Result<void>();
    if (auto ok = agree(comm, composited); !ok)
        return ok.failure();
    // The bands to the root.
    std::vector<int> gatherCounts(ranks), gatherOffsets(ranks);
    for (int r = 0; r < size; ++r) {
        const auto [b, e] = band(count, size, r);
        gatherCounts[std::size_t(r)] = int((e - b) * kFloats);
        gatherOffsets[std::size_t(r)] = int(b * kFloats);
    }
    tx = Clock::now();
    rc = MPI_Gatherv(mineDone.data() ? &mineDone.data()->x : nullptr, int(myPixels * kFloats), MPI_FLOAT,
                     rank == root ? &image.data()->x : nullptr, gatherCounts.data(), gatherOffsets.data(), MPI_FLOAT,
                     root, comm);
    st.exchangeSeconds += secondsSince(tx);
    if (rank != root)
        st.bytesSent += myPixels * sizeof(glm::vec4);
    else
        st.bytesReceived += (count - myPixels) * sizeof(glm::vec4);
    if (auto ok = agree(comm, checked(rc, "MPI_Gatherv")); !ok)
        return ok.failure();
    st.seconds = secondsSince(t0);
    return st;
}

} // namespace bccray::mpi
