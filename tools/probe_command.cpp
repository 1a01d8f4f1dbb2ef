#include "probe_command.hpp"

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "args.hpp"
#include "common_options.hpp"
#include "cpu_raycaster.hpp"
#include "points.hpp"
#include "prefilter.hpp"

namespace bccray::cli {

namespace {

struct ProbeOptions
{
    VolumeOptions volume;
    BackendOptions backend;
    std::string points = "-";
    std::string viewDir = "0,0,1";
    ShearOptions shear;
};

Result<std::vector<glm::vec3>> readPointsFile(const std::string& path)
{
    if (path == "-")
        return readPoints(stdin, "stdin");
    if (std::error_code ec; std::filesystem::is_directory(path, ec))
        return fail(path + ": is a directory, not a points file");
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f)
        return fail("cannot open points file '" + path + "': " + std::strerror(errno));
    auto pts = readPoints(f, path);
    std::fclose(f);
    return pts;
}

int runProbe(const ProbeOptions& o)
{
    if (auto c = o.volume.check(); !c)
        return error(kExitUsage, c.error());
    if (auto c = o.backend.check(); !c)
        return error(kExitUsage, c.error());
    auto vol = o.volume.load();
    if (!vol)
        return error(kExitUsage, vol.error());
    auto scheme = o.volume.scheme(vol->lattice.grid);
    if (!scheme)
        return error(kExitUsage, scheme.error());
    if (schemeNeedsPrefilter(*scheme)) {
        auto coef = prefilterFor(*vol, *scheme);
        if (!coef)
            return error(kExitUsage, coef.error());
        vol = std::move(*coef);
    }
    if (planeLocked(*scheme))
        return error(kExitUsage, "interp '" + std::string(interpName(*scheme)) +
                                     "' is plane-locked (it samples only on planes along a ray) and cannot be probed");
    auto dir = parseVec3("--view-dir", o.viewDir);
    if (!dir)
        return error(kExitUsage, dir.error());
    if (glm::length(*dir) == 0.0)
        return error(kExitUsage, "--view-dir must not be zero");
    RenderSettings rs;
    o.shear.apply(rs);
    auto pts = readPointsFile(o.points);
    if (!pts)
        return error(kExitUsage, pts.error());
    const ProbeFrame at = probeFrame(*vol, shearFrameWithOverrides(*dir, rs));

    auto opened = o.backend.openIfVulkan();
    if (!opened)
        return error(kExitFailure, opened.error());
    std::unique_ptr<VulkanSession> session = std::move(*opened);
    if (session && session->hardwareFiltering && !schemeHasHardwareFiltering(*scheme))
        std::fprintf(stderr, "bccray: note: --fetch hardware: %s %s is evaluated exactly (hardware filtering covers "
                             "CC trilinear and BCC sheared)\n",
                     std::string(gridName(schemeGrid(*scheme))).c_str(), std::string(interpName(*scheme)).c_str());
    auto probed = probeValues(session.get(), *vol, at, *scheme, *pts, o.backend.threads);
    if (!probed)
        return error(kExitFailure, probed.error());
    const std::vector<float>& values = *probed;
    if (int v = validationStatus(session.get(), "no values written"); v != kExitOk)
        return v;
    std::string out;
    out.reserve(values.size() * 16);
    char buf[64];
    for (float v : values) {
        const int n = std::snprintf(buf, sizeof buf, "%.9g\n", double(v));
        out.append(buf, std::size_t(n));
    }
    if (std::fwrite(out.data(), 1, out.size(), stdout) != out.size() || std::fflush(stdout) != 0)
        return error(kExitFailure, "writing to stdout failed");
    return kExitOk;
}

} // namespace

void addProbeCommand(CLI::App& app, int* exitCode)
{
    auto o = std::make_shared<ProbeOptions>();
    CLI::App* cmd = app.add_subcommand(
        "probe", "Evaluate a reconstruction at world positions: lines 'x y z' in, one value (9 digits) per line out");
    o->volume.add(*cmd);
    o->backend.add(*cmd);
    cmd->add_option("--points", o->points, "File of points, one 'x y z' per line; - for stdin")->capture_default_str();
    cmd->add_option("--view-dir", o->viewDir, "Ray direction x,y,z that view-dependent schemes (sheared) assume")
        ->capture_default_str();
    o->shear.add(*cmd);
    cmd->callback([o, exitCode] { *exitCode = runProbe(*o); });
}

} // namespace bccray::cli
