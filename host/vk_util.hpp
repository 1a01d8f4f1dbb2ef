// vk_util.hpp - small helpers for Vulkan results and debug names.
#pragma once

#include <string>

#include <vulkan/vulkan.h>

#include "vk_functions.hpp"

namespace bccray::vk {

const char* resultName(VkResult r);

// "what: VK_ERROR_..." for an error message.
std::string describe(const char* what, VkResult r);

} // namespace bccray::vk
