#include "render_command.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "args.hpp"
#include "common_options.hpp"
#include "cpu_raycaster.hpp"
#include "image.hpp"
#include "vulkan_backend.hpp"

namespace bccray::cli {

namespace {

struct RenderOptions
{
    VolumeOptions volume;
    BackendOptions backend;
    std::string size = "512x512";
    double step = 0.5;
    OrbitView orbit;
    std::string eye, center, up;
    std::string tf;
    double ert = 0.99;
    std::string background = "0,0,0";
    std::string output = "bccray.png";
    bool stats = false;
    int repeat = 1;
    ShearOptions shear;
    double adaptive = 0.0;
    int adaptiveDepth = 3;
};

double msSince(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

int runRender(const RenderOptions& o, const CLI::App& cmd)
{
    const auto t0 = std::chrono::steady_clock::now();

    // Everything the user typed is checked before any work is done.
    const Grid grid = o.volume.gridValue();
    auto schemeResult = o.volume.scheme();
    if (!schemeResult)
        return error(kExitUsage, schemeResult.error());
    if (auto c = o.backend.check(); !c)
        return error(kExitUsage, c.error());
    const Scheme scheme = *schemeResult;
    auto size = parseSize("--size", o.size);
    if (!size)
        return error(kExitUsage, size.error());
    auto bg = parseVec3("--background", o.background);
    if (!bg)
        return error(kExitUsage, bg.error());
    TransferFunction tf = TransferFunction::defaultPreset();
    if (!o.tf.empty()) {
        auto loaded = TransferFunction::load(o.tf);
        if (!loaded)
            return error(kExitUsage, loaded.error());
        tf = *loaded;
    }
    auto vol = o.volume.load();
    if (!vol)
        return error(kExitUsage, vol.error());

    RenderSettings rs;
    rs.width = size->x;
    rs.height = size->y;
    rs.step = o.step;
    rs.ert = o.ert;
    rs.background = *bg;
    rs.adaptiveThreshold = o.adaptive;
    rs.adaptiveDepth = o.adaptiveDepth;
    o.shear.apply(rs);
    if (planeLocked(scheme) && cmd.count("--step"))
        std::fprintf(stderr, "bccray: note: --step is ignored by plane-locked scheme '%s'\n",
                     std::string(interpName(scheme)).c_str());
    const bool lookAt = cmd.count("--eye") > 0;
    if (lookAt) {
        auto eye = parseVec3("--eye", o.eye);
        if (!eye)
            return error(kExitUsage, eye.error());
        rs.camera.eye = *eye;
        rs.camera.center = vol->boxCenter();
        rs.camera.up = glm::dvec3(0.0, 0.0, 1.0);
        if (cmd.count("--center")) {
            auto c = parseVec3("--center", o.center);
            if (!c)
                return error(kExitUsage, c.error());
            rs.camera.center = *c;
        }
        if (cmd.count("--up")) {
            auto u = parseVec3("--up", o.up);
            if (!u)
                return error(kExitUsage, u.error());
            rs.camera.up = *u;
        }
        rs.camera.fovDeg = o.orbit.fovDeg;
    } else {
        if (!(o.orbit.distance > 0.0))
            return error(kExitUsage, "--distance must be positive");
        rs.camera = orbitCamera(*vol, o.orbit);
    }
    auto frame = prepareFrame(*vol, tf, rs, scheme);
    if (!frame)
        return error(kExitUsage, frame.error());

    auto file = AtomicFile::open(o.output);
    if (!file)
        return error(kExitUsage, file.error());

    RenderOutput out;
    std::string deviceName;
    double uploadMs = 0.0, pipelineMs = 0.0;
    std::vector<double> renderMs;
    bool timestamped = false;
    std::unique_ptr<VulkanSession> session;
    if (o.backend.vulkan()) {
        auto s = o.backend.open();
        if (!s)
            return error(kExitFailure, s.error());
        session = std::move(*s);
        deviceName = session->context->deviceName();
        auto r = renderVulkan(*session, *vol, *frame, scheme, o.repeat);
        if (!r)
            return error(kExitFailure, r.error());
        out = std::move(r->output);
        uploadMs = r->uploadMs;
        pipelineMs = r->pipelineMs;
        renderMs = r->renderMs;
        timestamped = r->timestamped;
    } else {
        deviceName = "cpu";
        for (int i = 0; i < o.repeat; ++i) {
            const auto t1 = std::chrono::steady_clock::now();
            out = renderCpu(*vol, *frame, scheme, o.backend.threads);
            renderMs.push_back(msSince(t1));
        }
    }

    if (auto w = writePng(*file, out.width, out.height, toRgba8(out.pixels)); !w)
        return error(kExitFailure, w.error());
    if (int v = validationStatus(session.get(), "no image written"); v != kExitOk)
        return v;
    if (auto c = file->commit(); !c)
        return error(kExitFailure, c.error());

    if (o.stats) {
        nlohmann::json j;
        j["backend"] = o.backend.backend;
        j["device"] = deviceName;
        j["grid"] = gridName(grid);
        j["interp"] = interpName(scheme);
        j["res"] = o.volume.res;
        j["dims"] = {vol->lattice.dims.x, vol->lattice.dims.y, vol->lattice.dims.z};
        j["lattice_samples"] = vol->lattice.sampleCount();
        j["width"] = out.width;
        j["height"] = out.height;
        j["step"] = frame->stepCC;
        j["samples"] = out.totalSamples();
        j["pipeline_ms"] = pipelineMs;
        j["upload_ms"] = uploadMs;
        const Timing t = summarize(renderMs);
        j["render_ms"] = t.median;
        j["render_ms_min"] = t.min;
        j["render_ms_max"] = t.max;
        j["repeats"] = renderMs.size();
        j["render_timer"] = timestamped ? "gpu-timestamps" : "wall";
        j["total_ms"] = msSince(t0);
        std::printf("%s\n", j.dump().c_str());
    }
    return kExitOk;
}

} // namespace

void addRenderCommand(CLI::App& app, int* exitCode)
{
    auto o = std::make_shared<RenderOptions>();
    CLI::App* cmd = app.add_subcommand("render", "Raycast a volume into a PNG image");
    o->volume.add(*cmd);
    o->backend.add(*cmd);
    cmd->add_option("--size", o->size, "Image size WIDTHxHEIGHT")->capture_default_str();
    cmd->add_option("--step", o->step, "Sampling step in equivalent CC voxels")->capture_default_str();
    auto* az = cmd->add_option("--azimuth", o->orbit.azimuthDeg, "Orbit azimuth in degrees (from +x towards +y)")
                   ->capture_default_str();
    auto* el = cmd->add_option("--elevation", o->orbit.elevationDeg, "Orbit elevation in degrees (towards +z)")
                   ->capture_default_str();
    auto* di = cmd->add_option("--distance", o->orbit.distance, "Orbit distance in bounding radii")
                   ->capture_default_str();
    cmd->add_option("--fov", o->orbit.fovDeg, "Vertical field of view in degrees")->capture_default_str();
    auto* eye = cmd->add_option("--eye", o->eye, "Explicit camera position x,y,z (instead of the orbit)");
    cmd->add_option("--center", o->center, "Point looked at x,y,z (with --eye; default: volume centre)")->needs(eye);
    cmd->add_option("--up", o->up, "Up vector x,y,z (with --eye; default 0,0,1)")->needs(eye);
    eye->excludes(az)->excludes(el)->excludes(di);
    cmd->add_option("--tf", o->tf, "Transfer function JSON [[value,r,g,b,a],...] (default: ML preset)");
    cmd->add_option("--ert", o->ert, "Early ray termination opacity (1 disables)")->capture_default_str();
    cmd->add_option("--background", o->background, "Background colour r,g,b in [0,1]")->capture_default_str();
    cmd->add_option("-o,--output", o->output, "Output PNG")->capture_default_str();
    o->shear.add(*cmd);
    cmd->add_option("--adaptive", o->adaptive,
                    "Adaptive depth sampling: bisect where consecutive samples differ by more than this (0: off)")
        ->capture_default_str();
    cmd->add_option("--adaptive-depth", o->adaptiveDepth, "Most bisections per sample interval")->capture_default_str();
    cmd->add_flag("--stats", o->stats, "Print one JSON line of statistics on stdout");
    cmd->add_option("--repeat", o->repeat, "Timed renders after the warm-up; --stats reports their median, min, max")
        ->check(CLI::Range(1, 1000))
        ->capture_default_str();
    cmd->callback([o, cmd, exitCode] { *exitCode = runRender(*o, *cmd); });
}

} // namespace bccray::cli
