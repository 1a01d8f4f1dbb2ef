// vk_functions.hpp - the Vulkan functions bccray calls, resolved once through the application's
// vkGetInstanceProcAddr (DeviceHandles::getInstanceProcAddr) instead of the loader's exports, so
// that volk-style loaders and interposing layers see every call.
#pragma once

#include <vulkan/vulkan.h>

#include <bccray/error.hpp>

namespace bccray {

#define BCCRAY_VK_INSTANCE_FUNCTIONS(X)                                                                     \
    X(GetDeviceProcAddr)                                                                                    \
    X(GetPhysicalDeviceProperties)                                                                          \
    X(GetPhysicalDeviceMemoryProperties)                                                                    \
    X(GetPhysicalDeviceQueueFamilyProperties)                                                               \
    X(GetPhysicalDeviceFormatProperties)

#define BCCRAY_VK_DEVICE_FUNCTIONS(X)                                                                   \
    X(AllocateCommandBuffers)                                                                           \
    X(AllocateDescriptorSets)                                                                           \
    X(AllocateMemory)                                                                                   \
    X(BeginCommandBuffer)                                                                               \
    X(BindBufferMemory)                                                                                 \
    X(BindImageMemory)                                                                                  \
    X(CmdBindDescriptorSets)                                                                            \
    X(CmdBindPipeline)                                                                                  \
    X(CmdCopyBuffer)                                                                                    \
    X(CmdCopyBufferToImage)                                                                             \
    X(CmdDispatch)                                                                                      \
    X(CmdPipelineBarrier)                                                                               \
    X(CmdPushConstants)                                                                                 \
    X(CmdResetQueryPool)                                                                                \
    X(CmdWriteTimestamp)                                                                                \
    X(CreateBuffer)                                                                                     \
    X(CreateBufferView)                                                                                 \
    X(CreateCommandPool)                                                                                \
    X(CreateComputePipelines)                                                                           \
    X(CreateDescriptorPool)                                                                             \
    X(CreateDescriptorSetLayout)                                                                        \
    X(CreateFence)                                                                                      \
    X(CreateImage)                                                                                      \
    X(CreateImageView)                                                                                  \
    X(CreatePipelineCache)                                                                              \
    X(CreatePipelineLayout)                                                                             \
    X(CreateQueryPool)                                                                                  \
    X(CreateSampler)                                                                                    \
    X(CreateShaderModule)                                                                               \
    X(DestroyBuffer)                                                                                    \
    X(DestroyBufferView)                                                                                \
    X(DestroyCommandPool)                                                                               \
    X(DestroyDescriptorPool)                                                                            \
    X(DestroyDescriptorSetLayout)                                                                       \
    X(DestroyFence)                                                                                     \
    X(DestroyImage)                                                                                     \
    X(DestroyImageView)                                                                                 \
    X(DestroyPipeline)                                                                                  \
    X(DestroyPipelineCache)                                                                             \
    X(DestroyPipelineLayout)                                                                            \
    X(DestroyQueryPool)                                                                                 \
    X(DestroySampler)                                                                                   \
    X(DestroyShaderModule)                                                                              \
    X(EndCommandBuffer)                                                                                 \
    X(FreeMemory)                                                                                       \
    X(GetBufferMemoryRequirements)                                                                      \
    X(GetImageMemoryRequirements)                                                                       \
    X(GetPipelineCacheData)                                                                             \
    X(GetQueryPoolResults)                                                                              \
    X(MapMemory)                                                                                        \
    X(QueueSubmit)                                                                                      \
    X(ResetCommandBuffer)                                                                               \
    X(ResetFences)                                                                                      \
    X(UpdateDescriptorSets)                                                                             \
    X(WaitForFences)

// One pointer per function, named without the vk prefix: vk.CreateBuffer(...).
struct VulkanFunctions
{
#define BCCRAY_VK_MEMBER(name) PFN_vk##name name = nullptr;
    BCCRAY_VK_INSTANCE_FUNCTIONS(BCCRAY_VK_MEMBER)
    BCCRAY_VK_DEVICE_FUNCTIONS(BCCRAY_VK_MEMBER)
#undef BCCRAY_VK_MEMBER

    // Resolves every function (gipa null: the loader's); fails naming the first one missing.
    static Result<VulkanFunctions> load(PFN_vkGetInstanceProcAddr gipa, VkInstance instance, VkDevice device);
};

} // namespace bccray
