// backend_options.cpp - the parts of the shared options that open and use the Vulkan backend
// (common_options.hpp), apart from the rest, so that what parses options and scenes (the scene
// fuzz target) builds without the renderer.
#include "common_options.hpp"

namespace bccray::cli {

Result<std::unique_ptr<VulkanSession>> BackendOptions::open() const
{
    ContextOptions co;
    co.validation = validate;
    co.device = device;
    RendererOptions ro;
    if (!noCache)
        ro.pipelineCacheDir = pipelineCacheDir();
    auto s = VulkanSession::open(co, ro);
    if (!s)
        return s.failure();
    s->packedNeighbours = fetch == "packed";
    s->packedAuto = fetch == "auto";
    s->hardwareFiltering = fetch == "hardware";
    return std::make_unique<VulkanSession>(std::move(*s));
}

Result<std::unique_ptr<VulkanSession>> BackendOptions::openIfVulkan() const
{
    if (!vulkan())
        return std::unique_ptr<VulkanSession>();
    return open();
}

Result<std::vector<float>> probeValues(VulkanSession* session, const Volume& vol, const ProbeFrame& at,
                                       Scheme scheme, const std::vector<glm::vec3>& points, int threads)
{
    if (session)
        return probeVulkan(*session, vol, at, scheme, points);
    return probeCpu(vol, at, scheme, points, threads);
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
