// context.hpp - a Vulkan instance, device and queue owned by bccray, for the `bccray` command and
// the tests: headless, or with a window's surface for `bccray view`. (An embedding application
// brings its own and uses Renderer.)
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "result.hpp"

namespace bccray {

struct ContextOptions
{
    bool validation = false;   // enable VK_LAYER_KHRONOS_validation and count its messages
    bool synchronizationValidation = false; // with validation: also check barriers (slower)
    std::string device;        // "" (best available), an index, or a name substring
    // Where the renderer and the submit layer get their device functions (null: the loader).
    // Tests interpose on it to inject failures (out of memory, device lost).
    PFN_vkGetInstanceProcAddr getInstanceProcAddr = nullptr;
    // With validation: every message is appended here too, also those that arrive while the
    // context is destroyed (the layer reports objects left alive at vkDestroyDevice).
    std::shared_ptr<std::vector<std::string>> messageLog;
    // A window (the viewer): the instance gets these extensions (the platform's surface
    // extensions), createSurface makes the surface once the instance exists, and the device gets
    // VK_KHR_swapchain and a queue family that also presents to the surface and has graphics
    // (blits, the panel). The context destroys the surface before the instance.
    std::vector<std::string> instanceExtensions;
    std::function<VkResult(VkInstance, VkSurfaceKHR*)> createSurface;
};

class Context
{
public:
    static Result<std::unique_ptr<Context>> create(const ContextOptions& opts);
    ~Context();
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;

    VkInstance instance() const { return instance_; }
    VkPhysicalDevice physicalDevice() const { return phys_; }
    VkDevice device() const { return device_; }
    VkQueue queue() const { return queue_; }
    std::uint32_t queueFamily() const { return queueFamily_; }
    const VkPhysicalDeviceProperties& properties() const { return props_; }
    std::string deviceName() const { return props_.deviceName; }
    bool timestampsSupported() const { return timestampBits_ > 0; }
    PFN_vkGetInstanceProcAddr getInstanceProcAddr() const { return gipa_; }
    VkSurfaceKHR surface() const { return surface_; } // null without ContextOptions::createSurface

    // Validation-layer messages of severity warning or error seen so far.
    std::vector<std::string> validationMessages() const;

    // Names a Vulkan object for debuggers and validation messages (no-op without debug utils).
    void setName(VkObjectType type, std::uint64_t handle, const char* name) const;
    PFN_vkSetDebugUtilsObjectNameEXT nameFunction() const { return setName_; }

private:
    Context() = default;
    static VKAPI_ATTR VkBool32 VKAPI_CALL onMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                    VkDebugUtilsMessageTypeFlagsEXT types,
                                                    const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                    void* user);

    VkInstance instance_ = VK_NULL_HANDLE;
    VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
    VkSurfaceKHR surface_ = VK_NULL_HANDLE;
    VkPhysicalDevice phys_ = VK_NULL_HANDLE;
    VkDevice device_ = VK_NULL_HANDLE;
    VkQueue queue_ = VK_NULL_HANDLE;
    std::uint32_t queueFamily_ = 0;
    std::uint32_t timestampBits_ = 0;
    VkPhysicalDeviceProperties props_{};
    PFN_vkSetDebugUtilsObjectNameEXT setName_ = nullptr;
    PFN_vkGetInstanceProcAddr gipa_ = nullptr;
    std::shared_ptr<std::vector<std::string>> log_;
    mutable std::mutex mutex_;
    std::vector<std::string> messages_;
};

} // namespace bccray
