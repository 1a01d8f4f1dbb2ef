#include "registry.hpp"

#include "device.hpp"

namespace bccray {

void Registry::releaseAll(const Device& d)
{
    const VulkanFunctions& vk = d.vk;
    for (VkObjectType type : {VK_OBJECT_TYPE_DESCRIPTOR_POOL, VK_OBJECT_TYPE_QUERY_POOL, VK_OBJECT_TYPE_BUFFER_VIEW,
                              VK_OBJECT_TYPE_IMAGE_VIEW, VK_OBJECT_TYPE_BUFFER, VK_OBJECT_TYPE_IMAGE,
                              VK_OBJECT_TYPE_DEVICE_MEMORY}) {
        for (auto it = owned_.begin(); it != owned_.end();) {
            if (it->first.first != type) {
                ++it;
                continue;
            }
            const std::uint64_t handle = it->first.second;
            switch (type) {
            case VK_OBJECT_TYPE_DESCRIPTOR_POOL:
                vk.DestroyDescriptorPool(d.device(), reinterpret_cast<VkDescriptorPool>(handle), d.alloc);
                break;
            case VK_OBJECT_TYPE_QUERY_POOL:
                vk.DestroyQueryPool(d.device(), reinterpret_cast<VkQueryPool>(handle), d.alloc);
                break;
            case VK_OBJECT_TYPE_BUFFER_VIEW:
                vk.DestroyBufferView(d.device(), reinterpret_cast<VkBufferView>(handle), d.alloc);
                break;
            case VK_OBJECT_TYPE_IMAGE_VIEW:
                vk.DestroyImageView(d.device(), reinterpret_cast<VkImageView>(handle), d.alloc);
                break;
            case VK_OBJECT_TYPE_BUFFER:
                vk.DestroyBuffer(d.device(), reinterpret_cast<VkBuffer>(handle), d.alloc);
                break;
            case VK_OBJECT_TYPE_IMAGE:
                vk.DestroyImage(d.device(), reinterpret_cast<VkImage>(handle), d.alloc);
                break;
            default:
                vk.FreeMemory(d.device(), reinterpret_cast<VkDeviceMemory>(handle), d.alloc);
                break;
            }
            it = owned_.erase(it);
        }
    }
}

} // namespace bccray
