#include "submit.hpp"

#include <cstdint>

#include "vk_util.hpp"

namespace bccray {

Result<std::unique_ptr<Submitter>> Submitter::create(const Context& ctx)
{
    std::unique_ptr<Submitter> s(new Submitter());
    auto fns = VulkanFunctions::load(ctx.getInstanceProcAddr(), ctx.instance(), ctx.device());
    if (!fns)
        return fail(fns.error());
    s->ctx_ = &ctx;
    s->vk_ = *fns;
    VkCommandPoolCreateInfo cpi{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    cpi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    cpi.queueFamilyIndex = ctx.queueFamily();
    if (VkResult e = s->vk_.CreateCommandPool(ctx.device(), &cpi, nullptr, &s->pool_); e != VK_SUCCESS) {
        s->pool_ = VK_NULL_HANDLE; // a failed create leaves the handle undefined
        return fail(vk::describe("vkCreateCommandPool", e));
    }
    ctx.setName(VK_OBJECT_TYPE_COMMAND_POOL, reinterpret_cast<std::uint64_t>(s->pool_), "bccray.submit.pool");
    VkCommandBufferAllocateInfo cai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    cai.commandPool = s->pool_;
    cai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    cai.commandBufferCount = 1;
    if (VkResult e = s->vk_.AllocateCommandBuffers(ctx.device(), &cai, &s->cmd_); e != VK_SUCCESS)
        return fail(vk::describe("vkAllocateCommandBuffers", e));
    ctx.setName(VK_OBJECT_TYPE_COMMAND_BUFFER, reinterpret_cast<std::uint64_t>(s->cmd_), "bccray.submit.cmd");
    VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    if (VkResult e = s->vk_.CreateFence(ctx.device(), &fci, nullptr, &s->fence_); e != VK_SUCCESS) {
        s->fence_ = VK_NULL_HANDLE;
        return fail(vk::describe("vkCreateFence", e));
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

Result<void> Submitter::run(const std::function<void(VkCommandBuffer)>& fill)
{
    VkDevice d = ctx_->device();
    if (VkResult e = vk_.ResetCommandBuffer(cmd_, 0); e != VK_SUCCESS)
        return fail(vk::describe("vkResetCommandBuffer", e));
    VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    if (VkResult e = vk_.BeginCommandBuffer(cmd_, &bi); e != VK_SUCCESS)
        return fail(vk::describe("vkBeginCommandBuffer", e));
    fill(cmd_);
    if (VkResult e = vk_.EndCommandBuffer(cmd_); e != VK_SUCCESS)
        return fail(vk::describe("vkEndCommandBuffer", e));
    VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    si.commandBufferCount = 1;
    si.pCommandBuffers = &cmd_;
    if (VkResult e = vk_.ResetFences(d, 1, &fence_); e != VK_SUCCESS)
        return fail(vk::describe("vkResetFences", e));
    if (VkResult e = vk_.QueueSubmit(ctx_->queue(), 1, &si, fence_); e != VK_SUCCESS)
        return fail(vk::describe("vkQueueSubmit", e));
    if (VkResult e = vk_.WaitForFences(d, 1, &fence_, VK_TRUE, UINT64_MAX); e != VK_SUCCESS)
        return fail(vk::describe("vkWaitForFences", e));
    return {};
}

} // namespace bccray
