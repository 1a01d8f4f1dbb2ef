#include "common_options.hpp"

#include <algorithm>
#include <cstdio>

#include "cpu_raycaster.hpp"

namespace bccray::cli {

int error(int code, const std::string& message)
{
    std::fprintf(stderr, "bccray: error: %s\n", message.c_str());
    return code;
}

void VolumeOptions::add(CLI::App& cmd)
{
    cmd.add_option("--synth", synth, "Synthetic volume: ml (Marschner-Lobb over [-1,1]^3)")
        ->check(CLI::IsMember({"ml"}))
        ->capture_default_str();
    cmd.add_option("--res", res, "Synthetic resolution N: CC spacing 2/N, BCC cube side sqrt(2)*2/N")
        ->capture_default_str();
    cmd.add_option("--grid", grid, "Lattice: cc or bcc")->check(CLI::IsMember({"cc", "bcc"}))->capture_default_str();
    cmd.add_option("--interp", interp,
                   "Reconstruction (default: trilinear on cc, sheared on bcc). cc: " + schemeNames(Grid::CC) +
                       "; bcc: " + schemeNames(Grid::BCC));
}

Result<Scheme> VolumeOptions::scheme() const
{
    if (interp.empty())
        return defaultScheme(gridValue());
    return findScheme(gridValue(), interp);
}

Result<Volume> VolumeOptions::load() const
{
    auto vol = synthMarschnerLobb(gridValue(), res);
    if (!vol)
        return fail("--res: " + vol.error());
    return vol;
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
}

Result<void> BackendOptions::check() const
{
    if (validate && !vulkan())
        return fail("--validate applies to the Vulkan backend only");
    return {};
}

Result<std::unique_ptr<VulkanSession>> BackendOptions::open() const
{
    ContextOptions co;
    co.validation = validate;
    co.device = device;
    auto s = VulkanSession::open(co);
    if (!s)
        return fail(s.error());
    return std::make_unique<VulkanSession>(std::move(*s));
}

Result<std::vector<float>> probeValues(VulkanSession* session, const Volume& vol, const sh::RenderParams& params,
                                       Scheme scheme, const std::vector<glm::vec3>& points, int threads)
{
    if (session)
        return probeVulkan(*session, vol, params, scheme, points);
    return probeCpu(vol, params, scheme, points, threads);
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

Result<std::unique_ptr<VulkanSession>> BackendOptions::openIfVulkan() const
{
    if (!vulkan())
        return std::unique_ptr<VulkanSession>();
    return open();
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

int validationStatus(const VulkanSession* s, const char* what)
{
    if (!s)
        return kExitOk;
    const auto msgs = s->context->validationMessages();
    if (msgs.empty())
        return kExitOk;
    return error(kExitValidation, std::to_string(msgs.size()) + " validation message(s); " + what);
}

} // namespace bccray::cli
