#include "vulkan_backend.hpp"

#include <algorithm>
#include <chrono>

namespace bccray {

namespace {

double msSince(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

} // namespace

Result<VulkanSession> VulkanSession::open(const ContextOptions& opts, const RendererOptions& rendererOptions)
{
    VulkanSession s;
    auto ctx = Context::create(opts);
    if (!ctx)
        return fail(ctx.error());
    s.context = std::move(*ctx);
    DeviceHandles h;
    h.instance = s.context->instance();
    h.physicalDevice = s.context->physicalDevice();
    h.device = s.context->device();
    h.queueFamily = s.context->queueFamily();
    h.setObjectName = s.context->nameFunction();
    h.getInstanceProcAddr = opts.getInstanceProcAddr;
    auto r = Renderer::create(h, rendererOptions);
    if (!r)
        return fail(r.error());
    s.renderer = std::move(*r);
    auto sub = Submitter::create(*s.context);
    if (!sub)
        return fail(sub.error());
    s.submitter = std::move(*sub);
    return s;
}

VulkanSession::~VulkanSession()
{
    // Renderer and submitter go before the device they were made on.
    submitter.reset();
    renderer.reset();
    context.reset();
}

Result<VulkanRender> renderVulkan(VulkanSession& s, const Volume& vol, const Frame& frame, Scheme scheme,
                                  int repeats)
{
    VulkanRender out;
    Renderer& r = *s.renderer;
    auto t0 = std::chrono::steady_clock::now();
    auto gv = r.createVolume(vol, VolumeUpload{.queue = s.context->queue(), .maxBrickSamples = s.maxBrickSamples});
    if (!gv)
        return fail(gv.error());
    const double volumeMs = msSince(t0);
    auto tp = std::chrono::steady_clock::now();
    if (auto p = r.pipeline(*gv, scheme, frame); !p) {
        r.destroyVolume(*gv);
        return fail(p.error());
    }
    out.pipelineMs = msSince(tp);
    t0 = std::chrono::steady_clock::now();
    auto gf = r.createFrame(*gv, frame, scheme, s.context->timestampsSupported());
    if (!gf) {
        r.destroyVolume(*gv);
        return fail(gf.error());
    }
    out.uploadMs = volumeMs + msSince(t0);
    auto done = [&](Result<void> e) -> Result<VulkanRender> {
        r.destroyFrame(*gf);
        r.destroyVolume(*gv);
        if (!e)
            return fail(e.error());
        return out;
    };
    if (auto e = s.submitter->run([&](VkCommandBuffer cmd) { r.recordRender(cmd, *gf, true); }); !e)
        return done(e);
    for (int i = 0; i < std::max(1, repeats); ++i) {
        auto t1 = std::chrono::steady_clock::now();
        if (auto e = s.submitter->run([&](VkCommandBuffer cmd) { r.recordRender(cmd, *gf, false); }); !e)
            return done(e);
        double ms = msSince(t1);
        out.wallMs.push_back(ms);
        if (gf->timestamps) {
            auto gpuMs = r.renderMilliseconds(*gf);
            if (!gpuMs)
                return done(Error{gpuMs.error()});
            ms = *gpuMs;
            out.timestamped = true;
        }
        out.renderMs.push_back(ms);
    }
    auto image = r.readback(*gf);
    if (!image)
        return done(Error{image.error()});
    out.output = std::move(*image);
    return done({});
}

} // namespace bccray

namespace bccray {

Result<std::vector<float>> probeVulkan(VulkanSession& s, const Volume& vol, const sh::RenderParams& params,
                                       Scheme scheme, const std::vector<glm::vec3>& worldPoints)
{
    std::vector<float> values(worldPoints.size());
    if (worldPoints.empty())
        return values;
    Renderer& r = *s.renderer;
    auto gv = r.createVolume(vol, VolumeUpload{.queue = s.context->queue(), .maxBrickSamples = s.maxBrickSamples});
    if (!gv)
        return fail(gv.error());
    const std::size_t batch = std::min(worldPoints.size(), r.maxProbeBatch());
    auto gp = r.createProbe(*gv, params, scheme, batch);
    if (!gp) {
        r.destroyVolume(*gv);
        return fail(gp.error());
    }
    Result<void> status;
    for (std::size_t first = 0; first < worldPoints.size() && status.ok(); first += batch) {
        const std::size_t n = std::min(batch, worldPoints.size() - first);
        r.setProbePoints(*gp, worldPoints.data() + first, n);
        status = s.submitter->run([&](VkCommandBuffer cmd) { r.recordProbe(cmd, *gp); });
        if (status)
            std::copy_n(r.probeValues(*gp), n, values.begin() + std::ptrdiff_t(first));
    }
    r.destroyProbe(*gp);
    r.destroyVolume(*gv);
    if (!status)
        return fail(status.error());
    return values;
}

} // namespace bccray
