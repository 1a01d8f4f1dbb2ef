// submit_wait.hpp - the one submit-and-wait helper: the renderer's upload helper
// (VolumeUpload::queue) and the tools' Submitter (tools/vulkan/submit.hpp) both run through it.
#pragma once

#include <functional>

#include <vulkan/vulkan.h>

#include <bccray/error.hpp>

#include "vk_functions.hpp"

namespace bccray {

// Begins `cmd` (one-time submit), records with `fill` (its error ends the command buffer and
// submits nothing), ends it, resets `fence`, submits on `queue` and waits for the fence.
Result<void> submitAndWait(const VulkanFunctions& vk, VkDevice device, VkQueue queue, VkCommandBuffer cmd,
                           VkFence fence, const std::function<Result<void>(VkCommandBuffer)>& fill);

} // namespace bccray
