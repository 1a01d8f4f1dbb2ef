#include "submit_wait.hpp"

#include <cstdint>

#include "vk_util.hpp"

namespace bccray {

Result<void> submitAndWait(const VulkanFunctions& vk, VkDevice device, VkQueue queue, VkCommandBuffer cmd,
                           VkFence fence, const std::function<Result<void>(VkCommandBuffer)>& fill)
{
    VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    if (VkResult e = vk.BeginCommandBuffer(cmd, &bi); e != VK_SUCCESS)
        return vk::error("vkBeginCommandBuffer", e);
    Result<void> recorded = fill(cmd);
    if (VkResult e = vk.EndCommandBuffer(cmd); e != VK_SUCCESS)
        return vk::error("vkEndCommandBuffer", e);
    if (!recorded)
        return recorded;
    VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    si.commandBufferCount = 1;
    si.pCommandBuffers = &cmd;
    if (VkResult e = vk.ResetFences(device, 1, &fence); e != VK_SUCCESS)
        return vk::error("vkResetFences", e);
    if (VkResult e = vk.QueueSubmit(queue, 1, &si, fence); e != VK_SUCCESS)
        return vk::error("vkQueueSubmit", e);
    if (VkResult e = vk.WaitForFences(device, 1, &fence, VK_TRUE, UINT64_MAX); e != VK_SUCCESS)
        return vk::error("vkWaitForFences", e);
    return {};
}

} // namespace bccray
