#include "vk_util.hpp"

#include "vk_functions.hpp"

namespace bccray::vk {

const char* resultName(VkResult r)
{
    switch (r) {
#define BCC_CASE(x) case x: return #x;
        BCC_CASE(VK_SUCCESS)
        BCC_CASE(VK_NOT_READY)
        BCC_CASE(VK_TIMEOUT)
        BCC_CASE(VK_INCOMPLETE)
        BCC_CASE(VK_ERROR_OUT_OF_HOST_MEMORY)
        BCC_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY)
        BCC_CASE(VK_ERROR_INITIALIZATION_FAILED)
        BCC_CASE(VK_ERROR_DEVICE_LOST)
        BCC_CASE(VK_ERROR_MEMORY_MAP_FAILED)
        BCC_CASE(VK_ERROR_LAYER_NOT_PRESENT)
        BCC_CASE(VK_ERROR_EXTENSION_NOT_PRESENT)
        BCC_CASE(VK_ERROR_FEATURE_NOT_PRESENT)
        BCC_CASE(VK_ERROR_INCOMPATIBLE_DRIVER)
        BCC_CASE(VK_ERROR_TOO_MANY_OBJECTS)
        BCC_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED)
        BCC_CASE(VK_ERROR_FRAGMENTED_POOL)
        BCC_CASE(VK_ERROR_OUT_OF_POOL_MEMORY)
        BCC_CASE(VK_ERROR_INVALID_SHADER_NV)
        BCC_CASE(VK_ERROR_UNKNOWN)
#undef BCC_CASE
    default: return "VK_ERROR_(unlisted)";
    }
}

std::string describe(const char* what, VkResult r)
{
    return std::string(what) + " failed: " + resultName(r);
}

ErrorCode errorCode(VkResult r)
{
    switch (r) {
    case VK_ERROR_OUT_OF_HOST_MEMORY: return ErrorCode::out_of_host_memory;
    case VK_ERROR_OUT_OF_DEVICE_MEMORY:
    case VK_ERROR_OUT_OF_POOL_MEMORY:
    case VK_ERROR_FRAGMENTED_POOL:
    case VK_ERROR_TOO_MANY_OBJECTS: return ErrorCode::out_of_device_memory;
    case VK_ERROR_DEVICE_LOST: return ErrorCode::device_lost;
    case VK_NOT_READY:
    case VK_TIMEOUT: return ErrorCode::not_ready;
    case VK_ERROR_FEATURE_NOT_PRESENT:
    case VK_ERROR_FORMAT_NOT_SUPPORTED:
    case VK_ERROR_EXTENSION_NOT_PRESENT:
    case VK_ERROR_LAYER_NOT_PRESENT:
    case VK_ERROR_INCOMPATIBLE_DRIVER: return ErrorCode::unsupported;
    default: return ErrorCode::vulkan_error;
    }
}

Error error(const char* what, VkResult r)
{
    return Error{errorCode(r), std::int32_t(r), describe(what, r)};
}

} // namespace bccray::vk

namespace bccray {

Result<VulkanFunctions> VulkanFunctions::load(PFN_vkGetInstanceProcAddr gipa, VkInstance instance, VkDevice device)
{
    VulkanFunctions f;
    if (!gipa)
        gipa = vkGetInstanceProcAddr;
#define BCCRAY_VK_LOAD_INSTANCE(name)                                                                       \
    f.name = reinterpret_cast<PFN_vk##name>(gipa(instance, "vk" #name));                                  \
    if (!f.name)                                                                                            \
        return fail(ErrorCode::unsupported, "the Vulkan function vk" #name " is not available");
    BCCRAY_VK_INSTANCE_FUNCTIONS(BCCRAY_VK_LOAD_INSTANCE)
#undef BCCRAY_VK_LOAD_INSTANCE
#define BCCRAY_VK_LOAD_DEVICE(name)                                                                         \
    f.name = reinterpret_cast<PFN_vk##name>(f.GetDeviceProcAddr(device, "vk" #name));                     \
    if (!f.name)                                                                                            \
        return fail(ErrorCode::unsupported, "the Vulkan function vk" #name " is not available");
    BCCRAY_VK_DEVICE_FUNCTIONS(BCCRAY_VK_LOAD_DEVICE)
#undef BCCRAY_VK_LOAD_DEVICE
    return f;
}

} // namespace bccray
