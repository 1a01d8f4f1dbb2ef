#include "bench_skipping.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "args.hpp"
#include "common_options.hpp"
#include "cpu_raycaster.hpp"
#include "image.hpp"
#include "macrocells.hpp"
#include "resample.hpp"
#include "scene.hpp"

namespace bccray::cli {

namespace {

// One row's render: a volume with its transfer function, settings and scheme.
struct Job
{
    std::string name; // "marschner-lobb N=64", the file's name, the scene file's name
    const Volume* vol;
    const TransferFunction* tf;
    RenderSettings settings;
    Scheme scheme;
};

struct Row
{
    std::string volume, grid, interp, backend;
    bool shaded = true;
    double offMs = 0.0, onMs = 0.0;   // medians
    double rebuildMs = 0.0;           // median: the frame's skipping table after a transfer-function change
    double pairedRatio = 0.0;         // median over the repeats of off/on, each pair back to back
    float maxDiff = 0.0f;             // largest float channel difference between the images
    int maxDiff8 = 0;                 // the same in 8-bit
    std::uint64_t samplesOff = 0, samplesOn = 0, leapt = 0, rays = 0;
    std::size_t cells = 0, skippable = 0;
    TransparencyCount empty; // of the samples without skipping (dvr, CPU count)
};

void compare(const RenderOutput& a, const RenderOutput& b, Row& row)
{
    const auto a8 = toRgba8(a.pixels), b8 = toRgba8(b.pixels);
    for (std::size_t i = 0; i < a.pixels.size(); ++i)
        for (int c = 0; c < 4; ++c) {
            const float d = std::abs(a.pixels[i][c] - b.pixels[i][c]);
            // A NaN in either image counts as the largest difference there is.
            row.maxDiff = d == d ? std::max(row.maxDiff, d) : INFINITY;
            row.maxDiff8 = std::max(row.maxDiff8, std::abs(int(a8[4 * i + std::size_t(c)]) - int(b8[4 * i + std::size_t(c)])));
        }
}

std::string tableOf(const std::vector<Row>& rows)
{
    std::ostringstream t;
    t << "| volume | grid | scheme | shading | backend | no skip ms | skip ms | speed-up | paired | max diff | "
         "samples in empty space | samples left out | of the empty ones | cells skippable | leaps per ray | "
         "rebuild ms |\n";
    t << "|---|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const Row& r : rows) {
        const double saved = r.samplesOff > 0 ? 1.0 - double(r.samplesOn) / double(r.samplesOff) : 0.0;
        const double empty = r.empty.classified ? double(r.empty.transparent) / double(r.empty.classified) : 0.0;
        const double ofEmpty = r.empty.transparent
                                   ? (double(r.samplesOff) - double(r.samplesOn)) / double(r.empty.transparent)
                                   : 0.0;
        t << "| " << r.volume << " | " << r.grid << " | " << r.interp << " | " << (r.shaded ? "phong" : "none")
          << " | " << r.backend << " | " << fmt("%.1f", r.offMs) << " | " << fmt("%.1f", r.onMs) << " | "
          << fmt("%.2f", r.offMs / r.onMs) << "x | " << fmt("%.2f", r.pairedRatio) << "x | "
          << (r.maxDiff == 0.0f ? std::string("0") : fmt("%.3g", r.maxDiff)) << " | "
          << (r.empty.classified ? fmt("%.1f", 100.0 * empty) + "%" : std::string("-")) << " | "
          << fmt("%.1f", 100.0 * saved) << "% | "
          << (r.empty.transparent ? fmt("%.1f", 100.0 * ofEmpty) + "%" : std::string("-")) << " | "
          << fmt("%.1f", r.cells ? 100.0 * double(r.skippable) / double(r.cells) : 0.0) << "% | "
          << fmt("%.1f", r.rays ? double(r.leapt) / double(r.rays) : 0.0) << " | " << fmt("%.2f", r.rebuildMs)
          << " |\n";
    }
    return t.str();
}

} // namespace

int runSkippingBench(const SkippingBenchOptions& o)
{
    const auto t0 = std::chrono::steady_clock::now();
    auto size = parseSize("size", o.size);
    if (!size)
        return error(kExitUsage, size.error());
    if (o.repeat < 1 || o.repeat > 1000)
        return error(kExitUsage, "--repeat must be in 1..1000");
    if (o.backend != "vulkan" && o.backend != "cpu" && o.backend != "both")
        return error(kExitUsage, "--backend must be vulkan, cpu or both");

    // The volumes: Marschner-Lobb on both grids, and the file on its own CC lattice and resampled.
    std::vector<Volume> volumes;
    std::vector<std::string> names;
    std::vector<TransferFunction> tfs;
    volumes.reserve(4);
    tfs.reserve(2);
    tfs.push_back(TransferFunction::defaultPreset());
    for (Grid g : {Grid::CC, Grid::BCC}) {
        auto v = synthMarschnerLobb(g, o.res);
        if (!v)
            return error(kExitUsage, v.error());
        volumes.push_back(std::move(*v));
        names.push_back("marschner-lobb N=" + std::to_string(o.res));
    }
    if (!o.volume.empty()) {
        auto cc = loadCcVolume(o.volume, o.filter, "bench --skipping");
        if (!cc)
            return error(kExitUsage, cc.error());
        if (!o.tf.empty()) {
            auto t = TransferFunction::load(o.tf);
            if (!t)
                return error(kExitUsage, t.error());
            tfs.push_back(*t);
        } else {
            // Air transparent: nothing below a tenth of the range, then a ramp.
            const double lo = cc->minValue, hi = std::max(double(cc->maxValue), cc->minValue + 1e-6);
            TransferFunction t;
            t.points = {TfPoint{lo + 0.1 * (hi - lo), glm::dvec4(0.0)}, TfPoint{hi, glm::dvec4(1.0, 1.0, 1.0, 0.5)}};
            tfs.push_back(t);
        }
        auto bcc = resampleToBcc(*cc, *resampleFilterFromName(o.filter));
        if (!bcc)
            return error(kExitUsage, bcc.error());
        volumes.push_back(std::move(*cc));
        volumes.push_back(std::move(*bcc));
        const std::string file = std::filesystem::path(o.volume).filename().string();
        names.push_back(file);
        names.push_back(file);
    }
    std::vector<Job> jobs;
    for (std::size_t i = 0; i < volumes.size(); ++i) {
        // Marschner-Lobb: the default orbit; the file: from the front, slightly above. Shaded and not.
        OrbitView view;
        if (i >= 2) {
            view.azimuthDeg = 180.0;
            view.elevationDeg = 10.0;
        }
        for (bool shaded : {true, false}) {
            RenderSettings rs;
            rs.width = size->x;
            rs.height = size->y;
            rs.camera = orbitCamera(volumes[i], view);
            rs.shading.enabled = shaded;
            jobs.push_back({names[i], &volumes[i], &tfs[i < 2 ? 0 : 1], rs, defaultScheme(volumes[i].lattice.grid)});
        }
    }
    // Scene files: as they are (their size, camera, scheme, shading and mode).
    std::vector<RenderJob> sceneJobs;
    sceneJobs.reserve(o.scenes.size());
    for (const std::string& path : o.scenes) {
        RenderOptions ro;
        ro.scene = path;
        CLI::App none;
        addRenderFlags(none, ro);
        auto effective = effectiveOptions(none, ro);
        if (!effective)
            return error(kExitUsage, effective.error());
        auto job = prepareJob(*effective);
        if (!job)
            return error(kExitUsage, job.error());
        sceneJobs.push_back(std::move(*job));
    }
    for (std::size_t i = 0; i < sceneJobs.size(); ++i) {
        const RenderJob& j = sceneJobs[i];
        jobs.push_back({std::filesystem::path(o.scenes[i]).filename().string(), &j.volume, &j.tf, j.settings, j.scheme});
    }

    std::error_code ec;
    std::filesystem::create_directories(o.out, ec);
    if (ec)
        return error(kExitUsage, "cannot create output directory '" + o.out + "': " + ec.message());
    BackendOptions bo;
    bo.backend = o.backend == "cpu" ? "cpu" : "vulkan";
    bo.device = o.device;
    bo.validate = o.validate;
    auto opened = bo.openIfVulkan();
    if (!opened)
        return error(kExitFailure, opened.error());
    std::unique_ptr<VulkanSession> session = std::move(*opened);

    std::vector<Row> rows;
    for (const Job& job : jobs) {
        const Volume& vol = *job.vol;
        const Scheme scheme = job.scheme;
        const bool shaded = job.settings.shading.enabled && job.settings.mode != RenderMode::MIP;
        RenderSettings rs = job.settings;
        rs.skipEmpty = false;
        auto off = prepareFrame(vol, *job.tf, rs, scheme);
        if (!off)
            return error(kExitUsage, off.error());
        // The macrocells for the scheme and the view's stack axis, what prepareFrame builds.
        const MacrocellGrid cells = buildMacrocells(vol, scheme, off->shear.axis);
        rs.skipEmpty = true;
        auto on = prepareFrame(vol, *job.tf, rs, scheme, &cells);
        rs.skipEmpty = false;
        rs.shading.enabled = false; // the count does not depend on shading
        auto counting = prepareFrame(vol, *job.tf, rs, scheme);
        if (!on || !counting)
            return error(kExitUsage, !on ? on.error() : counting.error());
        const TransparencyCount empty = rs.mode == RenderMode::DVR ? countTransparentSamples(vol, *counting)
                                                                    : TransparencyCount{};
        // What a transfer-function change rebuilds: the occupancy, the distance map and the box
        // of the occupied cells (prepareFrame), timed alone.
        std::vector<double> rebuild;
        for (int i = 0; i < std::max(o.repeat, 5); ++i) {
            const auto r0 = std::chrono::steady_clock::now();
            std::vector<float> occ = macrocellOccupancy(cells, *on, scheme);
            const MacrocellBounds box = macrocellBounds(occ, cells);
            const std::vector<float> table = macrocellDistances(occ, cells.cells);
            rebuild.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - r0).count());
            static_cast<void>(box);
            if (table.size() != cells.count())
                return error(kExitFailure, "the skipping table could not be rebuilt");
        }
        for (int backend = 0; backend < 2; ++backend) {
            const bool gpu = backend == 0;
            if ((gpu && !session) || (!gpu && o.backend == "vulkan"))
                continue;
            Row row;
            row.volume = job.name;
            row.grid = std::string(gridName(vol.lattice.grid));
            row.interp = std::string(interpName(scheme));
            row.backend = gpu ? "vulkan" : "cpu";
            row.shaded = shaded;
            row.empty = empty;
            row.rebuildMs = summarize(rebuild).median;
            std::fprintf(stderr, "bccray bench --skipping: %s %s %s %s (%s)\n", row.volume.c_str(), row.grid.c_str(),
                         row.interp.c_str(), shaded ? "shaded" : "unshaded", row.backend.c_str());
            std::vector<double> offMs, onMs, ratios;
            RenderOutput imgOff, imgOn;
            // Pairs back to back, the order alternating, so that drift of the machine hits both.
            for (int i = 0; i < o.repeat; ++i)
                for (int k = 0; k < 2; ++k) {
                    const bool skip = (k == 0) == (i % 2 == 0);
                    const Frame& f = skip ? *on : *off;
                    double ms = 0.0;
                    RenderOutput out;
                    if (gpu) {
                        // renderVulkan warms the pipeline up before the timed dispatch.
                        auto r = renderVulkan(*session, vol, f, 1);
                        if (!r)
                            return error(kExitFailure, r.error());
                        ms = r->renderMs.front();
                        out = std::move(r->output);
                    } else {
                        const auto t1 = std::chrono::steady_clock::now();
                        out = renderCpu(vol, f, o.threads);
                        ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
                    }
                    (skip ? onMs : offMs).push_back(ms);
                    (skip ? imgOn : imgOff) = std::move(out);
                }
            for (int i = 0; i < o.repeat; ++i)
                ratios.push_back(offMs[std::size_t(i)] / onMs[std::size_t(i)]);
            row.offMs = summarize(offMs).median;
            row.onMs = summarize(onMs).median;
            row.pairedRatio = summarize(ratios).median;
            compare(imgOn, imgOff, row);
            row.samplesOff = imgOff.totalSamples();
            row.samplesOn = imgOn.totalSamples();
            row.leapt = imgOn.totalLeapt();
            row.rays = imgOn.pixels.size();
            row.cells = cells.count();
            row.skippable = std::size_t(std::count_if(on->cells.begin(), on->cells.end(), [](float v) { return v < 0.0f; }));
            rows.push_back(row);
        }
    }

    nlohmann::json j;
    j["device"] = session ? session->context->deviceName() : "cpu";
    j["size"] = o.size;
    j["repeats"] = o.repeat;
    j["rows"] = nlohmann::json::array();
    for (const Row& r : rows)
        j["rows"].push_back({{"volume", r.volume},         {"grid", r.grid},
                             {"interp", r.interp},         {"backend", r.backend},
                             {"no_skip_ms", r.offMs},      {"skip_ms", r.onMs},
                             {"speedup", r.offMs / r.onMs}, {"paired_speedup", r.pairedRatio},
                             {"max_float_diff", r.maxDiff}, {"max_8bit_diff", r.maxDiff8},
                             {"samples_no_skip", r.samplesOff}, {"samples_skip", r.samplesOn},
                             {"macrocells", r.cells},      {"macrocells_skippable", r.skippable},
                             {"macrocells_leapt", r.leapt}, {"rays", r.rays},
                             {"shading", r.shaded ? "phong" : "none"},
                             {"samples_classified", r.empty.classified},
                             {"rebuild_ms", r.rebuildMs},
                             {"samples_transparent", r.empty.transparent}});
    const std::string table = tableOf(rows);
    const std::string md = "# Empty-space skipping\n\nDevice: " + j["device"].get<std::string>() + ", " + o.size +
                           ", default scheme of each grid, step 0.5; median of " + std::to_string(o.repeat) +
                           " renders each, with and without skipping, back to back. *Samples in empty space*: the share of the "
                           "samples taken without skipping whose classification is fully transparent (what skipping "
                           "to the sample could leave out); *samples left out*: what the macrocells left out.\n\n" +
                           table;
    if (auto w = saveText(o.out + "/skipping.json", j.dump(2) + "\n"); !w)
        return error(kExitFailure, w.error());
    if (auto w = saveText(o.out + "/skipping.md", md); !w)
        return error(kExitFailure, w.error());
    std::printf("%s", table.c_str());
    if (int v = validationStatus(session.get(), "results are suspect"); v != kExitOk)
        return v;
    std::fprintf(stderr, "bccray bench --skipping: %zu rows in %s (%.0f s)\n", rows.size(), o.out.c_str(),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    return kExitOk;
}

} // namespace bccray::cli
