#include "resample_command.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "common_options.hpp"
#include "image.hpp"
#include "io/volume_io.hpp"
#include "resample.hpp"

namespace bccray::cli {

namespace {

struct ResampleOptions
{
    VolumeOptions volume; // the input: --volume is also the positional IN
    std::string input;
    std::string output;
    std::string grid = "bcc";
    std::string type; // "": the input's voxel type
    bool raw = false; // raw NRRD encoding instead of gzip
    bool stats = false;
};

int runResample(const ResampleOptions& cli)
{
    const auto t0 = std::chrono::steady_clock::now();
    ResampleOptions o = cli;
    if (!o.input.empty()) {
        if (!o.volume.file.empty() && o.volume.file != o.input)
            return error(kExitUsage, "give the input once: IN or --volume");
        o.volume.file = o.input;
    }
    o.volume.grid.clear(); // read the input on its own lattice; resampling is this command's job
    if (o.grid != "bcc")
        return error(kExitUsage, "--grid must be bcc: bccray resamples CC volumes to BCC");
    if (o.output.empty())
        return error(kExitUsage, "-o OUT.nrrd is required");
    // What writeNrrd would refuse, refused before the work.
    std::string ext = o.output.substr(o.output.size() - std::min<std::size_t>(o.output.size(), 5));
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (ext != ".nrrd")
        return error(kExitUsage, o.output + ": the output is a NRRD file and needs the extension .nrrd");
    if (auto probe = AtomicFile::open(o.output); !probe) // writable? (its temporary goes again)
        return error(kExitUsage, probe.error());
    std::optional<VoxelType> type;
    if (!o.type.empty()) {
        type = voxelTypeFromName(o.type);
        if (!type)
            return error(kExitUsage, "--type must be uint8, uint16, int16 or float32, got '" + o.type + "'");
    }
    auto filter = resampleFilterFromName(o.volume.filter);
    if (!filter)
        return error(kExitUsage, "unknown filter '" + o.volume.filter + "'; use linear, catmull-rom or bspline3");
    if (auto c = o.volume.check(); !c)
        return error(kExitUsage, c.error());
    const bool synthetic = o.volume.file.empty();
    // The synthetic input is the CC Marschner-Lobb (--synth ml --res N).
    Result<Volume> in = synthetic ? synthMarschnerLobb(Grid::CC, o.volume.res) : o.volume.load();
    if (!in)
        return error(kExitUsage, in.error());
    if (in->lattice.grid != Grid::CC)
        return error(kExitUsage, o.volume.file + " is already a BCC volume");
    const auto t1 = std::chrono::steady_clock::now();
    auto out = resampleToBcc(*in, *filter, type);
    if (!out)
        return error(kExitUsage, out.error());
    const double resampleMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
    if (auto w = writeNrrd(*out, o.output, !o.raw); !w)
        return error(kExitFailure, w.error());

    if (o.stats) {
        nlohmann::json j;
        j["input"] = synthetic ? "ml" : o.volume.file;
        j["output"] = o.output;
        j["filter"] = resampleFilterName(*filter);
        j["voxel_type"] = voxelTypeName(out->type());
        j["dims_in"] = {in->lattice.dims.x, in->lattice.dims.y, in->lattice.dims.z};
        j["dims_out"] = {out->lattice.dims.x, out->lattice.dims.y, out->lattice.dims.z};
        j["samples_in"] = in->sampleCount();
        j["samples_out"] = out->sampleCount();
        j["sample_ratio"] = double(out->sampleCount()) / double(in->sampleCount());
        j["bytes_out"] = out->byteSize();
        j["resample_ms"] = resampleMs;
        if (synthetic) {
            // Against Marschner-Lobb sampled directly at the BCC points inside its domain.
            double sum = 0.0, mx = 0.0;
            std::size_t n = 0;
            for (std::size_t i = 0; i < out->sampleCount(); ++i) {
                const glm::dvec3 p = out->lattice.position(out->lattice.indexOf(i));
                if (glm::any(glm::greaterThan(glm::abs(p), glm::dvec3(1.0 + 1e-9))))
                    continue;
                const double e = out->value(i) - marschnerLobb(p);
                sum += e * e;
                mx = std::max(mx, std::abs(e));
                ++n;
            }
            j["ml_points"] = n;
            j["ml_rms"] = n ? std::sqrt(sum / double(n)) : 0.0;
            j["ml_max"] = mx;
        }
        j["total_ms"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        // Paths may be any bytes; invalid UTF-8 in them is replaced rather than thrown on.
        std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
    }
    return kExitOk;
}

} // namespace

void addResampleCommand(CLI::App& app, int* exitCode)
{
    auto o = std::make_shared<ResampleOptions>();
    CLI::App* cmd = app.add_subcommand(
        "resample", "Resample a CC volume to BCC (the same extent at 70.7% of the samples) and write it as NRRD");
    cmd->add_option("IN", o->input, "Input volume (.nrrd/.nhdr, .nii/.nii.gz, or raw with --raw-dims)");
    cmd->add_option("--volume", o->volume.file, "Input volume (instead of IN)");
    o->volume.addRawFlags(*cmd);
    cmd->add_option("--synth", o->volume.synth, "Synthetic input without IN: ml (Marschner-Lobb on CC)")
        ->check(CLI::IsMember({"ml"}))
        ->capture_default_str();
    cmd->add_option("--res", o->volume.res, "Synthetic resolution N")->capture_default_str();
    cmd->add_option("-o,--output", o->output, "Output .nrrd")->required();
    cmd->add_option("--grid", o->grid, "Target lattice (bcc)")->check(CLI::IsMember({"bcc"}))->capture_default_str();
    cmd->add_option("--filter", o->volume.filter,
                    "Resampling filter: bspline3 (cubic B-spline interpolation, prefiltered), catmull-rom, linear")
        ->capture_default_str();
    cmd->add_option("--type", o->type, "Output voxel type (default: the input's; integers are rounded and clamped)")
        ->check(CLI::IsMember({"uint8", "uint16", "int16", "float32"}));
    cmd->add_flag("--raw-encoding", o->raw, "Write raw instead of gzip-compressed data");
    cmd->add_flag("--stats", o->stats,
                  "Print one JSON line of statistics (with --synth ml: the error against ML sampled on the BCC)");
    cmd->callback([o, exitCode] { *exitCode = runResample(*o); });
}

} // namespace bccray::cli
