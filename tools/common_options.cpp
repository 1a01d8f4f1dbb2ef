#include "common_options.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "args.hpp"
#include "cpu_raycaster.hpp"
#include "resample.hpp"

namespace bccray::cli {

int error(int code, const std::string& message)
{
    std::fprintf(stderr, "bccray: error: %s\n", message.c_str());
    return code;
}

void VolumeOptions::add(CLI::App& cmd)
{
    cmd.add_option("--volume", file,
                   "Volume file: .nrrd/.nhdr (CC, or BCC written by bccray), .nii/.nii.gz, or raw data with --raw-dims");
    addRawFlags(cmd);
    cmd.add_option("--synth", synth, "Synthetic volume (without --volume): ml (Marschner-Lobb over [-1,1]^3)")
        ->check(CLI::IsMember({"ml"}))
        ->capture_default_str();
    cmd.add_option("--res", res, "Synthetic resolution N: CC spacing 2/N, BCC cube side sqrt(2)*2/N")
        ->capture_default_str();
    cmd.add_option("--grid", grid,
                   "Lattice: cc or bcc (default: the file's; bcc for --synth). A CC file on bcc is resampled (--filter)")
        ->check(CLI::IsMember({"cc", "bcc"}));
    cmd.add_option("--interp", interp,
                   "Reconstruction (default: trilinear on cc, sheared on bcc). cc: " + schemeNames(Grid::CC) +
                       "; bcc: " + schemeNames(Grid::BCC));
    cmd.add_option("--filter", filter, "CC -> BCC resampling filter: linear, catmull-rom, bspline3")
        ->capture_default_str();
    cmd.add_option("--non-finite", nonFinite,
                   "NaN/Inf samples in a float volume file: reject (an error naming the first) or zero (replace by 0)")
        ->capture_default_str();
}

void VolumeOptions::addRawFlags(CLI::App& cmd)
{
    cmd.add_option("--raw-dims", rawDims, "Raw volume: samples X,Y,Z (with --volume)");
    cmd.add_option("--raw-type", rawType, "Raw volume: voxel type")->check(CLI::IsMember({"uint8", "uint16", "int16", "float32"}));
    cmd.add_option("--raw-endian", rawEndian, "Raw volume: byte order")
        ->check(CLI::IsMember({"little", "big"}))
        ->capture_default_str();
    cmd.add_option("--raw-spacing", rawSpacing, "Raw volume: voxel spacing x,y,z")->capture_default_str();
}



Result<Grid> gridNamed(const std::string& name)
{
    if (name == "cc")
        return Grid::CC;
    if (name == "bcc")
        return Grid::BCC;
    return fail("grid must be cc or bcc, got '" + name + "'");
}

Result<RawLayout> rawLayout(const VolumeOptions& o)
{
    RawLayout raw;
    auto dims = parseVec3("--raw-dims", o.rawDims);
    if (!dims)
        return dims.failure();
    for (int c = 0; c < 3; ++c) {
        if (!((*dims)[c] >= 1.0 && (*dims)[c] <= 1e6 && std::floor((*dims)[c]) == (*dims)[c]))
            return fail("--raw-dims expects three positive integers X,Y,Z, got '" + o.rawDims + "'");
        raw.dims[c] = int((*dims)[c]);
    }
    if (o.rawType.empty())
        return fail("--raw-dims needs --raw-type (uint8, uint16, int16 or float32)");
    auto type = voxelTypeFromName(o.rawType);
    if (!type)
        return fail("--raw-type must be uint8, uint16, int16 or float32, got '" + o.rawType + "'");
    raw.type = *type;
    if (o.rawEndian != "little" && o.rawEndian != "big")
        return fail("--raw-endian must be little or big, got '" + o.rawEndian + "'");
    raw.bigEndian = o.rawEndian == "big";
    auto sp = parseVec3("--raw-spacing", o.rawSpacing);
    if (!sp)
        return sp.failure();
    if (!(sp->x > 0.0 && sp->y > 0.0 && sp->z > 0.0))
        return fail("--raw-spacing must be positive");
    raw.spacing = *sp;
    return raw;
}



Result<void> VolumeOptions::check() const
{
    if (!grid.empty())
        if (auto g = gridNamed(grid); !g)
            return g.failure();
    if (!interp.empty() && !findScheme(Grid::CC, interp) && !findScheme(Grid::BCC, interp))
        return fail("unknown interp '" + interp + "'; cc: " + schemeNames(Grid::CC) + "; bcc: " + schemeNames(Grid::BCC));
    if (!resampleFilterFromName(filter))
        return fail("unknown filter '" + filter + "'; use linear, catmull-rom or bspline3");
    if (file.empty() && !rawDims.empty())
        return fail("--raw-dims needs --volume");
    // The rest of a raw layout is meaningless without its dimensions; ignoring it would read the
    // file some other way than the user said.
    const VolumeOptions defaults;
    if (rawDims.empty() && (!rawType.empty() || rawEndian != defaults.rawEndian || rawSpacing != defaults.rawSpacing))
        return fail("--raw-type, --raw-endian and --raw-spacing describe a raw layout: they need --volume and --raw-dims");
    if (!file.empty() && !rawDims.empty())
        if (auto r = rawLayout(*this); !r)
            return r.failure();
    if (nonFinite != "reject" && nonFinite != "zero")
        return fail("--non-finite must be reject or zero, got '" + nonFinite + "'");
    if (file.empty() && synth != "ml")
        return fail("unknown synthetic volume '" + synth + "' (ml)");
    return {};
}

Result<Scheme> VolumeOptions::scheme(Grid g) const
{
    if (interp.empty())
        return defaultScheme(g);
    return findScheme(g, interp);
}

Result<Volume> VolumeOptions::load(std::string* note) const
{
    if (auto c = check(); !c)
        return c.failure();
    if (file.empty()) {
        auto g = grid.empty() ? Result<Grid>(Grid::BCC) : gridNamed(grid);
        auto vol = synthMarschnerLobb(g.value(), res);
        if (!vol)
            return fail(vol.failure(), "--res");
        return vol;
    }
    std::optional<RawLayout> raw;
    if (!rawDims.empty())
        raw = rawLayout(*this).value();
    auto vol = readVolume(file, raw);
    if (!vol)
        return vol.failure();
    auto replaced = treatNonFinite(*vol, nonFinite == "zero" ? NonFinite::Zero : NonFinite::Reject);
    if (!replaced)
        return fail(replaced.failure(), file);
    if (*replaced > 0 && note)
        *note = "replaced " + std::to_string(*replaced) + " non-finite samples by 0";
    if (grid.empty() || gridNamed(grid).value() == vol->lattice.grid)
        return vol;
    if (vol->lattice.grid == Grid::BCC)
        return fail(file + " is a BCC volume; bccray resamples CC to BCC only (drop --grid cc)");
    const ResampleFilter f = *resampleFilterFromName(filter);
    auto bcc = resampleToBcc(*vol, f);
    if (!bcc)
        return fail(bcc.failure(), file);
    if (note) {
        const glm::ivec3 a = vol->lattice.dims, b = bcc->lattice.dims;
        *note = (note->empty() ? std::string() : *note + "; ") + "resampled CC " + std::to_string(a.x) + "x" + std::to_string(a.y) + "x" + std::to_string(a.z) +
                " to BCC " + std::to_string(b.x) + "x" + std::to_string(b.y) + "x" + std::to_string(b.z) + " (" +
                std::string(resampleFilterName(f)) + ")";
    }
    return bcc;
}

void BackendOptions::add(CLI::App& cmd)
{
    cmd.add_option("--backend", backend, "vulkan (compute shaders) or cpu (reference)")
        ->check(CLI::IsMember({"vulkan", "cpu"}))
        ->capture_default_str();
    cmd.add_option("--device", device, "Vulkan device: index or name substring (default: best available)");
    cmd.add_option("--threads", threads, "CPU backend threads (0: all cores)")
        ->check(CLI::Range(0, 256))
        ->capture_default_str();
    cmd.add_flag("--validate", validate, "Enable the Khronos validation layer; exit 3 on any message");
    cmd.add_option("--fetch", fetch,
                   "Vulkan volume reads: texel (one texel per sample), packed (each sample's 2x2 in-plane "
                   "neighbours in one texel, 4x the memory on CC, 12x on BCC (a copy per stack axis); CC "
                   "trilinear and BCC sheared read 2 texels instead of 8, the same image), auto (packed "
                   "where the scheme reads them and the copies take at most 1 GiB), or hardware (CC trilinear "
                   "and BCC sheared through the device's linear filtering of 3D images: 1 and 2 fetches, not "
                   "the exact values but within a derived bound, docs/design.md#hardware-filtering; other "
                   "schemes render exactly)")
        ->check(CLI::IsMember({"auto", "texel", "packed", "hardware"}))
        ->capture_default_str();
    cmd.add_flag("--no-cache", noCache,
                 "Neither read nor write the Vulkan pipeline cache ($XDG_CACHE_HOME/bccray, else ~/.cache/bccray)");
}

Result<void> BackendOptions::check() const
{
    if (validate && !vulkan())
        return fail("--validate applies to the Vulkan backend only");
    if (!device.empty() && !vulkan())
        return fail("--device applies to the Vulkan backend only");
    if ((fetch == "packed" || fetch == "hardware") && !vulkan())
        return fail("--fetch " + fetch + " applies to the Vulkan backend only");
    return {};
}

Result<Volume> loadCcVolume(const std::string& file, const std::string& filter, const std::string& command)
{
    VolumeOptions vo;
    vo.file = file;
    vo.filter = filter;
    if (auto c = vo.check(); !c)
        return c.failure();
    auto cc = vo.load();
    if (!cc)
        return cc.failure();
    if (cc->lattice.grid != Grid::CC)
        return fail(file + " is a BCC volume: " + command + " takes a CC volume and resamples it");
    return cc;
}

std::string pipelineCacheDir()
{
    std::filesystem::path dir;
    if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x == '/')
        dir = x;
    else if (const char* h = std::getenv("HOME"); h && *h)
        dir = std::filesystem::path(h) / ".cache";
    else
        return {};
    dir /= "bccray";
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    return ec ? std::string() : dir.string();
}

double msSince(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::string fmt(const char* format, double v)
{
    char buf[64];
    std::snprintf(buf, sizeof buf, format, v);
    return buf;
}

Timing summarize(std::vector<double> ms)
{
    Timing t;
    if (ms.empty())
        return t;
    std::sort(ms.begin(), ms.end());
    const std::size_t n = ms.size();
    t.median = n % 2 ? ms[n / 2] : 0.5 * (ms[n / 2 - 1] + ms[n / 2]);
    t.min = ms.front();
    t.max = ms.back();
    return t;
}

void ShearOptions::add(CLI::App& cmd)
{
    cmd.add_option("--shear-axis", axis,
                   "Force the stack/shear axis of sheared and plane schemes (default: from the view)")
        ->check(CLI::IsMember({"x", "y", "z"}));
    cmd.add_option("--shear-sign", sign, "Force the shear signs of the next two axes (cyclic order): ++, +-, -+ or --")
        ->check(CLI::IsMember({"++", "+-", "-+", "--"}));
}

void ShearOptions::apply(RenderSettings& rs) const
{
    if (!axis.empty())
        rs.shearAxis = int(axis[0] - 'x');
    if (!sign.empty())
        rs.shearSigns = glm::ivec2(sign[0] == '+' ? 1 : -1, sign[1] == '+' ? 1 : -1);
}

} // namespace bccray::cli
