#include "bench_command.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "accuracy.hpp"
#include "args.hpp"
#include "bench_report.hpp"
#include "bench_skipping.hpp"
#include "common_options.hpp"
#include "cpu_raycaster.hpp"
#include "image.hpp"
#include "resample.hpp"
#include "prefilter.hpp"

namespace bccray::cli {

namespace {

struct BenchOptions
{
    bool quick = false;
    std::string out = "bench";
    std::string backend = "both";
    std::string device;
    bool validate = false;
    std::string fetch = "auto"; // the Vulkan rows' volume reads (BackendOptions::fetch)
    int threads = 0;
    std::vector<int> res{40, 64};
    std::string size = "512x512";
    int repeat = 5;
    std::size_t points = 1000000;
    std::uint64_t seed = 1;
    double truthStep = 0.05;
    std::string reportFrom; // regenerate the report from a results.json instead of measuring
    // A file volume instead of Marschner-Lobb (its BCC counterpart is resampled with `filter`).
    std::string volume;
    std::string tf;
    std::string filter = "bspline3";
    bool skipping = false; // `bench --skipping` instead of the sweep
    std::vector<std::string> scenes; // `bench --skipping --scene`
};

struct LatticeVariant
{
    Grid grid;
    double bccScale;
    const char* name;
};

constexpr LatticeVariant kLattices[] = {
    {Grid::CC, 1.0, "cc"},
    {Grid::BCC, 1.0, "bcc-equivalent"},
    {Grid::BCC, 0.0, "bcc-same-samples"}, // scale filled in from bccSameSamplesScale()
};

// The paper's view: cos(theta) = 0.9366 between the central ray and z (docs/reference.md#the-papers-view).
OrbitView paperView()
{
    OrbitView v;
    v.azimuthDeg = 30.0;
    v.elevationDeg = std::asin(0.9366) * 180.0 / 3.14159265358979323846;
    v.distance = 3.0;
    v.fovDeg = 30.0;
    return v;
}

double rmse(const RenderOutput& a, const RenderOutput& truth)
{
    double sum = 0.0;
    for (std::size_t i = 0; i < a.pixels.size(); ++i)
        for (int c = 0; c < 3; ++c) {
            const double d = double(a.pixels[i][c]) - double(truth.pixels[i][c]);
            sum += d * d;
        }
    return std::sqrt(sum / double(3 * a.pixels.size()));
}

double psnr(double e)
{
    return e > 0.0 ? 20.0 * std::log10(1.0 / e) : std::numeric_limits<double>::infinity();
}

void progress(std::size_t done, std::size_t total, const std::string& what)
{
    std::fprintf(stderr, "\rbccray bench: [%zu/%zu] %-60.60s", done, total, what.c_str());
    std::fflush(stderr);
}

int runReport(const BenchOptions& o)
{
    BenchMeta meta;
    auto rows = readBenchRows(o.reportFrom, &meta);
    if (!rows)
        return error(kExitUsage, rows.error());
    std::error_code ec;
    std::filesystem::create_directories(o.out, ec);
    if (ec)
        return error(kExitUsage, "cannot create output directory '" + o.out + "': " + ec.message());
    if (auto w = writeBenchReport(o.out, meta, *rows); !w)
        return error(kExitFailure, w.error());
    return kExitOk;
}

// Opens the Vulkan session unless --backend cpu; null for the CPU backend.
Result<std::unique_ptr<VulkanSession>> openBenchSession(const BenchOptions& o)
{
    if (o.backend == "cpu")
        return std::unique_ptr<VulkanSession>();
    BackendOptions bo;
    bo.device = o.device;
    bo.validate = o.validate;
    bo.fetch = o.fetch;
    return bo.open();
}

// A row's timings (median, min, max of ms; the paired reference's median) and its image error.
void setTimesAndError(BenchRow& r, const std::vector<double>& ms, const std::vector<double>& refMs,
                      const RenderOutput& out, const RenderOutput& truth)
{
    const Timing t = summarize(ms);
    r.renderMs = t.median;
    r.renderMsMin = t.min;
    r.renderMsMax = t.max;
    r.refMs = summarize(refMs).median;
    r.samples = out.totalSamples();
    r.imageRmse = rmse(out, truth);
    r.imagePsnr = psnr(r.imageRmse);
}

// Writes the report and checks the validation layer's verdict.
int finishBench(const BenchOptions& o, const BenchMeta& meta, const std::vector<BenchRow>& rows,
                const VulkanSession* session, std::chrono::steady_clock::time_point t0)
{
    if (auto w = writeBenchReport(o.out, meta, rows); !w)
        return error(kExitFailure, w.error());
    if (int v = validationStatus(session, "results are suspect"); v != kExitOk)
        return v;
    std::fprintf(stderr, "bccray bench: %zu rows in %s (%.0f s)\n", rows.size(), o.out.c_str(),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    return kExitOk;
}

// `bench --volume`: every scheme on the file's CC lattice and on its BCC resampling, timed like the
// Marschner-Lobb sweep; there is no analytic function, so the image error is against CC trilinear
// at the truth step on the original data.
int runVolumeBench(const BenchOptions& o, glm::ivec2 size)
{
    const auto t0 = std::chrono::steady_clock::now();
    auto cc = loadCcVolume(o.volume, o.filter, "bench --volume");
    if (!cc)
        return error(kExitUsage, cc.error());
    TransferFunction tf = TransferFunction::defaultPreset();
    if (!o.tf.empty()) {
        auto t = TransferFunction::load(o.tf);
        if (!t)
            return error(kExitUsage, t.error());
        tf = *t;
    } else {
        // A ramp over the data: transparent at the minimum, a quarter opaque per unit at the maximum.
        const double lo = cc->minValue, hi = cc->maxValue;
        if (!std::isfinite(lo) || !std::isfinite(hi))
            return error(kExitUsage, o.volume + " has non-finite samples; give --tf");
        tf.points = {TfPoint{lo, glm::dvec4(0.0)}, TfPoint{std::max(hi, lo + 1e-6 * std::max(1.0, std::abs(lo))),
                                                          glm::dvec4(1.0, 1.0, 1.0, 0.25)}};
    }
    auto bcc = resampleToBcc(*cc, *resampleFilterFromName(o.filter));
    if (!bcc)
        return error(kExitUsage, bcc.error());
    std::error_code ec;
    std::filesystem::create_directories(o.out, ec);
    if (ec)
        return error(kExitUsage, "cannot create output directory '" + o.out + "': " + ec.message());
    auto opened = openBenchSession(o);
    if (!opened)
        return error(kExitFailure, opened.error());
    std::unique_ptr<VulkanSession> session = std::move(*opened);
    // Rows rendered with --fetch hardware say so with the device (their times and errors are the
    // filtered path's for CC trilinear and BCC sheared).
    const std::string deviceName = session ? session->context->deviceName() + (o.fetch == "hardware" ? " (--fetch hardware)" : "") : "cpu";
    const bool useCpu = o.backend != "vulkan";
    const glm::dvec3 eq = cc->lattice.ccEquivalentSpacing();
    RenderSettings base;
    base.width = size.x;
    base.height = size.y;
    base.camera = orbitCamera(*cc, paperView());
    base.unitLength = std::min({eq.x, eq.y, eq.z}); // both lattices step and absorb in units of the CC spacing
    base.shading.enabled = false;
    auto render = [&](const Volume& v, const Frame& f, bool gpu) -> Result<RenderOutput> {
        if (gpu) {
            auto r = renderVulkan(*session, v, f, 1);
            if (!r)
                return r.failure();
            return std::move(r->output);
        }
        return renderCpu(v, f, o.threads);
    };
    // The reference image, on the fastest backend there is.
    RenderSettings ts = base;
    ts.step = o.truthStep;
    auto tframe = prepareFrame(*cc, tf, ts, Scheme::CCTrilinear);
    if (!tframe)
        return error(kExitUsage, tframe.error());
    progress(0, 1, "reference: CC trilinear at step " + std::to_string(o.truthStep));
    auto truth = render(*cc, *tframe, session != nullptr);
    if (!truth)
        return error(kExitFailure, truth.error());
    RenderSettings refSettings = base;
    refSettings.step = 0.5;
    auto refFrame = prepareFrame(*cc, tf, refSettings, Scheme::CCTrilinear);
    if (!refFrame)
        return error(kExitUsage, refFrame.error());

    struct Job
    {
        const Volume* vol;
        const char* lattice;
        Scheme scheme;
        double step; // 0: plane-locked
    };
    std::vector<Job> jobs;
    const std::vector<double> steps = o.quick ? std::vector<double>{0.5} : std::vector<double>{0.5, 0.3};
    // The coefficient volumes of the schemes that interpolate coefficients (CC bspline, the BCC box
    // splines), each computed once from its grid's samples.
    std::map<Scheme, Volume> coefficients;
    for (const Volume* v : {&*cc, &*bcc})
        for (Scheme s : allSchemes()) {
            if (schemeGrid(s) != v->lattice.grid)
                continue;
            const char* lattice = v == &*cc ? "cc-volume" : "bcc-resampled";
            const Volume* used = v;
            if (schemeNeedsPrefilter(s)) {
                auto c = prefilterFor(*v, s);
                if (!c)
                    return error(kExitUsage, c.error());
                used = &coefficients.emplace(s, std::move(*c)).first->second;
            }
            if (planeLocked(s))
                jobs.push_back({used, lattice, s, 0.0});
            else
                for (double st : steps)
                    jobs.push_back({used, lattice, s, st});
        }
    const int refRepeats = o.quick ? std::min(o.repeat, 3) : o.repeat;
    std::vector<BenchRow> rows;
    std::size_t done = 0;
    for (const Job& job : jobs) {
        RenderSettings rs = base;
        rs.step = job.step > 0.0 ? job.step : 0.5;
        auto frame = prepareFrame(*job.vol, tf, rs, job.scheme);
        if (!frame)
            return error(kExitUsage, frame.error());
        BenchRow row;
        row.grid = std::string(gridName(job.vol->lattice.grid));
        row.lattice = job.lattice;
        row.interp = std::string(interpName(job.scheme));
        row.latticeSamples = row.storedSamples = job.vol->sampleCount();
        row.step = frame->stepCC;
        row.stepLabel = job.step > 0.0 ? "" : "locked";
        for (int backend = 0; backend < 2; ++backend) {
            const bool gpu = backend == 0;
            if ((gpu && !session) || (!gpu && !useCpu))
                continue;
            progress(done, jobs.size(), row.lattice + " " + row.interp + " step " + std::to_string(row.step).substr(0, 5) +
                                            (gpu ? " (vulkan)" : " (cpu)"));
            std::vector<double> ms, refMs;
            RenderOutput out;
            for (int i = 0; i < o.repeat; ++i) {
                for (int pass = i < refRepeats ? 0 : 1; pass < 2; ++pass) {
                    const bool ref = pass == 0;
                    const auto t1 = std::chrono::steady_clock::now();
                    std::vector<double> gpuMs;
                    if (gpu) {
                        auto r = ref ? renderVulkan(*session, *cc, *refFrame, 1)
                                     : renderVulkan(*session, *job.vol, *frame, 1);
                        if (!r)
                            return error(kExitFailure, r.error());
                        (ref ? refMs : ms).push_back(r->renderMs.front());
                        if (!ref)
                            out = std::move(r->output);
                    } else {
                        RenderOutput r = ref ? renderCpu(*cc, *refFrame, o.threads)
                                             : renderCpu(*job.vol, *frame, o.threads);
                        (ref ? refMs : ms).push_back(
                            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count());
                        if (!ref)
                            out = std::move(r);
                    }
                }
            }
            BenchRow r = row;
            r.backend = gpu ? "vulkan" : "cpu";
            r.device = gpu ? deviceName : "cpu";
            setTimesAndError(r, ms, refMs, out, *truth);
            r.wallMs = r.renderMs;
            rows.push_back(r);
        }
        ++done;
    }
    progress(done, jobs.size(), "writing results");
    std::fprintf(stderr, "\n");
    BenchMeta meta;
    meta.device = deviceName;
    meta.width = size.x;
    meta.height = size.y;
    meta.repeats = o.repeat;
    meta.truthStep = o.truthStep;
    meta.quick = o.quick;
    meta.volume = std::filesystem::path(o.volume).filename().string();
    return finishBench(o, meta, rows, session.get(), t0);
}

int runBench(const BenchOptions& o)
{
    if (!o.reportFrom.empty())
        return runReport(o);
    const auto t0 = std::chrono::steady_clock::now();
    auto size = parseSize("--size", o.size);
    if (!size)
        return error(kExitUsage, size.error());
    if (o.repeat < 1 || o.repeat > 1000 || o.points == 0 || o.points > 100000000 || !(o.truthStep >= 1e-3))
        return error(kExitUsage, "--repeat must lie in 1..1000, --points in 1..1e8, --truth-step at least 0.001");
    if (!o.volume.empty())
        return runVolumeBench(o, *size);
    if (!o.tf.empty())
        return error(kExitUsage, "--tf applies to --volume (Marschner-Lobb uses its preset)");
    for (int N : o.res)
        for (Grid g : {Grid::CC, Grid::BCC})
            if (auto lat = syntheticLattice(g, N, g == Grid::BCC ? bccSameSamplesScale() : 1.0); !lat)
                return error(kExitUsage, "--res: " + lat.error());
    std::error_code ec;
    std::filesystem::create_directories(o.out, ec);
    if (ec)
        return error(kExitUsage, "cannot create output directory '" + o.out + "': " + ec.message());
    const bool useCpu = o.backend != "vulkan";

    auto opened = openBenchSession(o);
    if (!opened)
        return error(kExitFailure, opened.error());
    std::unique_ptr<VulkanSession> session = std::move(*opened);
    // Rows rendered with --fetch hardware say so with the device (their times and errors are the
    // filtered path's for CC trilinear and BCC sheared).
    const std::string deviceName = session ? session->context->deviceName() + (o.fetch == "hardware" ? " (--fetch hardware)" : "") : "cpu";

    const TransferFunction tf = TransferFunction::defaultPreset();
    const auto pts = randomDomainPoints(o.points, o.seed);
    const std::vector<double> freeSteps = o.quick ? std::vector<double>{0.5} : std::vector<double>{0.5, 0.3};

    // Enumerate first, so the progress line can count.
    struct Job
    {
        int res;
        LatticeVariant lattice;
        Scheme scheme;
        double step;       // requested; 0 for plane-locked schemes
        std::string label; // "plane", "half-plane", a number, or "locked"
    };
    std::vector<Job> jobs;
    for (int N : o.res)
        for (LatticeVariant lv : kLattices) {
            if (lv.bccScale == 0.0)
                lv.bccScale = bccSameSamplesScale();
            for (Scheme s : allSchemes()) {
                if (schemeGrid(s) != lv.grid)
                    continue;
                if (planeLocked(s)) {
                    jobs.push_back({N, lv, s, 0.0, "locked"});
                    continue;
                }
                // The paper renders free schemes at the plane-locked rates too (Tables 2-4).
                if (!o.quick) {
                    if (lv.grid == Grid::BCC)
                        jobs.push_back({N, lv, s, -1.0, "plane"});
                    jobs.push_back({N, lv, s, -2.0, "half-plane"});
                }
                for (double st : freeSteps)
                    jobs.push_back({N, lv, s, st, ""});
            }
        }

    // --quick times the paired reference and the fetch-bound kernel 3 times instead of --repeat.
    const int refRepeats = o.quick ? std::min(o.repeat, 3) : o.repeat;
    std::vector<BenchRow> rows;
    std::map<int, RenderOutput> truths;
    // Per resolution: CC trilinear at step 0.5, rendered alternately with every configuration so
    // that time ratios hold even when the machine's speed drifts during the run.
    std::map<int, Volume> refVolumes;
    std::map<int, Frame> refFrames;
    std::map<std::string, ReconstructionError> reconErrors;
    std::size_t done = 0;
    for (const Job& job : jobs) {
        const double T = 2.0 / job.res;
        auto vol = synthMarschnerLobb(job.lattice.grid, job.res, job.lattice.bccScale);
        if (!vol)
            return error(kExitUsage, "--res: " + vol.error());
        if (schemeNeedsPrefilter(job.scheme)) { // the coefficient volume, on both backends
            auto coef = prefilterFor(*vol, job.scheme);
            if (!coef)
                return error(kExitUsage, coef.error());
            *vol = std::move(*coef);
        }
        RenderSettings rs;
        rs.width = size->x;
        rs.height = size->y;
        rs.camera = orbitCamera(*vol, paperView());
        rs.unitLength = T; // every lattice of resolution N steps and absorbs in units of T = 2/N
        // Unshaded: the times and errors are the reconstruction's (shading adds six reconstructions
        // per visible sample, the same for every scheme).
        rs.shading.enabled = false;

        // Ground truth for this resolution: the analytic function on the same rays.
        if (!truths.count(job.res)) {
            progress(done, jobs.size(), "ground truth N=" + std::to_string(job.res));
            RenderSettings ts = rs;
            ts.step = o.truthStep;
            auto ccVol = synthMarschnerLobb(Grid::CC, job.res);
            auto tframe = prepareFrame(*ccVol, tf, ts, Scheme::CCTrilinear);
            if (!tframe)
                return error(kExitUsage, tframe.error());
            truths[job.res] = renderAnalytic(*ccVol, *tframe, &marschnerLobb, o.threads);
            RenderSettings refSettings = rs;
            refSettings.step = 0.5;
            auto rf = prepareFrame(*ccVol, tf, refSettings, Scheme::CCTrilinear);
            if (!rf)
                return error(kExitUsage, rf.error());
            refFrames[job.res] = *rf;
            refVolumes[job.res] = std::move(*ccVol);
        }
        const RenderOutput& truth = truths[job.res];
        const Volume& refVol = refVolumes[job.res];
        const Frame& refFrame = refFrames[job.res];

        // Plane-rate steps of free schemes: the step the plane scheme of this lattice uses.
        rs.step = job.step > 0.0 ? job.step : 0.5; // plane-locked schemes ignore it
        if (job.step < 0.0) {
            const Scheme ref = job.lattice.grid == Grid::CC ? (job.step == -1.0 ? Scheme::CCBilinear : Scheme::CCBilinearMid)
                                                            : (job.step == -1.0 ? Scheme::BCCBilinear : Scheme::BCCBilinearMid);
            auto rf = prepareFrame(*vol, tf, rs, ref);
            if (!rf)
                return error(kExitUsage, rf.error());
            rs.step = rf->stepCC;
        }
        auto frame = prepareFrame(*vol, tf, rs, job.scheme);
        if (!frame)
            return error(kExitUsage, frame.error());

        const std::string key = std::to_string(job.res) + job.lattice.name + std::string(interpName(job.scheme));
        if (!reconErrors.count(key)) {
            progress(done, jobs.size(), "reconstruction error " + key);
            const ProbeFrame at = probeFrame(*vol, frame->shear);
            auto values = probeValues(session.get(), *vol, at, job.scheme, pts, o.threads);
            if (!values)
                return error(kExitFailure, values.error());
            reconErrors[key] = reconstructionError(pts, *values);
        }

        BenchRow row;
        row.grid = std::string(gridName(job.lattice.grid));
        row.lattice = job.lattice.name;
        row.interp = std::string(interpName(job.scheme));
        row.res = job.res;
        row.latticeSamples = vol->samplesInBox();
        row.storedSamples = vol->lattice.sampleCount();
        row.step = frame->stepCC;
        row.stepLabel = job.label;
        row.rms = reconErrors[key].rms;
        row.maxErr = reconErrors[key].max;
        const std::string what = row.lattice + " " + row.interp + " N=" + std::to_string(job.res) + " step " +
                                 std::to_string(row.step).substr(0, 5);
        if (session) {
            progress(done, jobs.size(), what + " (vulkan)");
            std::vector<double> ms, wall, refMs;
            RenderOutput out;
            for (int i = 0; i < o.repeat; ++i) {
                if (i < refRepeats) {
                    auto rr = renderVulkan(*session, refVol, refFrame, 1);
                    if (!rr)
                        return error(kExitFailure, rr.error());
                    refMs.push_back(rr->renderMs.front());
                }
                auto r = renderVulkan(*session, *vol, *frame, 1);
                if (!r)
                    return error(kExitFailure, r.error());
                ms.push_back(r->renderMs.front());
                wall.push_back(r->wallMs.front());
                out = std::move(r->output);
            }
            Frame fb = *frame;
            fb.fetchBound = true;
            auto f = renderVulkan(*session, *vol, fb, refRepeats);
            if (!f)
                return error(kExitFailure, f.error());
            BenchRow v = row;
            v.backend = "vulkan";
            v.device = deviceName;
            setTimesAndError(v, ms, refMs, out, truth);
            v.wallMs = summarize(wall).median;
            v.fetchBoundMs = summarize(f->renderMs).median;
            rows.push_back(v);
        }
        if (useCpu) {
            progress(done, jobs.size(), what + " (cpu)");
            std::vector<double> ms, refMs;
            RenderOutput out;
            auto since = [](std::chrono::steady_clock::time_point t1) {
                return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
            };
            for (int i = 0; i < o.repeat; ++i) {
                auto t1 = std::chrono::steady_clock::now();
                if (i < refRepeats) {
                    (void)renderCpu(refVol, refFrame, o.threads);
                    refMs.push_back(since(t1));
                }
                t1 = std::chrono::steady_clock::now();
                out = renderCpu(*vol, *frame, o.threads);
                ms.push_back(since(t1));
            }
            BenchRow c = row;
            c.backend = "cpu";
            c.device = "cpu";
            setTimesAndError(c, ms, refMs, out, truth);
            c.wallMs = c.renderMs;
            rows.push_back(c);
        }
        ++done;
    }
    progress(done, jobs.size(), "writing results");
    std::fprintf(stderr, "\n");

    BenchMeta meta;
    meta.device = deviceName;
    meta.width = size->x;
    meta.height = size->y;
    meta.repeats = o.repeat;
    meta.points = o.points;
    meta.seed = o.seed;
    meta.truthStep = o.truthStep;
    meta.quick = o.quick;
    return finishBench(o, meta, rows, session.get(), t0);
}

} // namespace

void addBenchCommand(CLI::App& app, int* exitCode)
{
    auto o = std::make_shared<BenchOptions>();
    CLI::App* cmd = app.add_subcommand(
        "bench", "Run time against error: every scheme, step and budget on Marschner-Lobb, both backends");
    cmd->add_flag("--quick", o->quick,
                  "Steps 0.5 and plane-locked only, ground truth at step 0.1, reference and fetch-bound timed 3 times, "
                  "Vulkan only unless --backend says");
    cmd->add_option("--out", o->out, "Output directory")->capture_default_str();
    auto* be = cmd->add_option("--backend", o->backend, "vulkan, cpu or both")
                   ->check(CLI::IsMember({"vulkan", "cpu", "both"}))
                   ->capture_default_str();
    cmd->add_option("--device", o->device, "Vulkan device: index or name substring");
    cmd->add_flag("--validate", o->validate, "Enable the Khronos validation layer; exit 3 on any message");
    cmd->add_option("--fetch", o->fetch,
                    "Vulkan volume reads, as for render (hardware: CC trilinear and BCC sheared through the device's "
                    "linear filtering; the sweep only, with --backend vulkan)")
        ->check(CLI::IsMember({"auto", "texel", "packed", "hardware"}))
        ->capture_default_str();
    cmd->add_option("--threads", o->threads, "CPU threads (0: all cores)")->capture_default_str();
    cmd->add_option("--res", o->res, "Resolutions N")->delimiter(',')->capture_default_str();
    cmd->add_option("--size", o->size, "Image size")->capture_default_str();
    cmd->add_option("--repeat", o->repeat, "Timed renders per configuration (median, min, max)")->capture_default_str();
    cmd->add_option("--points", o->points, "Random points for the reconstruction error")->capture_default_str();
    cmd->add_option("--seed", o->seed, "Seed of the points")->capture_default_str();
    auto* ts = cmd->add_option("--truth-step", o->truthStep, "Step of the ground-truth render")->capture_default_str();
    cmd->add_option("--volume", o->volume,
                    "A CC volume file instead of Marschner-Lobb: every scheme on it and on its BCC resampling; image "
                    "error against CC trilinear at --truth-step");
    cmd->add_option("--tf", o->tf, "Transfer function for --volume (default: a ramp over the data)");
    cmd->add_option("--filter", o->filter, "CC -> BCC resampling filter for --volume")->capture_default_str();
    cmd->add_flag("--skipping", o->skipping,
                  "Empty-space skipping instead of the sweep: time with and without it, speed-up and largest image "
                  "difference, on Marschner-Lobb (first --res) and --volume, both grids (--backend defaults to vulkan)");
    cmd->add_option("--scene", o->scenes, "With --skipping: scene files to time as they are (repeatable)");
    cmd->add_option("--report-from", o->reportFrom,
                    "Write tables and plot to --out from an earlier run's results.json, measuring nothing");
    cmd->callback([o, exitCode, be, ts] {
        if (o->quick) {
            if (be->count() == 0)
                o->backend = "vulkan";
            if (ts->count() == 0)
                o->truthStep = 0.1;
        }
        if (o->fetch == "hardware" && (o->backend != "vulkan" || o->skipping)) {
            *exitCode = error(kExitUsage, "--fetch hardware: the sweep with --backend vulkan only (the CPU renders exactly)");
            return;
        }
        if (o->skipping) {
            if (!o->reportFrom.empty() || o->quick) {
                *exitCode = error(kExitUsage, "--skipping excludes --report-from and --quick");
                return;
            }
            SkippingBenchOptions so;
            so.out = o->out;
            so.backend = be->count() ? o->backend : "vulkan";
            so.device = o->device;
            so.validate = o->validate;
            so.threads = o->threads;
            so.res = o->res.empty() ? 64 : o->res.front();
            so.size = o->size;
            so.repeat = o->repeat;
            so.volume = o->volume;
            so.tf = o->tf;
            so.filter = o->filter;
            so.scenes = o->scenes;
            *exitCode = runSkippingBench(so);
            return;
        }
        if (!o->scenes.empty()) {
            *exitCode = error(kExitUsage, "--scene applies to bench --skipping only");
            return;
        }
        *exitCode = runBench(*o);
    });
}

} // namespace bccray::cli
