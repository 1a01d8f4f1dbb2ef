// bccray render --distributed: sort-last rendering over MPI (docs/distributed.md). Every rank
// takes the same options, reads or synthesises only its block of the volume (with ghosts),
// renders it on its backend and device, and the ranks composite; rank 0 writes the PNG. Every
// step's outcome is agreed on (mpi::agree), so a rank that fails ends every rank with its error.
#include "distributed_render.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>

#include <nlohmann/json.hpp>

#include "args.hpp"
#include "common_options.hpp"
#include "cpu_raycaster.hpp"
#include "distributed.hpp"
#include "image.hpp"
#include "mpi.hpp"
#include "prefilter.hpp"
#include "resample.hpp"
#include "scene.hpp"
#include "vulkan_backend.hpp"

namespace bccray::cli {

namespace {

// What a rank knows of the whole volume before reading any sample.
struct Whole
{
    Lattice lattice;                     // what is rendered (BCC where a CC file is resampled)
    glm::dvec3 boxMin{0.0}, boxMax{0.0};
    std::optional<RawLayout> raw;        // a raw file
    std::optional<Lattice> cc;           // a CC file resampled to `lattice` block by block
    std::optional<ResampleFilter> filter;
};

Result<Whole> wholeVolume(const VolumeOptions& v)
{
    Whole w;
    if (v.file.empty()) {
        if (v.synth != "ml")
            return fail("--distributed synthesises the Marschner-Lobb volume only");
        auto g = v.grid.empty() ? Result<Grid>(Grid::BCC) : gridNamed(v.grid);
        if (!g)
            return g.failure();
        auto lat = syntheticLattice(*g, v.res);
        if (!lat)
            return fail(lat.failure(), "--res");
        w.lattice = *lat;
        w.boxMin = glm::dvec3(-1.0);
        w.boxMax = glm::dvec3(1.0);
        return w;
    }
    if (!v.rawDims.empty()) {
        auto raw = rawLayout(v);
        if (!raw)
            return raw.failure();
        w.raw = *raw;
    }
    auto head = readVolumeHeader(v.file, w.raw);
    if (!head)
        return head.failure();
    w.lattice = head->lattice;
    w.boxMin = head->boxMin;
    w.boxMax = head->boxMax;
    if (v.grid.empty() || gridNamed(v.grid).value() == w.lattice.grid)
        return w;
    if (w.lattice.grid == Grid::BCC)
        return fail(v.file + " is a BCC volume; bccray resamples CC to BCC only (drop --grid cc)");
    auto bcc = bccLatticeFor(w.lattice);
    if (!bcc)
        return fail(bcc.failure(), v.file);
    w.cc = w.lattice;
    w.lattice = *bcc;
    w.filter = *resampleFilterFromName(v.filter);
    return w;
}

// The block's samples: Marschner-Lobb at the whole lattice's positions, or the block's part of
// the file (nothing else of it is read), resampled to BCC from the CC part around it where asked.
Result<Volume> loadBlock(const VolumeOptions& v, const Whole& w, const Decomposition& d, int b)
{
    const Block& k = d.blocks[std::size_t(b)];
    const Lattice lat = blockLattice(d, b);
    if (v.file.empty()) {
        Volume vol;
        vol.lattice = lat;
        vol.boxMin = w.boxMin;
        vol.boxMax = w.boxMax;
        auto& data = vol.samples.emplace<std::vector<float>>(vol.lattice.sampleCount());
        const glm::ivec3 n = vol.lattice.dims;
        for (int z = 0; z < n.z; ++z)
            for (int y = 0; y < n.y; ++y)
                for (int x = 0; x < n.x; ++x)
                    data[vol.lattice.linearIndex(glm::ivec3(x, y, z))] =
                        float(marschnerLobb(w.lattice.position(k.storedLo + glm::ivec3(x, y, z))));
        vol.updateRange();
        return vol;
    }
    const NonFinite policy = v.nonFinite == "zero" ? NonFinite::Zero : NonFinite::Reject;
    if (!w.cc) {
        auto vol = readVolumeBlock(v.file, w.raw, k.storedLo, k.storedHi);
        if (!vol)
            return vol.failure();
        if (auto r = treatNonFinite(*vol, policy); !r)
            return fail(r.failure(), v.file);
        return vol;
    }
    // The CC samples around the block's BCC samples: the filter's 4 taps, and for the cubic
    // B-spline the prefilter's margin (its coefficients then match the whole volume's within
    // |z|^16 = 1.4e-9 of the samples, z = sqrt3 - 2: docs/distributed.md).
    const Lattice& cc = *w.cc;
    const int margin = 3 + (*w.filter == ResampleFilter::CubicBSpline ? 16 : 0);
    const glm::dvec3 p0 = w.lattice.position(k.storedLo);
    const glm::dvec3 p1 = w.lattice.position(k.storedHi - glm::ivec3(1)) + 0.5 * w.lattice.spacing;
    glm::ivec3 lo, hi;
    for (int a = 0; a < 3; ++a) {
        lo[a] = std::clamp(int(std::floor((p0[a] - cc.origin[a]) / cc.spacing[a])) - margin, 0, cc.dims[a] - 1);
        hi[a] = std::clamp(int(std::ceil((p1[a] - cc.origin[a]) / cc.spacing[a])) + 1 + margin, lo[a] + 1, cc.dims[a]);
    }
    auto part = readVolumeBlock(v.file, w.raw, lo, hi);
    if (!part)
        return part.failure();
    if (auto r = treatNonFinite(*part, policy); !r)
        return fail(r.failure(), v.file);
    auto bcc = resample(*part, lat, *w.filter);
    if (!bcc)
        return fail(bcc.failure(), v.file);
    bcc->boxMin = w.boxMin;
    bcc->boxMax = w.boxMax;
    return bcc;
}

int finish(int code)
{
    MPI_Finalize();
    return code;
}

} // namespace

int runDistributedRender(const RenderOptions& cli, const CLI::App& cmd, const DistributedOptions& dist)
{
    const auto t0 = std::chrono::steady_clock::now();
    int initialised = 0;
    MPI_Initialized(&initialised);
    if (!initialised && MPI_Init(nullptr, nullptr) != MPI_SUCCESS)
        return error(kExitFailure, "--distributed: MPI_Init failed");
    MPI_Comm comm = MPI_COMM_WORLD;
    int rank = 0, size = 1;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);
    // Errors: every rank agrees, rank 0 prints the one line.
    auto stop = [&](int code, const Error& e) {
        if (rank == 0)
            error(code, e.message);
        return finish(code);
    };

    // The options, checked alike on every rank.
    Result<void> checked;
    std::optional<RenderOptions> eff;
    std::optional<Whole> whole;
    Scheme scheme = Scheme::CCTrilinear;
    RenderSettings rs;
    TransferFunction tf;
    std::optional<Decomposition> d;
    std::optional<AtomicFile> file;
    [&] {
        auto e = effectiveOptions(cmd, cli);
        if (!e) {
            checked = e.failure();
            return;
        }
        eff = *e;
        if (!eff->saveScene.empty()) {
            checked = fail("--save-scene is not written by --distributed renders");
            return;
        }
        if (auto c = eff->backend.check(); !c) {
            checked = c;
            return;
        }
        auto w = wholeVolume(eff->volume);
        if (!w) {
            checked = w.failure();
            return;
        }
        whole = *w;
        auto s = eff->volume.scheme(whole->lattice.grid);
        if (!s) {
            checked = s.failure();
            return;
        }
        scheme = *s;
        auto t = loadTf(eff->tf);
        if (!t) {
            checked = t.failure();
            return;
        }
        tf = *t;
        Volume shape; // the box and lattice, no samples: what the settings need of the volume
        shape.lattice = whole->lattice;
        shape.boxMin = whole->boxMin;
        shape.boxMax = whole->boxMax;
        auto r = renderSettings(*eff, shape);
        if (!r) {
            checked = r.failure();
            return;
        }
        rs = *r;
        auto g = ghostSamples(whole->lattice, scheme, rs);
        if (!g) {
            checked = g.failure();
            return;
        }
        const int blocks = dist.blocks > 0 ? dist.blocks : size;
        if (blocks < size) {
            checked = fail("--blocks " + std::to_string(blocks) + ": fewer blocks than the " + std::to_string(size) +
                           " ranks (each rank renders at least one)");
            return;
        }
        auto dd = decompose(whole->lattice, whole->boxMin, whole->boxMax, blocks, *g);
        if (!dd) {
            checked = dd.failure();
            return;
        }
        d = std::move(*dd);
    }();
    if (auto ok = mpi::agree(comm, checked); !ok)
        return stop(kExitUsage, ok.failure());
    Result<void> opened;
    if (rank == 0) {
        auto f = AtomicFile::open(eff->output);
        if (f)
            file.emplace(std::move(*f));
        else
            opened = f.failure();
    }
    if (auto ok = mpi::agree(comm, opened); !ok)
        return stop(kExitUsage, ok.failure());

    // This rank's blocks: read, prefiltered, prepared, rendered.
    const auto [firstBlock, lastBlock] = blocksOfRank(int(d->blocks.size()), size, rank);
    const auto tLoad = std::chrono::steady_clock::now();
    std::vector<Volume> vols;
    std::vector<Frame> frames;
    Result<void> loaded;
    for (int b = firstBlock; loaded && b < lastBlock; ++b) {
        auto block = [&]() -> Result<Volume> {
            try {
                auto v = loadBlock(eff->volume, *whole, *d, b);
                if (!v || !schemeNeedsPrefilter(scheme))
                    return v;
                return prefilterFor(*v, scheme); // the block's coefficients (docs/distributed.md: the margin)
            } catch (const std::bad_alloc&) {
                return fail(ErrorCode::out_of_host_memory, "block " + std::to_string(b) + ": out of memory");
            }
        }();
        if (block)
            vols.push_back(std::move(*block));
        else
            loaded = block.failure();
    }
    if (auto ok = mpi::agree(comm, loaded); !ok)
        return stop(kExitFailure, ok.failure());
    const double loadMs = msSince(tLoad);
    Result<void> prepared;
    for (int b = firstBlock; prepared && b < lastBlock; ++b) {
        auto frame = prepareBlockFrame(vols[std::size_t(b - firstBlock)], *d, b, tf, rs, scheme);
        if (frame)
            frames.push_back(std::move(*frame));
        else
            prepared = frame.failure();
    }
    if (auto ok = mpi::agree(comm, prepared); !ok)
        return stop(kExitUsage, ok.failure());

    const auto tRender = std::chrono::steady_clock::now();
    std::vector<RenderOutput> segs;
    std::string deviceName = "cpu";
    std::unique_ptr<VulkanSession> session;
    Result<void> rendered;
    if (eff->backend.vulkan()) {
        if (auto s = eff->backend.open(); s) {
            session = std::move(*s);
            deviceName = session->context->deviceName();
            // Blocks render from their samples (renderer.hpp: VolumeUpload::hardwareFiltering).
            if (session->hardwareFiltering && rank == 0)
                std::fprintf(stderr, "bccray: note: --fetch hardware: the blocks of a distributed render render exactly\n");
            session->hardwareFiltering = false;
        } else {
            rendered = s.failure();
        }
    }
    // A block's frame (or its restart frame) on this rank's backend.
    auto renderBlock = [&](int b, const Frame& frame) -> Result<RenderOutput> {
        const Volume& vol = vols[std::size_t(b - firstBlock)];
        if (!session)
            return renderCpu(vol, frame, eff->backend.threads);
        auto r = renderVulkan(*session, vol, frame, 1);
        if (!r)
            return r.failure();
        return std::move(r->output);
    };
    for (int b = firstBlock; rendered && b < lastBlock; ++b) {
        auto r = renderBlock(b, frames[std::size_t(b - firstBlock)]);
        if (r)
            segs.push_back(std::move(*r));
        else
            rendered = r.failure();
    }
    if (rendered && session)
        if (int v = validationStatus(session.get(), "no image written"); v != kExitOk)
            rendered = fail("the validation layer reported messages");
    const double renderMs = msSince(tRender);
    if (auto ok = mpi::agree(comm, rendered); !ok)
        return stop(kExitFailure, ok.failure());
    std::uint64_t samples = 0;
    std::vector<mpi::LocalBlock> mine;
    for (int b = firstBlock; b < lastBlock; ++b) {
        const RenderOutput& seg = segs[std::size_t(b - firstBlock)];
        samples += seg.totalSamples();
        mine.push_back({b, &frames[std::size_t(b - firstBlock)], seg.pixels});
    }

    // Compositing, then the image at rank 0.
    std::vector<glm::vec4> image(rank == 0 ? std::size_t(rs.width) * std::size_t(rs.height) : 0);
    const mpi::Method method = dist.composite == "gather" ? mpi::Method::Gather : mpi::Method::DirectSend;
    MPI_Barrier(comm); // the compositing time excludes waiting for the slowest render
    // dvr with early termination: the pixels whose segment holds samples the single render leaves
    // out are rendered again on the same backend (docs/distributed.md#early-ray-termination).
    const mpi::Rerender rerender = [&](const Frame& again, int b) -> Result<std::vector<glm::vec4>> {
        auto r = renderBlock(b, again);
        if (!r)
            return r.failure();
        if (session)
            if (int v = validationStatus(session.get(), "no image written"); v != kExitOk)
                return fail("the validation layer reported messages");
        return std::move(r->pixels);
    };
    auto st = mpi::composite(comm, *d, mine, rs.background, rs.camera.eye, image, 0, method, rerender);
    if (!st)
        return stop(kExitFailure, st.failure());
    Result<void> written;
    if (rank == 0) {
        if (auto w = writePng(*file, rs.width, rs.height, toRgba8(image)); !w)
            written = w;
        else if (auto c = file->commit(); !c)
            written = c;
    }
    if (auto ok = mpi::agree(comm, written); !ok)
        return stop(kExitFailure, ok.failure());

    if (eff->stats) {
        // Per rank: render and load times, samples, bytes; rank 0 prints the summary.
        constexpr int kStats = 8;
        double local[kStats] = {renderMs,
                                loadMs,
                                st->seconds * 1e3,
                                st->exchangeSeconds * 1e3,
                                double(st->bytesSent),
                                double(samples),
                                st->restartSeconds * 1e3,
                                double(st->restartedPixels)};
        std::vector<double> all(rank == 0 ? kStats * std::size_t(size) : 0);
        MPI_Gather(local, kStats, MPI_DOUBLE, rank == 0 ? all.data() : nullptr, kStats, MPI_DOUBLE, 0, comm);
        if (rank == 0) {
            nlohmann::json j;
            j["distributed"] = true;
            j["ranks"] = size;
            j["blocks"] = d->blocks.size();
            j["composite"] = dist.composite;
            j["backend"] = eff->backend.backend;
            j["device"] = deviceName;
            j["grid"] = gridName(whole->lattice.grid);
            j["interp"] = interpName(scheme);
            j["mode"] = modeName(rs.mode);
            j["width"] = rs.width;
            j["height"] = rs.height;
            j["dims"] = {whole->lattice.dims.x, whole->lattice.dims.y, whole->lattice.dims.z};
            j["ghost"] = {d->ghost.x, d->ghost.y, d->ghost.z};
            nlohmann::json per = nlohmann::json::array();
            double renderMax = 0.0, compMax = 0.0, exMax = 0.0, bytes = 0.0, allSamples = 0.0, restarted = 0.0;
            std::uint64_t stored = 0;
            for (int r = 0; r < size; ++r) {
                const double* v = all.data() + kStats * r;
                const auto [first, last] = blocksOfRank(int(d->blocks.size()), size, r);
                std::uint64_t storedHere = 0;
                for (int k = first; k < last; ++k) {
                    const Block& b = d->blocks[std::size_t(k)];
                    const glm::ivec3 n = b.storedHi - b.storedLo;
                    storedHere += std::uint64_t(n.x) * std::uint64_t(n.y) * std::uint64_t(n.z);
                }
                stored += storedHere;
                per.push_back({{"rank", r},
                               {"render_ms", v[0]},
                               {"load_ms", v[1]},
                               {"composite_ms", v[2]},
                               {"exchange_ms", v[3]},
                               {"bytes_sent", v[4]},
                               {"samples", v[5]},
                               {"restart_ms", v[6]},
                               {"restarted_pixels", v[7]},
                               {"blocks", last - first},
                               {"stored_samples", storedHere}});
                renderMax = std::max(renderMax, v[0]);
                compMax = std::max(compMax, v[2]);
                exMax = std::max(exMax, v[3]);
                bytes += v[4];
                allSamples += v[5];
                restarted += v[7];
            }
            j["per_rank"] = per;
            j["render_ms"] = renderMax; // the slowest rank's
            j["composite_ms"] = compMax;
            j["exchange_ms"] = exMax;
            j["bytes_exchanged"] = bytes;
            j["samples"] = allSamples; // of the first pass
            j["restarted_pixels"] = restarted; // rendered again, all ranks (composite_ms includes it)
            j["stored_samples"] = stored;
            j["lattice_samples"] = whole->lattice.sampleCount();
            j["total_ms"] = msSince(t0);
            std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
        }
    }
    return finish(kExitOk);
}

} // namespace bccray::cli
