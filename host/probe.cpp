// Probes: batches of world positions evaluated by one scheme on the device (`bccray probe`).
#include <algorithm>
#include <cstring>
#include <string>

#include "renderer_impl.hpp"
#include "vk_util.hpp"

namespace bccray {

using namespace iface;

std::size_t Renderer::Impl::maxProbeBatch() const
{
    // Points are vec4 (16 bytes) in one storage binding; the y dimension of the dispatch wraps
    // the rest.
    const auto& limits = dev.props.limits;
    const std::size_t byRange = std::size_t(limits.maxStorageBufferRange) / sizeof(glm::vec4);
    const std::size_t byGroups = std::size_t(limits.maxComputeWorkGroupCount[0]) *
                                 std::size_t(limits.maxComputeWorkGroupCount[1]) * kProbeGroupSize;
    return std::min({byRange, byGroups, std::size_t(1) << 24});
}

Result<std::uint64_t> Renderer::Impl::createProbe(const VolumeData& vol, const sh::RenderParams& params,
                                                  Scheme scheme, std::size_t capacity)
{
    Variant pv;
    pv.voxelType = voxelCode(vol.type);
    pv.bricks = vol.brickCount;
    pv.brickShift = vol.brickShift;
    pv.filtered = vol.hasFilteredImages() && schemeHasHardwareFiltering(scheme);
    auto pipe = pipes.kernelPipeline(pipes.probe, scheme, pv);
    if (!pipe)
        return pipe.failure();
    if (capacity == 0 || capacity > maxProbeBatch())
        return fail("probe batch of " + std::to_string(capacity) + " points is outside 1.." +
                    std::to_string(maxProbeBatch()));
    ProbeData& p = probes[++nextId];
    p.id = nextId;
    p.scheme = scheme;
    p.pipeline = *pipe;
    p.capacity = capacity;
    auto fails = [&](const Error& why) -> Result<std::uint64_t> {
        destroyProbe(p);
        return why;
    };
    struct
    {
        GpuBuffer* dst;
        VkDeviceSize size;
        const char* n;
    } bufs[] = {{&p.params, sizeof(sh::RenderParams), "bccray.probe.params"},
                {&p.points, capacity * sizeof(glm::vec4), "bccray.probe.points"},
                {&p.values, capacity * sizeof(float), "bccray.probe.values"}};
    for (auto& b : bufs) {
        const VkBufferUsageFlags usage =
            b.dst == &p.params ? VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT : VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
        auto made = mem.createBuffer(reg, p.id, b.size, b.n, usage, Memory::Readback);
        if (!made)
            return fails(made.failure());
        *b.dst = *made;
    }
    std::memcpy(p.params.mapped, &params, sizeof(sh::RenderParams));
    auto set = pipes.allocateKernelSet(reg, p.id, pipes.probe, "bccray.probe.set");
    if (!set)
        return fails(set.failure());
    p.set = *set;
    VkBuffer buffers[kProbeBindings] = {};
    buffers[kProbeParams] = p.params.buffer;
    buffers[kProbePoints] = p.points.buffer;
    buffers[kProbeValues] = p.values.buffer;
    const auto filtered = vol.filteredViews();
    pipes.writeKernelSet(pipes.probe, p.set.set, buffers, nullptr,
                         std::span<const VkBufferView>(vol.views.data(), std::size_t(vol.brickCount)),
                         std::span<const VkImageView>(filtered.data(), vol.hasFilteredImages() ? filtered.size() : 0));
    return p.id;
}

void Renderer::Impl::destroyProbe(ProbeData& p)
{
    if (reg.disown(p.id, VK_OBJECT_TYPE_DESCRIPTOR_POOL, p.set.pool))
        dev.vk.DestroyDescriptorPool(dev.device(), p.set.pool, dev.alloc);
    mem.destroyBuffer(reg, p.id, p.params);
    mem.destroyBuffer(reg, p.id, p.points);
    mem.destroyBuffer(reg, p.id, p.values);
    probes.erase(p.id); // p is gone
}

void Renderer::Impl::setProbePoints(ProbeData& p, std::span<const glm::vec3> points) const
{
    p.count = std::min(points.size(), p.capacity);
    auto* dst = static_cast<glm::vec4*>(p.points.mapped);
    for (std::size_t i = 0; i < p.count; ++i)
        dst[i] = glm::vec4(points[i], 1.0f);
    auto* params = static_cast<sh::RenderParams*>(p.params.mapped);
    params->image.x = int(p.count);
}

void Renderer::Impl::recordProbe(VkCommandBuffer cmd, const ProbeData& p) const
{
    const std::uint32_t groups = std::uint32_t((p.count + kProbeGroupSize - 1) / kProbeGroupSize);
    const std::uint32_t gx = std::min(groups, dev.props.limits.maxComputeWorkGroupCount[0]);
    const std::uint32_t gy = gx == 0 ? 0 : (groups + gx - 1) / gx;
    if (groups == 0)
        return;
    dev.vk.CmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.pipeline);
    dev.vk.CmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipes.probe.layout, 0, 1, &p.set.set, 0, nullptr);
    dev.vk.CmdDispatch(cmd, gx, gy, 1);
    recordHostReadBarrier(dev.vk, cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT);
}

} // namespace bccray
