// vk_util.hpp - Vulkan results as bccray errors (the one place VkResult maps to ErrorCode).
#pragma once

#include <string>

#include <vulkan/vulkan.h>

#include <bccray/error.hpp>

namespace bccray::vk {

const char* resultName(VkResult r);

// "what: VK_ERROR_..." for an error message.
std::string describe(const char* what, VkResult r);

// VK_ERROR_OUT_OF_DEVICE_MEMORY -> out_of_device_memory, VK_ERROR_DEVICE_LOST -> device_lost, ...
ErrorCode errorCode(VkResult r);

// The error of a failed call: its code, the VkResult and describe(what, r).
Error error(const char* what, VkResult r);
inline Error error(const std::string& what, VkResult r)
{
    return error(what.c_str(), r);
}

} // namespace bccray::vk
