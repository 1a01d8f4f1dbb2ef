// The target pass: the frame's rgba32f pixels into the application's storage image (a compute
// dispatch per format) or buffer (a copy).
#include <string>

#include "renderer_impl.hpp"
#include "vk_util.hpp"

namespace bccray {

using namespace iface;

Result<void> Renderer::Impl::bindTarget(FrameData& f, const RenderTarget& t)
{
    const VkDeviceSize bytes = VkDeviceSize(f.width) * VkDeviceSize(f.height) * sizeof(glm::vec4);
    switch (t.kind) {
    case RenderTarget::Kind::None:
        f.target = RenderTarget{};
        return {};
    case RenderTarget::Kind::Buffer:
        if (!t.buffer)
            return fail("the target buffer is null");
        if (t.offset % 4 != 0)
            return fail("the target buffer offset " + std::to_string(t.offset) + " is not a multiple of 4");
        if (t.bufferSize != VK_WHOLE_SIZE && (t.offset > t.bufferSize || t.bufferSize - t.offset < bytes))
            return fail("the target buffer holds " + std::to_string(t.bufferSize) + " bytes, the image needs " +
                        std::to_string(bytes) + " from offset " + std::to_string(t.offset));
        f.target = t;
        return {};
    case RenderTarget::Kind::Image:
        break;
    default:
        return fail("unknown render target kind");
    }
    if (!t.imageView)
        return fail("the target image view is null");
    if (targetFormatIndex(t.format) < 0)
        return fail("target image format " + std::to_string(int(t.format)) +
                    " is none of R8G8B8A8_UNORM, R16G16B16A16_SFLOAT, R32G32B32A32_SFLOAT");
    if (t.width != f.width || t.height != f.height)
        return fail("the target image is " + std::to_string(t.width) + "x" + std::to_string(t.height) +
                    ", the frame " + std::to_string(f.width) + "x" + std::to_string(f.height));
    VkFormatProperties fp{};
    dev.vk.GetPhysicalDeviceFormatProperties(dev.h.physicalDevice, t.format, &fp);
    if (!(fp.optimalTilingFeatures & VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT) &&
        !(fp.linearTilingFeatures & VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT))
        return fail(ErrorCode::unsupported, "this device cannot store to images of format " + std::to_string(int(t.format)));
    auto pipe = pipes.targetPipeline(t.format);
    if (!pipe)
        return pipe.failure();
    if (!f.targetSet.pool) {
        const VkDescriptorPoolSize ps[2] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1}, {VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, 1}};
        auto set = pipes.allocateSet(reg, f.id, pipes.targetSetLayout, ps, "bccray.frame.target");
        if (!set)
            return set.failure();
        f.targetSet = *set;
    }
    const VkDescriptorBufferInfo pixels{f.pixels.buffer, 0, VK_WHOLE_SIZE};
    const VkDescriptorImageInfo image{VK_NULL_HANDLE, t.imageView, VK_IMAGE_LAYOUT_GENERAL};
    VkWriteDescriptorSet w[2]{{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET}, {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET}};
    w[0].dstSet = f.targetSet.set;
    w[0].dstBinding = kTargetPixels;
    w[0].descriptorCount = 1;
    w[0].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    w[0].pBufferInfo = &pixels;
    w[1].dstSet = f.targetSet.set;
    w[1].dstBinding = kTargetImage;
    w[1].descriptorCount = 1;
    w[1].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_IMAGE;
    w[1].pImageInfo = &image;
    dev.vk.UpdateDescriptorSets(dev.device(), 2, w, 0, nullptr);
    f.targetPipeline = *pipe;
    f.target = t;
    return {};
}

void Renderer::Impl::recordTargetPass(VkCommandBuffer cmd, const FrameData& f) const
{
    const VulkanFunctions& vk = dev.vk;
    const bool image = f.target.kind == RenderTarget::Kind::Image;
    // The rays' pixel writes -> the target pass's reads of them.
    VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
    mb.dstAccessMask = image ? VK_ACCESS_SHADER_READ_BIT : VK_ACCESS_TRANSFER_READ_BIT;
    vk.CmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                          image ? VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT : VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &mb, 0,
                          nullptr, 0, nullptr);
    if (!image) {
        const VkBufferCopy region{0, f.target.offset, VkDeviceSize(f.width) * VkDeviceSize(f.height) * sizeof(glm::vec4)};
        vk.CmdCopyBuffer(cmd, f.pixels.buffer, f.target.buffer, 1, &region);
        return;
    }
    vk.CmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, f.targetPipeline);
    vk.CmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipes.targetLayout, 0, 1, &f.targetSet.set, 0,
                             nullptr);
    const std::int32_t extent[2] = {f.width, f.height};
    vk.CmdPushConstants(cmd, pipes.targetLayout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(extent), extent);
    vk.CmdDispatch(cmd, (std::uint32_t(f.width) + kGroupSize - 1) / kGroupSize,
                   (std::uint32_t(f.height) + kGroupSize - 1) / kGroupSize, 1);
}

} // namespace bccray
