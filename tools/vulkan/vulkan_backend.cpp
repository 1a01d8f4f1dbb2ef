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
        return ctx.failure();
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
        return r.failure();
    s.renderer = std::move(*r);
    auto sub = Submitter::create(*s.context);
    if (!sub)
        return sub.failure();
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

Result<VulkanRender> renderVulkan(VulkanSession& s, const Volume& vol, const Frame& frame, int repeats)
{
    VulkanRender out;
    Renderer& r = *s.renderer;
    auto t0 = std::chrono::steady_clock::now();
    VolumeUpload upload{.queue = s.context->queue(),
                        .maxBrickSamples = s.maxBrickSamples,
                        .latticeGradients = frame.latticeGradients(),
                        .packedNeighbours = s.packs(vol, frame.scheme()),
                        .hardwareFiltering = s.hardwareFiltering && schemeHasHardwareFiltering(frame.scheme())};
    auto gv = r.createVolume(vol, upload);
    if (!gv && upload.packedNeighbours && !s.packedNeighbours && gv.failure().code == ErrorCode::unsupported) {
        upload.packedNeighbours = false; // auto: the device cannot hold the packed copy
        gv = r.createVolume(vol, upload);
    }
    if (!gv)
        return gv.failure();
    out.packed = upload.packedNeighbours;
    const double volumeMs = msSince(t0);
    auto tp = std::chrono::steady_clock::now();
    if (auto p = r.preparePipeline(*gv, frame); !p) {
        r.destroyVolume(*gv);
        return p.failure();
    }
    out.pipelineMs = msSince(tp);
    t0 = std::chrono::steady_clock::now();
    auto gf = r.createFrame(*gv, frame, {.timestamps = s.context->timestampsSupported()});
    if (!gf) {
        r.destroyVolume(*gv);
        return gf.failure();
    }
    out.uploadMs = volumeMs + msSince(t0);
    auto done = [&](Result<void> e) -> Result<VulkanRender> {
        r.destroyFrame(*gf);
        r.destroyVolume(*gv);
        if (!e)
            return e.failure();
        return out;
    };
    if (auto e = s.submitter->run([&](VkCommandBuffer cmd) { return r.recordRender(cmd, *gf, {.warmup = true}); }); !e)
        return done(e);
    auto info = r.frameInfo(*gf);
    if (!info)
        return done(info.failure());
    const bool timestamped = info->timestamps;
    out.filtered = info->hardwareFiltering;
    for (int i = 0; i < std::max(1, repeats); ++i) {
        auto t1 = std::chrono::steady_clock::now();
        if (auto e = s.submitter->run([&](VkCommandBuffer cmd) { return r.recordRender(cmd, *gf); }); !e)
            return done(e);
        double ms = msSince(t1);
        out.wallMs.push_back(ms);
        if (timestamped) {
            auto gpuMs = r.renderMilliseconds(*gf);
            if (!gpuMs)
                return done(gpuMs.failure());
            ms = *gpuMs;
            out.timestamped = true;
        }
        out.renderMs.push_back(ms);
    }
    auto image = r.readback(*gf);
    if (!image)
        return done(image.failure());
    out.output = std::move(*image);
    return done({});
}

} // namespace bccray

namespace bccray {

Result<std::vector<float>> probeVulkan(VulkanSession& s, const Volume& vol, const ProbeFrame& at,
                                       Scheme scheme, const std::vector<glm::vec3>& worldPoints)
{
    std::vector<float> values(worldPoints.size());
    if (worldPoints.empty())
        return values;
    Renderer& r = *s.renderer;
    auto gv = r.createVolume(vol, VolumeUpload{.queue = s.context->queue(),
                                               .maxBrickSamples = s.maxBrickSamples,
                                               .hardwareFiltering = s.hardwareFiltering && schemeHasHardwareFiltering(scheme)});
    if (!gv)
        return gv.failure();
    const std::size_t batch = std::min(worldPoints.size(), r.maxProbeBatch());
    auto gp = r.createProbe(*gv, at, scheme, batch);
    if (!gp) {
        r.destroyVolume(*gv);
        return gp.failure();
    }
    Result<void> status;
    for (std::size_t first = 0; first < worldPoints.size() && status.ok(); first += batch) {
        const std::size_t n = std::min(batch, worldPoints.size() - first);
        status = r.setProbePoints(*gp, std::span<const glm::vec3>(worldPoints.data() + first, n));
        if (status)
            status = s.submitter->run([&](VkCommandBuffer cmd) { return r.recordProbe(cmd, *gp); });
        auto got = status ? r.probeValues(*gp) : Result<std::span<const float>>(status.failure());
        if (!got)
            status = got.failure();
        else
            std::copy_n(got->begin(), n, values.begin() + std::ptrdiff_t(first));
    }
    r.destroyProbe(*gp);
    r.destroyVolume(*gv);
    if (!status)
        return status.failure();
    return values;
}

} // namespace bccray
