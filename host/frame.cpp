// Frames: the shaders' inputs (parameters, transfer-function table, macrocells) written into
// host-coherent memory or staging copies, the output buffers, and the recorded render.
#include <cmath>
#include <cstring>
#include <string>

#include "frame_access.hpp"
#include "renderer_impl.hpp"
#include "vk_util.hpp"

namespace bccray {

using namespace iface;

void recordHostReadBarrier(const VulkanFunctions& vk, VkCommandBuffer cmd, VkPipelineStageFlags srcStages,
                           VkAccessFlags srcAccess)
{
    VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    mb.srcAccessMask = srcAccess;
    mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vk.CmdPipelineBarrier(cmd, srcStages, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
}

std::string gridMismatch(Scheme scheme, Grid volumeGrid)
{
    return "scheme " + std::string(interpName(scheme)) + " is for the " + std::string(gridName(schemeGrid(scheme))) +
           " grid, the volume is " + std::string(gridName(volumeGrid));
}

namespace {

// What a Frame must hold, however it was made: prepareFrame's checks cover its own output, these
// cover a frame an application edited or built by hand.
Result<void> checkFrame(const Frame& frame, const VolumeData& vol)
{
    const sh::RenderParams& P = detail::paramsOf(frame);
    const int s = int(frame.scheme());
    if (s < 0 || s >= kSchemeCount)
        return fail("unknown scheme " + std::to_string(s));
    if (schemeGrid(frame.scheme()) != vol.lattice.grid)
        return fail(gridMismatch(frame.scheme(), vol.lattice.grid));
    if (voxelCode(vol.type) != P.features.w)
        return fail("the frame was prepared for " + std::to_string(P.features.w) +
                    "-coded voxels, the volume holds " + std::string(voxelTypeName(vol.type)));
    const glm::ivec3 stored(P.storage), from(P.storageOrigin), whole(P.lattice);
    if (stored != vol.lattice.dims)
        return fail("the frame was prepared for " + std::to_string(stored.x) + "x" + std::to_string(stored.y) + "x" +
                    std::to_string(stored.z) + " stored samples, the volume holds " +
                    std::to_string(vol.lattice.dims.x) + "x" + std::to_string(vol.lattice.dims.y) + "x" +
                    std::to_string(vol.lattice.dims.z));
    for (int a = 0; a < 3; ++a)
        if (from[a] < 0 || whole[a] < 1 || std::int64_t(from[a]) + stored[a] > whole[a])
            return fail("the frame's stored block does not lie within its lattice");
    // The cell table: the macrocells where the frame skips, then on a distributed dvr restart
    // pass each pixel's early-termination opacity (restartFrame).
    const std::size_t macrocells =
        P.macro.w > 0 ? std::size_t(P.macro.x) * std::size_t(P.macro.y) * std::size_t(P.macro.z) : 0;
    const std::size_t restart = P.ownedMax.w > 0.0f ? std::size_t(P.image.x) * std::size_t(P.image.y) : 0;
    if ((P.macro.w > 0 || restart > 0) && frame.cells.size() != macrocells + restart)
        return fail(restart > 0 ? "the frame's cell table does not hold its macrocells and one opacity per pixel"
                                : "the frame's macrocell table does not match its grid");
    if (frame.tf.entries.empty())
        return fail("the frame has no transfer-function table");
    for (std::size_t i = 0; i < frame.tf.entries.size(); ++i)
        for (int c = 0; c < 4; ++c)
            if (!(frame.tf.entries[i][c] >= 0.0f && frame.tf.entries[i][c] <= 1.0f))
                return fail("the frame's transfer-function table entry " + std::to_string(i) +
                            " is not in [0, 1] (is it TransferFunction::validate()d?)");
    if (!(std::isfinite(frame.tf.start) && std::isfinite(frame.tf.perUnit) && frame.tf.perUnit > 0.0f))
        return fail("the frame's transfer-function table has no finite domain");
    return {};
}

} // namespace

Result<std::uint64_t> Renderer::Impl::createFrame(const VolumeData& vol, const Frame& frame,
                                                  const FrameOptions& options)
{
    const sh::RenderParams& P = detail::paramsOf(frame);
    if (auto e = checkFrame(frame, vol); !e)
        return e.failure();
    const int w = P.image.x, h = P.image.y;
    if (w <= 0 || h <= 0)
        return fail("image of " + std::to_string(w) + "x" + std::to_string(h) + " pixels");
    const VkDeviceSize pixels = VkDeviceSize(w) * VkDeviceSize(h);
    if (pixels * sizeof(glm::vec4) > dev.props.limits.maxStorageBufferRange)
        return fail(ErrorCode::unsupported, "image of " + std::to_string(w) + "x" + std::to_string(h) +
                                                " exceeds this device's maxStorageBufferRange");
    // From here on destroyFrame() releases whatever was made.
    FrameData& f = frames[++nextId];
    f.id = nextId;
    f.width = w;
    f.height = h;
    f.scheme = frame.scheme();
    auto fails = [&](const Error& why) -> Result<std::uint64_t> {
        destroyFrame(f);
        return why;
    };
    if (auto e = mem.ensureBuffer(reg, f.id, f.pixels, pixels * sizeof(glm::vec4), "bccray.frame.pixels",
                                  VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                                  Memory::Readback);
        !e)
        return fails(e.failure());
    if (auto e = mem.ensureBuffer(reg, f.id, f.counts, 2 * pixels * sizeof(std::uint32_t), "bccray.frame.counts",
                                  VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, Memory::Readback);
        !e)
        return fails(e.failure());
    auto set = pipes.allocateKernelSet(reg, f.id, pipes.raycast, "bccray.frame.set");
    if (!set)
        return fails(set.failure());
    f.set = *set;
    if (auto e = writeFrame(f, vol, frame); !e)
        return fails(e.failure());
    if (options.timestamps && timestampBits > 0) { // a queue family without timestamps: none
        VkQueryPoolCreateInfo qpi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
        qpi.queryType = VK_QUERY_TYPE_TIMESTAMP;
        qpi.queryCount = 2;
        if (VkResult e = dev.vk.CreateQueryPool(dev.device(), &qpi, dev.alloc, &f.timestamps); e != VK_SUCCESS) {
            f.timestamps = VK_NULL_HANDLE;
            return fails(vk::error("vkCreateQueryPool", e));
        }
        reg.own(f.id, VK_OBJECT_TYPE_QUERY_POOL, f.timestamps);
        dev.name(VK_OBJECT_TYPE_QUERY_POOL, f.timestamps, "bccray.frame.timestamps");
    }
    return f.id;
}

Result<void> Renderer::Impl::writeFrame(FrameData& f, const VolumeData& vol, const Frame& frame)
{
    const sh::RenderParams& P = detail::paramsOf(frame);
    if (auto e = checkFrame(frame, vol); !e)
        return e;
    if (P.image.x != f.width || P.image.y != f.height)
        return fail("the frame is " + std::to_string(P.image.x) + "x" + std::to_string(P.image.y) +
                    ", the GpuFrame " + std::to_string(f.width) + "x" + std::to_string(f.height) +
                    ": create a new frame for a new image size");
    const Variant variant =
        Variant::of(frame, vol.brickCount, vol.brickShift, vol.packedView != VK_NULL_HANDLE, vol.hasFilteredImages());
    if (variant.latticeGradients && !vol.gradientView)
        return fail("the frame shades with lattice gradients, and the volume was created without them "
                    "(VolumeUpload::latticeGradients)");
    auto p = pipes.kernelPipeline(pipes.raycast, frame.scheme(), variant);
    if (!p)
        return p.failure();
    // The shaders' inputs: written by the host into host-coherent memory, or, where volumes are
    // staged (device-local memory the host cannot write), into staging buffers that recordRender
    // copies from. Buffers that must grow are all made first, so that a failure leaves the frame
    // as it was.
    struct Input
    {
        GpuBuffer* buffer;
        VkDeviceSize size;
        const void* data;
        const char* name;
    };
    const Input inputs[3] = {
        {&f.params, sizeof(sh::RenderParams), &P, "bccray.frame.params"},
        {&f.tf, frame.tf.entries.size() * sizeof(glm::vec4), frame.tf.entries.data(), "bccray.frame.transfer"},
        {&f.cells, frame.cells.size() * sizeof(float), frame.cells.data(), "bccray.frame.macrocells"}};
    GpuBuffer* targets[6] = {};
    GpuBuffer fresh[6];
    auto discard = [&](const Error& why) -> Result<void> {
        for (auto& b : fresh)
            mem.destroyBuffer(reg, f.id, b);
        return why;
    };
    const bool staged = mem.staged();
    for (int i = 0; i < 3; ++i) {
        const Input& in = inputs[i];
        const VkDeviceSize need = in.size < 16 ? 16 : in.size;
        if (!in.buffer->buffer || in.buffer->size < need) {
            const VkBufferUsageFlags usage = (in.buffer == &f.tf       ? VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT
                                              : in.buffer == &f.params ? VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT
                                                                       : VK_BUFFER_USAGE_STORAGE_BUFFER_BIT) |
                                             (staged ? VK_BUFFER_USAGE_TRANSFER_DST_BIT : 0);
            auto made = mem.createBuffer(reg, f.id, need, in.name, usage, Memory::Device);
            if (!made)
                return discard(made.failure());
            targets[i] = in.buffer;
            fresh[i] = *made;
        }
        if (staged && (!f.staging[i].buffer || f.staging[i].size < need)) {
            auto made = mem.createBuffer(reg, f.id, need, (std::string(in.name) + ".staging").c_str(),
                                         VK_BUFFER_USAGE_TRANSFER_SRC_BIT, Memory::Upload);
            if (!made)
                return discard(made.failure());
            targets[3 + i] = &f.staging[i];
            fresh[3 + i] = *made;
        }
    }
    // The table's texel view, made before anything is replaced (a failure leaves the frame as it was).
    VkBufferView tfView = VK_NULL_HANDLE;
    if (targets[1] || !f.tfView) {
        const VkDeviceSize bytes = targets[1] ? fresh[1].size : f.tf.size;
        if (bytes / sizeof(glm::vec4) > dev.props.limits.maxTexelBufferElements)
            return discard(fail(ErrorCode::unsupported, "a transfer-function table of " +
                                                            std::to_string(bytes / sizeof(glm::vec4)) +
                                                            " entries exceeds this device's maxTexelBufferElements"));
        VkBufferViewCreateInfo vci{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
        vci.buffer = targets[1] ? fresh[1].buffer : f.tf.buffer;
        vci.format = VK_FORMAT_R32G32B32A32_SFLOAT;
        vci.offset = 0;
        vci.range = VK_WHOLE_SIZE;
        if (VkResult e = dev.vk.CreateBufferView(dev.device(), &vci, dev.alloc, &tfView); e != VK_SUCCESS)
            return discard(vk::error("vkCreateBufferView", e));
        reg.own(f.id, VK_OBJECT_TYPE_BUFFER_VIEW, tfView);
        dev.name(VK_OBJECT_TYPE_BUFFER_VIEW, tfView, "bccray.frame.transfer.view");
    }
    bool rebind = f.volume != vol.id;
    if (tfView) {
        if (reg.disown(f.id, VK_OBJECT_TYPE_BUFFER_VIEW, f.tfView))
            dev.vk.DestroyBufferView(dev.device(), f.tfView, dev.alloc);
        f.tfView = tfView;
        rebind = true;
    }
    for (int i = 0; i < 6; ++i) {
        if (!targets[i])
            continue;
        mem.destroyBuffer(reg, f.id, *targets[i]);
        *targets[i] = fresh[i];
        rebind = rebind || i < 3;
    }
    for (int i = 0; i < 3; ++i) {
        const Input& in = inputs[i];
        void* dst = staged ? f.staging[i].mapped : in.buffer->mapped;
        if (in.size > 0)
            std::memcpy(dst, in.data, in.size);
        f.inputBytes[i] = in.size;
    }
    f.pipeline = *p;
    f.filtered = variant.filtered;
    f.scheme = frame.scheme();
    // The set is written only when what it names changed: rewriting a set invalidates command
    // buffers that have recorded it.
    if (rebind) {
        VkBuffer bufs[kRaycastBindings] = {};
        bufs[kRaycastParams] = f.params.buffer;
        bufs[kRaycastTransfer] = f.tf.buffer;
        bufs[kRaycastPixels] = f.pixels.buffer;
        bufs[kRaycastCounts] = f.counts.buffer;
        bufs[kRaycastCells] = f.cells.buffer;
        VkBufferView views[kRaycastBindings] = {};
        views[kRaycastTransfer] = f.tfView;
        // A volume without lattice gradients or packed neighbours binds its first brick's view
        // there (an unsigned texel buffer too): only pipelines that read them read the binding.
        views[kRaycastGradients] = vol.gradientView ? vol.gradientView : vol.views[0];
        views[kRaycastPacked] = vol.packedView ? vol.packedView : vol.views[0];
        const auto filtered = vol.filteredViews();
        pipes.writeKernelSet(pipes.raycast, f.set.set, bufs, views,
                             std::span<const VkBufferView>(vol.views.data(), std::size_t(vol.brickCount)),
                             std::span<const VkImageView>(filtered.data(), vol.hasFilteredImages() ? filtered.size() : 0));
        f.volume = vol.id;
    }
    return {};
}

void Renderer::Impl::destroyFrame(FrameData& f)
{
    if (reg.disown(f.id, VK_OBJECT_TYPE_QUERY_POOL, f.timestamps))
        dev.vk.DestroyQueryPool(dev.device(), f.timestamps, dev.alloc);
    if (reg.disown(f.id, VK_OBJECT_TYPE_BUFFER_VIEW, f.tfView))
        dev.vk.DestroyBufferView(dev.device(), f.tfView, dev.alloc);
    if (reg.disown(f.id, VK_OBJECT_TYPE_DESCRIPTOR_POOL, f.set.pool))
        dev.vk.DestroyDescriptorPool(dev.device(), f.set.pool, dev.alloc);
    if (reg.disown(f.id, VK_OBJECT_TYPE_DESCRIPTOR_POOL, f.targetSet.pool))
        dev.vk.DestroyDescriptorPool(dev.device(), f.targetSet.pool, dev.alloc);
    for (GpuBuffer* b : {&f.params, &f.tf, &f.pixels, &f.counts, &f.cells, &f.staging[0], &f.staging[1], &f.staging[2]})
        mem.destroyBuffer(reg, f.id, *b);
    frames.erase(f.id); // f is gone
}

VkDeviceSize Renderer::Impl::bytesOf(const FrameData& f) const
{
    VkDeviceSize n = 0;
    for (const GpuBuffer* b : {&f.params, &f.tf, &f.pixels, &f.counts, &f.cells, &f.staging[0], &f.staging[1],
                               &f.staging[2]})
        n += b->allocated;
    return n;
}

void Renderer::Impl::recordRender(VkCommandBuffer cmd, const FrameData& f, bool warmup) const
{
    const VulkanFunctions& vk = dev.vk;
    {
        // Earlier work on the frame's own buffers (renders, target passes, input copies, earlier
        // in this command buffer or on the queue) -> this render's copies, dispatches and reads.
        VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
        mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
        mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                           VK_ACCESS_TRANSFER_WRITE_BIT;
        const VkPipelineStageFlags stages = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
        vk.CmdPipelineBarrier(cmd, stages, stages, 0, 1, &mb, 0, nullptr, 0, nullptr);
    }
    if (f.staging[0].buffer) {
        const GpuBuffer* dst[3] = {&f.params, &f.tf, &f.cells};
        for (int i = 0; i < 3; ++i) {
            if (f.inputBytes[i] == 0)
                continue;
            const VkBufferCopy region{0, 0, f.inputBytes[i]};
            vk.CmdCopyBuffer(cmd, f.staging[i].buffer, dst[i]->buffer, 1, &region);
        }
        VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
        mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
        mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
        vk.CmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb, 0,
                              nullptr, 0, nullptr);
    }
    const bool timed = f.timestamps != VK_NULL_HANDLE && !warmup;
    if (timed) {
        vk.CmdResetQueryPool(cmd, f.timestamps, 0, 2);
        vk.CmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, f.timestamps, 0);
    }
    vk.CmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, f.pipeline);
    vk.CmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipes.raycast.layout, 0, 1, &f.set.set, 0, nullptr);
    const std::uint32_t gx = warmup ? 1 : (std::uint32_t(f.width) + kGroupSize - 1) / kGroupSize;
    const std::uint32_t gy = warmup ? 1 : (std::uint32_t(f.height) + kGroupSize - 1) / kGroupSize;
    vk.CmdDispatch(cmd, gx, gy, 1);
    if (timed)
        vk.CmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, f.timestamps, 1);
    if (!warmup && f.target.kind != RenderTarget::Kind::None) {
        recordTargetPass(cmd, f);
        recordHostReadBarrier(vk, cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                              VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT);
        return;
    }
    recordHostReadBarrier(vk, cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT);
}

Result<RenderOutput> Renderer::Impl::readback(const FrameData& f) const
{
    RenderOutput out;
    out.width = f.width;
    out.height = f.height;
    const std::size_t n = std::size_t(f.width) * std::size_t(f.height);
    out.pixels.resize(n);
    out.samples.resize(n);
    out.leapt.resize(n);
    std::memcpy(out.pixels.data(), f.pixels.mapped, n * sizeof(glm::vec4));
    const auto* counts = static_cast<const std::uint32_t*>(f.counts.mapped);
    std::memcpy(out.samples.data(), counts, n * sizeof(std::uint32_t));
    std::memcpy(out.leapt.data(), counts + n, n * sizeof(std::uint32_t));
    return out;
}

Result<double> Renderer::Impl::renderMilliseconds(const FrameData& f) const
{
    if (!f.timestamps)
        return fail("the frame has no timestamp queries");
    std::uint64_t ts[2] = {0, 0};
    // No wait: the results are there once a timed render has completed, and a frame that was never
    // rendered timed must not hang its caller.
    VkResult e = dev.vk.GetQueryPoolResults(dev.device(), f.timestamps, 0, 2, sizeof(ts), ts, sizeof(std::uint64_t),
                                            VK_QUERY_RESULT_64_BIT);
    if (e == VK_NOT_READY)
        return Error{ErrorCode::not_ready, std::int32_t(e), "no timed render of the frame has completed"};
    if (e != VK_SUCCESS)
        return vk::error("vkGetQueryPoolResults", e);
    // Only timestampValidBits of a timestamp are meaningful; the difference wraps within them.
    const std::uint64_t mask = timestampBits >= 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << timestampBits) - 1;
    return double((ts[1] - ts[0]) & mask) * double(dev.props.limits.timestampPeriod) * 1e-6;
}

} // namespace bccray
