// device.hpp - what every part of the renderer needs of the application's device: its handles,
// the functions resolved through its vkGetInstanceProcAddr, its allocation callbacks and
// properties, and debug names.
#pragma once

#include <cstdint>

#include <bccray/renderer.hpp>

#include "vk_functions.hpp"

namespace bccray {

struct Device
{
    DeviceHandles h{};
    VulkanFunctions vk{};
    const VkAllocationCallbacks* alloc = nullptr;
    VkPhysicalDeviceProperties props{};

    VkDevice device() const { return h.device; }

    template <class T>
    void name(VkObjectType type, T handle, const char* n) const
    {
        if (!h.setObjectName || handle == VK_NULL_HANDLE)
            return;
        VkDebugUtilsObjectNameInfoEXT info{VK_STRUCTURE_TYPE_DEBUG_UTILS_OBJECT_NAME_INFO_EXT};
        info.objectType = type;
        info.objectHandle = reinterpret_cast<std::uint64_t>(handle);
        info.pObjectName = n;
        h.setObjectName(h.device, &info);
    }
};

} // namespace bccray
