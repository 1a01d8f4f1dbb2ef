#include "render_command.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "args.hpp"
#include "common_options.hpp"
#include "distributed_render.hpp"
#include "scene.hpp"
#include "cpu_raycaster.hpp"
#include "image.hpp"
#include "vulkan_backend.hpp"

namespace bccray::cli {

namespace {

int runRender(const RenderOptions& cli, const CLI::App& cmd)
{
    const auto t0 = std::chrono::steady_clock::now();

    // Everything the user gave is checked before any work is done.
    auto eff = effectiveOptions(cmd, cli);
    if (!eff)
        return error(kExitUsage, eff.error());
    const RenderOptions& o = *eff;
    if (auto c = o.backend.check(); !c)
        return error(kExitUsage, c.error());
    auto job = prepareJob(o);
    if (!job)
        return error(kExitUsage, job.error());
    const Volume* vol = &job->volume;
    const Scheme scheme = job->scheme;
    const Grid grid = vol->lattice.grid;
    const RenderSettings& rs = job->settings;
    const TransferFunction& tf = job->tf;
    auto frame = prepareFrame(*vol, tf, rs, scheme);
    if (!frame)
        return error(kExitUsage, frame.error());

    auto file = AtomicFile::open(o.output);
    if (!file)
        return error(kExitUsage, file.error());
    std::optional<AtomicFile> sceneFile;
    std::string sceneText;
    if (!o.saveScene.empty()) {
        std::error_code ec;
        if (std::filesystem::weakly_canonical(o.saveScene, ec) == std::filesystem::weakly_canonical(o.output, ec))
            return error(kExitUsage, "--save-scene and -o name the same file");
        auto sj = sceneJson(o, tf);
        if (!sj)
            return error(kExitUsage, sj.error());
        // JSON holds UTF-8 text only, and a Linux path may be any bytes: such a scene is refused
        // here, before the render, rather than failing once the image is written.
        try {
            sceneText = sj->dump(2) + "\n";
        } catch (const nlohmann::json::type_error&) {
            return error(kExitUsage, "--save-scene: a path in the scene is not valid UTF-8, which a JSON scene file cannot hold");
        }
        auto sf = AtomicFile::open(o.saveScene);
        if (!sf)
            return error(kExitUsage, sf.error());
        sceneFile.emplace(std::move(*sf));
    }
    // Notes after every check, so that a refused render prints its one error line only.
    if (planeLocked(scheme) && cmd.count("--step"))
        std::fprintf(stderr, "bccray: note: --step is ignored by plane-locked scheme '%s'\n",
                     std::string(interpName(scheme)).c_str());
    if (!job->note.empty())
        std::fprintf(stderr, "bccray: note: %s\n", job->note.c_str());

    RenderOutput out;
    std::string deviceName;
    double uploadMs = 0.0, pipelineMs = 0.0;
    std::vector<double> renderMs;
    bool timestamped = false;
    bool packed = false, filtered = false;
    std::unique_ptr<VulkanSession> session;
    if (o.backend.vulkan()) {
        auto s = o.backend.open();
        if (!s)
            return error(kExitFailure, s.error());
        session = std::move(*s);
        deviceName = session->context->deviceName();
        auto r = renderVulkan(*session, *vol, *frame, o.repeat);
        if (!r)
            return error(kExitFailure, r.error());
        out = std::move(r->output);
        uploadMs = r->uploadMs;
        pipelineMs = r->pipelineMs;
        renderMs = r->renderMs;
        timestamped = r->timestamped;
        packed = r->packed;
        filtered = r->filtered;
        if (session->hardwareFiltering && !filtered)
            std::fprintf(stderr, "bccray: note: --fetch hardware: %s renders exactly (hardware filtering covers CC "
                                 "trilinear and BCC sheared, without pre-classification)\n",
                         (std::string(gridName(grid)) + " " + std::string(interpName(scheme))).c_str());
    } else {
        deviceName = "cpu";
        for (int i = 0; i < o.repeat; ++i) {
            const auto t1 = std::chrono::steady_clock::now();
            out = renderCpu(*vol, *frame, o.backend.threads);
            renderMs.push_back(msSince(t1));
        }
    }

    if (auto w = writePng(*file, out.width, out.height, toRgba8(out.pixels)); !w)
        return error(kExitFailure, w.error());
    if (int v = validationStatus(session.get(), "no image written"); v != kExitOk)
        return v;
    // The image first: a scene file is written only beside its image.
    if (auto c = file->commit(); !c)
        return error(kExitFailure, c.error());
    if (sceneFile) {
        if (std::fwrite(sceneText.data(), 1, sceneText.size(), sceneFile->handle()) != sceneText.size())
            return error(kExitFailure, "writing " + o.saveScene + " failed");
        if (auto c = sceneFile->commit(); !c)
            return error(kExitFailure, c.error());
    }

    if (o.stats) {
        nlohmann::json j;
        j["backend"] = o.backend.backend;
        j["device"] = deviceName;
        j["grid"] = gridName(grid);
        j["interp"] = interpName(scheme);
        if (o.volume.file.empty())
            j["res"] = o.volume.res;
        else
            j["volume"] = o.volume.file;
        j["voxel_type"] = voxelTypeName(vol->type());
        j["upload_bytes"] = vol->byteSize();
        j["mode"] = modeName(rs.mode);
        j["shading"] = rs.shading.enabled && rs.mode != RenderMode::MIP;
        j["gradients"] = gradientsName(rs.shading.gradients);
        j["fetch"] = filtered ? "hardware" : packed ? "packed" : "texel";
        j["classification"] = rs.preclassify ? "pre" : "post";
        j["dims"] = {vol->lattice.dims.x, vol->lattice.dims.y, vol->lattice.dims.z};
        j["lattice_samples"] = vol->lattice.sampleCount();
        j["width"] = out.width;
        j["height"] = out.height;
        j["step"] = frame->stepCC;
        std::uint64_t rays = 0;
        for (auto n : out.samples)
            rays += n > 0 ? 1 : 0;
        j["rays"] = out.pixels.size();
        j["rays_in_volume"] = rays; // rays that took a sample
        j["samples"] = out.totalSamples();
        j["skipping"] = frame->skipping();
        const glm::ivec3 cells = frame->macrocells();
        j["macrocells"] = std::uint64_t(cells.x) * std::uint64_t(cells.y) * std::uint64_t(cells.z);
        j["macrocells_skippable"] =
            rs.mode == RenderMode::MIP ? 0
                                       : std::count_if(frame->cells.begin(), frame->cells.end(),
                                                       [](float v) { return v < 0.0f; });
        j["macrocells_leapt"] = out.totalLeapt();
        j["pipeline_ms"] = pipelineMs;
        j["upload_ms"] = uploadMs;
        const Timing t = summarize(renderMs);
        j["render_ms"] = t.median;
        j["render_ms_min"] = t.min;
        j["render_ms_max"] = t.max;
        j["repeats"] = renderMs.size();
        j["render_timer"] = timestamped ? "gpu-timestamps" : "wall";
        j["total_ms"] = msSince(t0);
        // Paths may be any bytes; invalid UTF-8 in them is replaced rather than thrown on.
        std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
    }
    return kExitOk;
}

} // namespace

void addRenderCommand(CLI::App& app, int* exitCode)
{
    auto o = std::make_shared<RenderOptions>();
    auto dist = std::make_shared<DistributedOptions>();
    CLI::App* cmd = app.add_subcommand("render", "Raycast a volume into a PNG image");
    addRenderFlags(*cmd, *o);
    cmd->add_flag("--distributed", dist->on,
                  "Render over MPI (mpirun -np N bccray render --distributed ...): each rank reads and renders one "
                  "block of the volume, the ranks composite, rank 0 writes the image (docs/distributed.md)");
    cmd->add_option("--composite", dist->composite,
                    "--distributed: direct-send (each rank composites a band of the image) or gather (rank 0 "
                    "composites everything)")
        ->check(CLI::IsMember({"direct-send", "gather"}))
        ->capture_default_str();
    cmd->add_option("--blocks", dist->blocks,
                    "--distributed: split the volume into this many blocks, at least one per rank, each rank "
                    "rendering a run of neighbouring ones (default: one per rank)")
        ->check(CLI::Range(1, 4096));
    cmd->callback([o, dist, cmd, exitCode] {
        if (dist->on) {
#ifdef BCCRAY_HAVE_MPI
            *exitCode = runDistributedRender(*o, *cmd, *dist);
#else
            *exitCode = error(kExitUsage, "--distributed: this bccray was built without MPI (BCCRAY_MPI=OFF)");
#endif
            return;
        }
        if (cmd->count("--composite") || cmd->count("--blocks")) {
            *exitCode = error(kExitUsage, std::string(cmd->count("--composite") ? "--composite" : "--blocks") +
                                              " applies to --distributed renders only");
            return;
        }
        *exitCode = runRender(*o, *cmd);
    });
}

} // namespace bccray::cli
