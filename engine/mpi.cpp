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

// Whether the render restarts segments at all: dvr with early termination, given a rerender.
bool restarts(const Frame& frame, const Rerender& rerender, std::size_t blocks)
{
    return rerender && blocks > 1 && frame.mode() == RenderMode::DVR && detail::paramsOf(frame).boxMax.w < 1.0f;
}

// Spans of `per` elements of `base` laid out by slot (Owners::slot), in the blocks' order `order`
// (front to back): the segments or opacities compositeSegments and restartOpacities take.
template <class T>
std::vector<std::span<T>> inOrder(T* base, std::size_t per, const std::vector<int>& order, const std::vector<int>& slot)
{
    std::vector<std::span<T>> spans;
    for (int b : order)
        spans.emplace_back(base + per * std::size_t(slot[std::size_t(b)]), per);
    return spans;
}

// Who holds which block: every rank's blocks in its order, and per block its rank and its place
// among that rank's blocks.
struct Owners
{
    std::vector<int> counts;      // blocks per rank
    std::vector<int> first;       // per rank: the index of its first block in `blocks`
    std::vector<int> blocks;      // every rank's blocks, rank by rank
    std::vector<int> rankOf;      // per block
    std::vector<int> slot;        // per block: its index in `blocks`
};

Result<Owners> owners(MPI_Comm comm, int size, const Decomposition& d, std::span<const LocalBlock> mine)
{
    Owners o;
    o.counts.resize(std::size_t(size));
    o.first.resize(std::size_t(size));
    int n = int(mine.size());
    if (int rc = MPI_Allgather(&n, 1, MPI_INT, o.counts.data(), 1, MPI_INT, comm); rc != MPI_SUCCESS)
        return checked(rc, "MPI_Allgather").failure();
    int total = 0;
    for (int r = 0; r < size; ++r) {
        o.first[std::size_t(r)] = total;
        total += o.counts[std::size_t(r)];
    }
    std::vector<int> ids;
    for (const LocalBlock& b : mine)
        ids.push_back(b.block);
    o.blocks.resize(std::size_t(total));
    if (int rc = MPI_Allgatherv(ids.data(), n, MPI_INT, o.blocks.data(), o.counts.data(), o.first.data(), MPI_INT, comm);
        rc != MPI_SUCCESS)
        return checked(rc, "MPI_Allgatherv").failure();
    o.rankOf.assign(d.blocks.size(), -1);
    o.slot.assign(d.blocks.size(), -1);
    for (int r = 0; r < size; ++r)
        for (int i = 0; i < o.counts[std::size_t(r)]; ++i) {
            const int b = o.blocks[std::size_t(o.first[std::size_t(r)] + i)];
            if (b < 0 || std::size_t(b) >= d.blocks.size())
                return fail("rank " + std::to_string(r) + " holds block " + std::to_string(b) + ", which the " +
                            std::to_string(d.blocks.size()) + "-block decomposition does not have");
            if (o.rankOf[std::size_t(b)] >= 0)
                return fail("block " + std::to_string(b) + " is held by ranks " +
                            std::to_string(o.rankOf[std::size_t(b)]) + " and " + std::to_string(r));
            o.rankOf[std::size_t(b)] = r;
            o.slot[std::size_t(b)] = o.first[std::size_t(r)] + i;
        }
    for (std::size_t b = 0; b < d.blocks.size(); ++b)
        if (o.rankOf[b] < 0)
            return fail("no rank holds block " + std::to_string(b));
    return o;
}

// This rank's blocks' pixels of `opacities` (one whole-image span per local block) rendered
// again: `again[l]` holds block l's restart render, empty where none of its pixels is to be.
Result<void> restartMine(std::span<const LocalBlock> mine, const Rerender& rerender, std::span<const float> opacities,
                         std::size_t count, std::vector<std::vector<glm::vec4>>& again, CompositeStats& st)
{
    const auto t0 = Clock::now();
    again.assign(mine.size(), {});
    for (std::size_t l = 0; l < mine.size(); ++l) {
        const std::span<const float> op = opacities.subspan(l * count, count);
        const auto n = std::size_t(std::count_if(op.begin(), op.end(), [](float o) { return o >= 0.0f; }));
        if (n == 0)
            continue;
        auto frame = restartFrame(*mine[l].frame, op);
        if (!frame)
            return fail(frame.failure(), "block " + std::to_string(mine[l].block));
        auto pixels = rerender(*frame, mine[l].block);
        if (!pixels)
            return pixels.failure();
        if (pixels->size() != count)
            return fail("the restart render of block " + std::to_string(mine[l].block) + " holds " +
                        std::to_string(pixels->size()) + " pixels, the frame " + std::to_string(count));
        again[l] = std::move(*pixels);
        st.restartedPixels += n;
    }
    st.restartSeconds += secondsSince(t0);
    return {};
}

// The pixels of this rank's blocks that were rendered again (opacity >= 0), block by block,
// those of pixels [begin, end) of each.
void packRestarted(const std::vector<std::vector<glm::vec4>>& again, std::span<const float> opacities,
                   std::size_t count, std::size_t begin, std::size_t end, std::vector<glm::vec4>& out)
{
    for (std::size_t l = 0; l < again.size(); ++l)
        for (std::size_t i = begin; i < end; ++i)
            if (opacities[l * count + i] >= 0.0f)
                out.push_back(again[l][i]);
}

// How many pixels of `n` consecutive slots (`per` pixels each, from slot `first`) were rendered again.
int restartedIn(std::span<const float> opacities, std::size_t first, std::size_t n, std::size_t per)
{
    return int(std::count_if(opacities.begin() + std::ptrdiff_t(first * per),
                             opacities.begin() + std::ptrdiff_t((first + n) * per), [](float o) { return o >= 0.0f; }));
}

// Unpacks what packRestarted sent into `into` (slot by slot, `per` pixels each).
void unpackRestarted(std::span<const glm::vec4> in, std::span<const float> opacities, std::size_t first,
                     std::size_t n, std::size_t per, std::span<glm::vec4> into)
{
    std::size_t next = 0;
    for (std::size_t i = first * per; i < (first + n) * per; ++i)
        if (opacities[i] >= 0.0f)
            into[i] = in[next++];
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

Result<CompositeStats> composite(MPI_Comm comm, const Decomposition& d, std::span<const LocalBlock> mine,
                                 glm::dvec3 background, glm::dvec3 eye, std::span<glm::vec4> image, int root,
                                 Method method, const Rerender& rerender)
{
    const auto t0 = Clock::now();
    CompositeStats st;
    int rank = 0, size = 1;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    const std::size_t ranks = std::size_t(size);
    // Every rank holds at least one block (it composites with its frame), and every frame and
    // segment has the image's size.
    Result<void> fits;
    std::size_t count = 0;
    if (mine.empty())
        fits = fail("no block on this rank (a decomposition needs at least as many blocks as ranks)");
    for (const LocalBlock& b : mine)
        if (fits && !b.frame)
            fits = fail("block " + std::to_string(b.block) + " has no frame");
    if (fits) {
        count = std::size_t(mine[0].frame->width()) * std::size_t(mine[0].frame->height());
        for (const LocalBlock& b : mine)
            if (fits && std::size_t(b.frame->width()) * std::size_t(b.frame->height()) != count)
                fits = fail("the frames of this rank's blocks differ in size");
            else if (fits && b.segment.size() != count)
                fits = fail("the segment holds " + std::to_string(b.segment.size()) + " pixels, the frame " +
                            std::to_string(count));
    }
    if (fits && (root < 0 || root >= size))
        fits = fail("root " + std::to_string(root) + " is not a rank");
    else if (fits && rank == root && image.size() != count)
        fits = fail("the image holds " + std::to_string(image.size()) + " pixels, the frame " + std::to_string(count));
    else if (fits && count * kFloats * d.blocks.size() > std::size_t(std::numeric_limits<int>::max()))
        fits = fail("an image of " + std::to_string(count) + " pixels in " + std::to_string(d.blocks.size()) +
                    " blocks exceeds what one MPI message counts");
    if (auto ok = agree(comm, fits); !ok)
        return ok.failure();
    std::uint64_t counts[2] = {count, count}, range[2] = {0, 0};
    counts[1] = ~count; // the smallest count and the largest, in one reduction
    if (int rc = MPI_Allreduce(counts, range, 2, MPI_UINT64_T, MPI_MIN, comm); rc != MPI_SUCCESS)
        return agree(comm, checked(rc, "MPI_Allreduce")).failure();
    if (auto ok = agree(comm, range[0] == count && ~range[1] == count ? Result<void>()
                                                                      : fail("the ranks' images differ in size"));
        !ok)
        return ok.failure();
    auto own = owners(comm, size, d, mine);
    if (auto ok = agree(comm, own ? Result<void>() : Result<void>(own.failure())); !ok)
        return ok.failure();
    const Owners& o = *own;
    const std::vector<int> order = visibilityOrder(d, eye); // front to back
    const Frame& frame = *mine[0].frame;
    const std::size_t local = mine.size();
    std::vector<std::vector<glm::vec4>> again; // the restart pass's renders of this rank's blocks
    const bool restart = restarts(frame, rerender, d.blocks.size());
    auto mpiStep = [&](int rc, const char* call) { return agree(comm, checked(rc, call)); };

    if (method == Method::Gather) {
        // Every segment to the root, in `o.blocks` order.
        std::vector<int> recvCounts(ranks), recvOffsets(ranks);
        for (std::size_t r = 0; r < ranks; ++r) {
            recvCounts[r] = int(std::size_t(o.counts[r]) * count * kFloats);
            recvOffsets[r] = int(std::size_t(o.first[r]) * count * kFloats);
        }
        std::vector<glm::vec4> all(rank == root ? count * o.blocks.size() : 0);
        auto gather = [&]() -> Result<void> {
            // One block: its segment as it is (a copy of a whole image costs its page faults).
            std::vector<glm::vec4> packed;
            if (local > 1)
                for (const LocalBlock& b : mine)
                    packed.insert(packed.end(), b.segment.begin(), b.segment.end());
            const float* from = local > 1 ? &packed.data()->x : &mine[0].segment.data()->x;
            const auto tx = Clock::now();
            const int rc = MPI_Gatherv(from, int(local * count * kFloats), MPI_FLOAT,
                                       rank == root ? &all.data()->x : nullptr, recvCounts.data(), recvOffsets.data(),
                                       MPI_FLOAT, root, comm);
            st.exchangeSeconds += secondsSince(tx);
            if (rank != root)
                st.bytesSent += local * count * sizeof(glm::vec4);
            else
                st.bytesReceived += (o.blocks.size() - local) * count * sizeof(glm::vec4);
            return mpiStep(rc, "MPI_Gatherv");
        };
        auto ordered = [&] { return inOrder<const glm::vec4>(all.data(), count, order, o.slot); };
        if (auto ok = gather(); !ok)
            return ok.failure();
        if (restart) {
            // The root finds the pixels to render again, the blocks' ranks render them, the root
            // gathers the segments again.
            std::vector<float> opacities(rank == root ? count * o.blocks.size() : 0);
            int any = 0;
            Result<void> found;
            if (rank == root) {
                auto r = restartOpacities(frame, ordered(), inOrder(opacities.data(), count, order, o.slot));
                if (r)
                    any = *r ? 1 : 0;
                else
                    found = r.failure();
            }
            if (auto ok = agree(comm, found); !ok)
                return ok.failure();
            if (auto ok = mpiStep(MPI_Bcast(&any, 1, MPI_INT, root, comm), "MPI_Bcast"); !ok)
                return ok.failure();
            if (any != 0) {
                std::vector<int> opCounts(ranks), opOffsets(ranks);
                for (std::size_t r = 0; r < ranks; ++r) {
                    opCounts[r] = int(std::size_t(o.counts[r]) * count);
                    opOffsets[r] = int(std::size_t(o.first[r]) * count);
                }
                std::vector<float> mineOpacities(local * count);
                const auto tx = Clock::now();
                const int rc = MPI_Scatterv(rank == root ? opacities.data() : nullptr, opCounts.data(), opOffsets.data(),
                                            MPI_FLOAT, mineOpacities.data(), int(local * count), MPI_FLOAT, root, comm);
                st.exchangeSeconds += secondsSince(tx);
                if (rank == root)
                    st.bytesSent += (o.blocks.size() - local) * count * sizeof(float);
                else
                    st.bytesReceived += local * count * sizeof(float);
                if (auto ok = mpiStep(rc, "MPI_Scatterv"); !ok)
                    return ok.failure();
                if (auto ok = agree(comm, restartMine(mine, rerender, mineOpacities, count, again, st)); !ok)
                    return ok.failure();
                // Only the pixels rendered again go to the root.
                std::vector<glm::vec4> packed;
                packRestarted(again, mineOpacities, count, 0, count, packed);
                std::vector<int> againCounts(ranks), againOffsets(ranks);
                int total = 0;
                for (std::size_t r = 0; rank == root && r < ranks; ++r) {
                    againCounts[r] = kFloats * restartedIn(opacities, std::size_t(o.first[r]),
                                                           std::size_t(o.counts[r]), count);
                    againOffsets[r] = total;
                    total += againCounts[r];
                }
                std::vector<glm::vec4> got(std::size_t(total / kFloats));
                const auto ty = Clock::now();
                const int rg = MPI_Gatherv(packed.empty() ? nullptr : &packed.data()->x, int(packed.size()) * kFloats,
                                           MPI_FLOAT, got.empty() ? nullptr : &got.data()->x, againCounts.data(),
                                           againOffsets.data(), MPI_FLOAT, root, comm);
                st.exchangeSeconds += secondsSince(ty);
                if (rank != root)
                    st.bytesSent += packed.size() * sizeof(glm::vec4);
                else
                    st.bytesReceived += (got.size() - packed.size()) * sizeof(glm::vec4);
                if (auto ok = mpiStep(rg, "MPI_Gatherv"); !ok)
                    return ok.failure();
                if (rank == root)
                    unpackRestarted(got, opacities, 0, o.blocks.size(), count, all);
            }
        }
        if (rank == root)
            if (auto ok = compositeSegments(frame, background, ordered(), image); !ok)
                return ok.failure();
        st.seconds = secondsSince(t0);
        return st;
    }

    // Direct send: band r of every segment to rank r, which composites that band.
    const auto [myBegin, myEnd] = band(count, size, rank);
    const std::size_t myPixels = myEnd - myBegin;
    std::vector<int> sendCounts(ranks), sendOffsets(ranks), recvCounts(ranks), recvOffsets(ranks);
    for (std::size_t r = 0, sent = 0, got = 0; r < ranks; ++r) {
        const auto [b, e] = band(count, size, int(r));
        sendCounts[r] = int(local * (e - b) * kFloats);
        sendOffsets[r] = int(sent);
        sent += std::size_t(sendCounts[r]);
        recvCounts[r] = int(std::size_t(o.counts[r]) * myPixels * kFloats);
        recvOffsets[r] = int(got);
        got += std::size_t(recvCounts[r]);
    }
    // Received: block b's band at slot[b] * myPixels (ranks in order, each rank's blocks in order).
    std::vector<glm::vec4> received(myPixels * o.blocks.size());
    auto send = [&]() -> Result<void> {
        // One block: its segment is already band by band (a copy costs its page faults).
        std::vector<glm::vec4> packed;
        for (std::size_t r = 0; r < ranks; ++r) {
            const auto [b, e] = band(count, size, int(r));
            for (std::size_t l = 0; local > 1 && l < local; ++l)
                packed.insert(packed.end(), mine[l].segment.begin() + std::ptrdiff_t(b),
                              mine[l].segment.begin() + std::ptrdiff_t(e));
            if (int(r) != rank) {
                st.bytesSent += local * (e - b) * sizeof(glm::vec4);
                st.bytesReceived += std::size_t(o.counts[r]) * myPixels * sizeof(glm::vec4);
            }
        }
        const auto tx = Clock::now();
        const float* from = local > 1 ? &packed.data()->x : &mine[0].segment.data()->x;
        const int rc = MPI_Alltoallv(from, sendCounts.data(), sendOffsets.data(), MPI_FLOAT,
                                     received.empty() ? nullptr : &received.data()->x, recvCounts.data(),
                                     recvOffsets.data(), MPI_FLOAT, comm);
        st.exchangeSeconds += secondsSince(tx);
        return mpiStep(rc, "MPI_Alltoallv");
    };
    auto ordered = [&] { return inOrder<const glm::vec4>(received.data(), myPixels, order, o.slot); };
    if (auto ok = send(); !ok)
        return ok.failure();
    if (restart) {
        // Each rank finds the pixels of its band to render again, per block; they go back to the
        // blocks' ranks (band r of block b's opacities to b's rank), which render them and send
        // their bands again.
        std::vector<float> opacities(myPixels * o.blocks.size()); // by slot, as `received`
        auto found = myPixels > 0
                         ? restartOpacities(frame, ordered(), inOrder(opacities.data(), myPixels, order, o.slot))
                         : Result<bool>(false);
        int any = found && *found ? 1 : 0;
        if (auto ok = agree(comm, found ? Result<void>() : Result<void>(found.failure())); !ok)
            return ok.failure();
        if (auto ok = mpiStep(MPI_Allreduce(MPI_IN_PLACE, &any, 1, MPI_INT, MPI_MAX, comm), "MPI_Allreduce"); !ok)
            return ok.failure();
        if (any != 0) {
            // Sent to rank q: its blocks' opacities of this band, in q's order (contiguous by slot);
            // received from rank r: this rank's blocks' opacities of band r, block by block.
            std::vector<int> oSendCounts(ranks), oSendOffsets(ranks), oRecvCounts(ranks), oRecvOffsets(ranks);
            for (std::size_t r = 0, got = 0; r < ranks; ++r) {
                const auto [b, e] = band(count, size, int(r));
                oSendCounts[r] = int(std::size_t(o.counts[r]) * myPixels);
                oSendOffsets[r] = int(std::size_t(o.first[r]) * myPixels);
                oRecvCounts[r] = int(local * (e - b));
                oRecvOffsets[r] = int(got);
                got += local * (e - b);
                if (int(r) != rank) {
                    st.bytesSent += std::size_t(o.counts[r]) * myPixels * sizeof(float);
                    st.bytesReceived += local * (e - b) * sizeof(float);
                }
            }
            std::vector<float> byBand(local * count);
            const auto tx = Clock::now();
            const int rc = MPI_Alltoallv(opacities.data(), oSendCounts.data(), oSendOffsets.data(), MPI_FLOAT,
                                         byBand.data(), oRecvCounts.data(), oRecvOffsets.data(), MPI_FLOAT, comm);
            st.exchangeSeconds += secondsSince(tx);
            if (auto ok = mpiStep(rc, "MPI_Alltoallv"); !ok)
                return ok.failure();
            std::vector<float> mineOpacities(local * count); // whole images, block by block
            for (std::size_t r = 0; r < ranks; ++r) {
                const auto [b, e] = band(count, size, int(r));
                for (std::size_t l = 0; l < local; ++l)
                    std::copy_n(byBand.begin() + std::ptrdiff_t(std::size_t(oRecvOffsets[r]) + l * (e - b)), e - b,
                                mineOpacities.begin() + std::ptrdiff_t(l * count + b));
            }
            if (auto ok = agree(comm, restartMine(mine, rerender, mineOpacities, count, again, st)); !ok)
                return ok.failure();
            // Only the pixels rendered again go to the bands' ranks.
            std::vector<glm::vec4> packed;
            std::vector<int> aSendCounts(ranks), aSendOffsets(ranks), aRecvCounts(ranks), aRecvOffsets(ranks);
            for (std::size_t r = 0, got = 0; r < ranks; ++r) {
                const auto [b, e] = band(count, size, int(r));
                const std::size_t before = packed.size();
                packRestarted(again, mineOpacities, count, b, e, packed);
                aSendCounts[r] = int((packed.size() - before) * kFloats);
                aSendOffsets[r] = int(before * kFloats);
                aRecvCounts[r] =
                    kFloats * restartedIn(opacities, std::size_t(o.first[r]), std::size_t(o.counts[r]), myPixels);
                aRecvOffsets[r] = int(got);
                got += std::size_t(aRecvCounts[r]);
                if (int(r) != rank) {
                    st.bytesSent += (packed.size() - before) * sizeof(glm::vec4);
                    st.bytesReceived += std::size_t(aRecvCounts[r] / kFloats) * sizeof(glm::vec4);
                }
            }
            std::vector<glm::vec4> got(std::size_t(aRecvOffsets[ranks - 1] + aRecvCounts[ranks - 1]) / kFloats);
            const auto ty = Clock::now();
            const int ra = MPI_Alltoallv(packed.empty() ? nullptr : &packed.data()->x, aSendCounts.data(),
                                         aSendOffsets.data(), MPI_FLOAT, got.empty() ? nullptr : &got.data()->x,
                                         aRecvCounts.data(), aRecvOffsets.data(), MPI_FLOAT, comm);
            st.exchangeSeconds += secondsSince(ty);
            if (auto ok = mpiStep(ra, "MPI_Alltoallv"); !ok)
                return ok.failure();
            for (std::size_t r = 0; r < ranks; ++r)
                unpackRestarted(std::span<const glm::vec4>(got).subspan(std::size_t(aRecvOffsets[r] / kFloats)),
                                opacities, std::size_t(o.first[r]), std::size_t(o.counts[r]), myPixels, received);
        }
    }
    std::vector<glm::vec4> mineDone(myPixels);
    Result<void> composited = myPixels > 0 ? compositeSegments(frame, background, ordered(), mineDone) : Result<void>();
    if (auto ok = agree(comm, composited); !ok)
        return ok.failure();
    // The bands to the root.
    std::vector<int> gatherCounts(ranks), gatherOffsets(ranks);
    for (std::size_t r = 0; r < ranks; ++r) {
        const auto [b, e] = band(count, size, int(r));
        gatherCounts[r] = int((e - b) * kFloats);
        gatherOffsets[r] = int(b * kFloats);
    }
    const auto tx = Clock::now();
    const int rc = MPI_Gatherv(mineDone.data() ? &mineDone.data()->x : nullptr, int(myPixels * kFloats), MPI_FLOAT,
                               rank == root ? &image.data()->x : nullptr, gatherCounts.data(), gatherOffsets.data(),
                               MPI_FLOAT, root, comm);
    st.exchangeSeconds += secondsSince(tx);
    if (rank != root)
        st.bytesSent += myPixels * sizeof(glm::vec4);
    else
        st.bytesReceived += (count - myPixels) * sizeof(glm::vec4);
    if (auto ok = mpiStep(rc, "MPI_Gatherv"); !ok)
        return ok.failure();
    st.seconds = secondsSince(t0);
    return st;
}

Result<CompositeStats> composite(MPI_Comm comm, const Decomposition& d, const Frame& frame, glm::dvec3 background,
                                 glm::dvec3 eye, std::span<const glm::vec4> segment, std::span<glm::vec4> image,
                                 int root, Method method, const Rerender& rerender)
{
    int rank = 0, size = 1;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    if (auto ok = agree(comm, d.blocks.size() == std::size_t(size)
                                  ? Result<void>()
                                  : fail("the decomposition has " + std::to_string(d.blocks.size()) + " blocks for " +
                                         std::to_string(size) + " ranks"));
        !ok)
        return ok.failure();
    const LocalBlock mine{rank, &frame, segment};
    return composite(comm, d, std::span<const LocalBlock>(&mine, 1), background, eye, image, root, method, rerender);
}

} // namespace bccray::mpi
