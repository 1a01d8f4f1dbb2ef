#include "accuracy_command.hpp"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <optional>
#include <memory>
#include <string>
#include <vector>

#include "accuracy.hpp"
#include "args.hpp"
#include "common_options.hpp"
#include "cpu_raycaster.hpp"
#include "prefilter.hpp"

namespace bccray::cli {

namespace {

struct AccuracyOptions
{
    BackendOptions backend;
    std::vector<int> res{40, 64};
    std::size_t points = 1000000;
    std::uint64_t seed = 1;
    // The paper's view, at cos(theta) = 0.9366 to z (docs/reference.md#the-papers-view), picks the sheared frame.
    std::string viewDir = "0.3028,0.1748,0.9366";
};

int runAccuracy(const AccuracyOptions& o)
{
    auto dir = parseVec3("--view-dir", o.viewDir);
    if (!dir)
        return error(kExitUsage, dir.error());
    if (glm::length(*dir) == 0.0)
        return error(kExitUsage, "--view-dir must not be zero");
    if (o.points == 0 || o.points > 100000000)
        return error(kExitUsage, "--points must lie in 1..100000000");
    for (int N : o.res)
        for (Grid g : {Grid::CC, Grid::BCC})
            if (auto lat = syntheticLattice(g, N, g == Grid::BCC ? bccSameSamplesScale() : 1.0); !lat)
                return error(kExitUsage, "--res: " + lat.error());
    auto opened = o.backend.openIfVulkan();
    if (!opened)
        return error(kExitFailure, opened.error());
    std::unique_ptr<VulkanSession> session = std::move(*opened);
    const auto pts = randomDomainPoints(o.points, o.seed);
    const ShearFrame shear = shearFrameFor(*dir);
    std::printf("| grid | lattice | N | samples in [-1,1]^3 | interp | RMS error | max error |\n");
    std::printf("|---|---|---|---|---|---|---|\n");
    struct Variant
    {
        Grid grid;
        double scale;
        const char* label;
    } variants[] = {{Grid::CC, 1.0, "CC N^3"},
                    {Grid::BCC, 1.0, "BCC equivalent (a = sqrt2 T)"},
                    {Grid::BCC, bccSameSamplesScale(), "BCC same samples (a = 2^(1/3) T)"}};
    for (int N : o.res) {
        for (const Variant& v : variants) {
            auto vol = synthMarschnerLobb(v.grid, N, v.scale);
            if (!vol)
                return error(kExitUsage, "--res: " + vol.error());
            const ProbeFrame at = probeFrame(*vol, shear);
            for (Scheme s : allSchemes()) {
                if (schemeGrid(s) != v.grid || planeLocked(s))
                    continue;
                std::optional<Volume> coef; // the B-spline coefficients, for the scheme that needs them
                if (schemeNeedsPrefilter(s)) {
                    auto c = prefilterFor(*vol, s);
                    if (!c)
                        return error(kExitUsage, c.error());
                    coef = std::move(*c);
                }
                auto values = probeValues(session.get(), coef ? *coef : *vol, at, s, pts, o.backend.threads);
                if (!values)
                    return error(kExitFailure, values.error());
                const ReconstructionError e = reconstructionError(pts, *values);
                std::printf("| %s | %s | %d | %zu | %s | %.5f | %.5f |\n", std::string(gridName(v.grid)).c_str(), v.label,
                            N, vol->samplesInBox(), std::string(interpName(s)).c_str(), e.rms, e.max);
                std::fflush(stdout);
            }
        }
    }
    return validationStatus(session.get(), "results are suspect");
}

} // namespace

void addAccuracyCommand(CLI::App& app, int* exitCode)
{
    auto o = std::make_shared<AccuracyOptions>();
    CLI::App* cmd = app.add_subcommand(
        "accuracy", "Reconstruction error of every probe-able scheme on Marschner-Lobb, as a Markdown table");
    o->backend.add(*cmd);
    cmd->add_option("--res", o->res, "Resolutions N (CC spacing 2/N)")->delimiter(',')->capture_default_str();
    cmd->add_option("--points", o->points, "Random points in [-1,1]^3")->capture_default_str();
    cmd->add_option("--seed", o->seed, "Seed of the points")->capture_default_str();
    cmd->add_option("--view-dir", o->viewDir, "View direction that picks the sheared frame")->capture_default_str();
    cmd->callback([o, exitCode] { *exitCode = runAccuracy(*o); });
}

} // namespace bccray::cli
