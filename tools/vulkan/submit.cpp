#include "submit.hpp"

#include <cstdint>

#include "submit_wait.hpp"
#include "vk_util.hpp"

namespace bccray {

Result<std::unique_ptr<Submitter>> Submitter::create(const Context& ctx)
{
    std::unique_ptr<Submitter> s(new Submitter());
    auto fns = VulkanFunctions::load(ctx.getInstanceProcAddr(), ctx.instance(), ctx.device());
    if (!fns)
        return fns.failure();
    s->ctx_ = &ctx;
    s->vk_ = *fns;
    VkCommandPoolCreateInfo cpi{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    cpi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    cpi.queueFamilyIndex = ctx.queueFamily();
    if (VkResult e = s->vk_.CreateCommandPool(ctx.device(), &cpi, nullptr, &s->pool_); e != VK_SUCCESS) {
        s->pool_ = VK_NULL_HANDLE; // a failed create leaves the handle undefined
        return vk::error("vkCreateCommandPool", e);
    }
    ctx.setName(VK_OBJECT_TYPE_COMMAND_POOL, reinterpret_cast<std::uint64_t>(s->pool_), "bccray.submit.pool");
    VkCommandBufferAllocateInfo cai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    cai.commandPool = s->pool_;
    cai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    cai.commandBufferCount = 1;
    if (VkResult e = s->vk_.AllocateCommandBuffers(ctx.device(), &cai, &s->cmd_); e != VK_SUCCESS)
        return vk::error("vkAllocateCommandBuffers", e);
    ctx.setName(VK_OBJECT_TYPE_COMMAND_BUFFER, reinterpret_cast<std::uint64_t>(s->cmd_), "bccray.submit.cmd");
    VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    if (VkResult e = s->vk_.CreateFence(ctx.device(), &fci, nullptr, &s->fence_); e != VK_SUCCESS) {
        s->fence_ = VK_NULL_HANDLE;
        return vk::error("vkCreateFence", e);
    }
    ctx.setName(VK_OBJECT_TYPE_FENCE, reinterpret_cast<std::uint64_t>(s->fence_), "bccray.submit.fence");
    return s;
}

Submitter::~Submitter()
{
    if (!ctx_)
        return;
    VkDevice d = ctx_->device();
    if (fence_)
        vk_.DestroyFence(d, fence_, nullptr);
    if (pool_)
        vk_.DestroyCommandPool(d, pool_, nullptr);
}

Result<void> Submitter::run(const std::function<Result<void>(VkCommandBuffer)>& fill)
{
    if (VkResult e = vk_.ResetCommandBuffer(cmd_, 0); e != VK_SUCCESS)
        return vk::error("vkResetCommandBuffer", e);
    return submitAndWait(vk_, ctx_->device(), ctx_->queue(), cmd_, fence_, fill);
}

} // namespace bccray
