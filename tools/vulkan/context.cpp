#include "context.hpp"

#include <charconv>
#include <cstdio>
#include <cstring>

#include "vk_util.hpp"

namespace bccray {

namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

bool hasLayer(const char* name)
{
    std::uint32_t n = 0;
    if (vkEnumerateInstanceLayerProperties(&n, nullptr) != VK_SUCCESS)
        return false;
    std::vector<VkLayerProperties> layers(n);
    if (vkEnumerateInstanceLayerProperties(&n, layers.data()) != VK_SUCCESS)
        return false;
    for (const auto& l : layers)
        if (std::strcmp(l.layerName, name) == 0)
            return true;
    return false;
}

bool hasInstanceExtension(const char* name)
{
    std::uint32_t n = 0;
    if (vkEnumerateInstanceExtensionProperties(nullptr, &n, nullptr) != VK_SUCCESS)
        return false;
    std::vector<VkExtensionProperties> exts(n);
    if (vkEnumerateInstanceExtensionProperties(nullptr, &n, exts.data()) != VK_SUCCESS)
        return false;
    for (const auto& e : exts)
        if (std::strcmp(e.extensionName, name) == 0)
            return true;
    return false;
}

bool hasDeviceExtension(VkPhysicalDevice pd, const char* name)
{
    std::uint32_t n = 0;
    if (vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, nullptr) != VK_SUCCESS)
        return false;
    std::vector<VkExtensionProperties> exts(n);
    if (vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, exts.data()) != VK_SUCCESS)
        return false;
    for (const auto& e : exts)
        if (std::strcmp(e.extensionName, name) == 0)
            return true;
    return false;
}

// A family with compute (and, with a surface, graphics and presentation to it).
int computeFamily(VkPhysicalDevice pd, VkSurfaceKHR surface, std::uint32_t* timestampBits)
{
    if (surface && !hasDeviceExtension(pd, VK_KHR_SWAPCHAIN_EXTENSION_NAME))
        return -1;
    std::uint32_t n = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, nullptr);
    std::vector<VkQueueFamilyProperties> fams(n);
    vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, fams.data());
    for (std::uint32_t i = 0; i < n; ++i) {
        if (!(fams[i].queueFlags & VK_QUEUE_COMPUTE_BIT))
            continue;
        if (surface) {
            VkBool32 present = VK_FALSE;
            if (!(fams[i].queueFlags & VK_QUEUE_GRAPHICS_BIT) ||
                vkGetPhysicalDeviceSurfaceSupportKHR(pd, i, surface, &present) != VK_SUCCESS || !present)
                continue;
        }
        *timestampBits = fams[i].timestampValidBits;
        return int(i);
    }
    return -1;
}

int typeRank(VkPhysicalDeviceType t)
{
    switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;
    default: return 4;
    }
}

} // namespace

VKAPI_ATTR VkBool32 VKAPI_CALL Context::onMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                  VkDebugUtilsMessageTypeFlagsEXT,
                                                  const VkDebugUtilsMessengerCallbackDataEXT* data, void* user)
{
    if (severity < VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT)
        return VK_FALSE;
    auto* self = static_cast<Context*>(user);
    const char* kind = severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT ? "error" : "warning";
    std::string msg = std::string("validation ") + kind + ": " + (data && data->pMessage ? data->pMessage : "?");
    std::fprintf(stderr, "bccray: %s\n", msg.c_str());
    std::lock_guard lock(self->mutex_);
    if (self->log_)
        self->log_->push_back(msg);
    self->messages_.push_back(std::move(msg));
    return VK_FALSE;
}

std::vector<std::string> Context::validationMessages() const
{
    std::lock_guard lock(mutex_);
    return messages_;
}

void Context::setName(VkObjectType type, std::uint64_t handle, const char* name) const
{
    if (!setName_ || handle == 0)
        return;
    VkDebugUtilsObjectNameInfoEXT info{VK_STRUCTURE_TYPE_DEBUG_UTILS_OBJECT_NAME_INFO_EXT};
    info.objectType = type;
    info.objectHandle = handle;
    info.pObjectName = name;
    setName_(device_, &info);
}

Result<std::unique_ptr<Context>> Context::create(const ContextOptions& opts)
{
    std::unique_ptr<Context> ctx(new Context());
    ctx->gipa_ = opts.getInstanceProcAddr;
    ctx->log_ = opts.messageLog;

    std::uint32_t loaderVersion = 0;
    if (vkEnumerateInstanceVersion(&loaderVersion) != VK_SUCCESS || loaderVersion < VK_API_VERSION_1_2)
        return fail(ErrorCode::unsupported, "the Vulkan loader is older than 1.2");

    std::vector<const char*> layers, exts;
    if (opts.validation) {
        if (!hasLayer(kValidationLayer))
            return fail(ErrorCode::unsupported, "--validate needs VK_LAYER_KHRONOS_validation (Debian: vulkan-validationlayers)");
        layers.push_back(kValidationLayer);
    }
    const bool debugUtils = hasInstanceExtension(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    if (opts.validation && !debugUtils)
        return fail(ErrorCode::unsupported, "--validate needs the VK_EXT_debug_utils instance extension");
    if (debugUtils)
        exts.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    for (const std::string& e : opts.instanceExtensions) {
        if (!hasInstanceExtension(e.c_str()))
            return fail(ErrorCode::unsupported, "the Vulkan instance lacks " + e + ", which the window needs");
        exts.push_back(e.c_str());
    }

    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "bccray";
    app.pEngineName = "bccray";
    app.apiVersion = VK_API_VERSION_1_2;

    VkDebugUtilsMessengerCreateInfoEXT dbg{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    dbg.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    dbg.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                      VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    dbg.pfnUserCallback = &Context::onMessage;
    dbg.pUserData = ctx.get();

    VkInstanceCreateInfo ici{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    ici.pApplicationInfo = &app;
    ici.enabledLayerCount = std::uint32_t(layers.size());
    ici.ppEnabledLayerNames = layers.data();
    ici.enabledExtensionCount = std::uint32_t(exts.size());
    ici.ppEnabledExtensionNames = exts.data();
    // Chained so that messages from instance creation itself are caught too.
    ici.pNext = opts.validation ? &dbg : nullptr;
    const VkValidationFeatureEnableEXT syncFeature = VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT;
    VkValidationFeaturesEXT features{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
    features.enabledValidationFeatureCount = 1;
    features.pEnabledValidationFeatures = &syncFeature;
    if (opts.validation && opts.synchronizationValidation) {
        features.pNext = ici.pNext;
        ici.pNext = &features;
    }
    if (VkResult r = vkCreateInstance(&ici, nullptr, &ctx->instance_); r != VK_SUCCESS)
        return r == VK_ERROR_INCOMPATIBLE_DRIVER
                   ? fail(ErrorCode::unsupported, "no Vulkan driver found (Debian: mesa-vulkan-drivers)")
                   : vk::error("vkCreateInstance", r);

    if (opts.validation) {
        auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(ctx->instance_, "vkCreateDebugUtilsMessengerEXT"));
        if (!create || create(ctx->instance_, &dbg, nullptr, &ctx->messenger_) != VK_SUCCESS)
            return fail("cannot create the validation messenger");
    }

    if (opts.createSurface)
        if (VkResult r = opts.createSurface(ctx->instance_, &ctx->surface_); r != VK_SUCCESS)
            return vk::error("creating the window's surface", r);

    std::uint32_t n = 0;
    if (VkResult r = vkEnumeratePhysicalDevices(ctx->instance_, &n, nullptr); r != VK_SUCCESS)
        return vk::error("vkEnumeratePhysicalDevices", r);
    std::vector<VkPhysicalDevice> devices(n);
    if (n)
        vkEnumeratePhysicalDevices(ctx->instance_, &n, devices.data());

    struct Candidate
    {
        VkPhysicalDevice pd;
        VkPhysicalDeviceProperties props;
        int family;
        std::uint32_t tsBits;
        int index;
    };
    std::vector<Candidate> usable;
    std::string seen;
    for (std::uint32_t i = 0; i < n; ++i) {
        Candidate c{devices[i], {}, -1, 0, int(i)};
        vkGetPhysicalDeviceProperties(c.pd, &c.props);
        seen += (seen.empty() ? "" : ", ") + std::to_string(i) + ": " + c.props.deviceName;
        c.family = computeFamily(c.pd, ctx->surface_, &c.tsBits);
        if (c.props.apiVersion >= VK_API_VERSION_1_2 && c.family >= 0)
            usable.push_back(c);
    }
    if (usable.empty())
        return fail(ErrorCode::unsupported, n == 0 ? "no Vulkan device found (Debian: mesa-vulkan-drivers provides lavapipe)"
                           : std::string(ctx->surface_ ? "no Vulkan device with version 1.2, a swapchain and a queue that computes and presents to the window"
                                                       : "no Vulkan device with version 1.2 and a compute queue") +
                                 " (seen: " + seen + ")");

    const Candidate* pick = nullptr;
    if (opts.device.empty()) {
        pick = &usable.front();
        for (const auto& c : usable)
            if (typeRank(c.props.deviceType) < typeRank(pick->props.deviceType))
                pick = &c;
    } else {
        int index = -1;
        const auto* end = opts.device.data() + opts.device.size();
        auto [ptr, ec] = std::from_chars(opts.device.data(), end, index);
        const bool isIndex = ec == std::errc() && ptr == end;
        for (const auto& c : usable)
            if (isIndex ? c.index == index : std::strstr(c.props.deviceName, opts.device.c_str()) != nullptr) {
                pick = &c;
                break;
            }
        if (!pick)
            return fail("no usable Vulkan device matches '" + opts.device + "' (devices: " + seen + ")");
    }
    ctx->phys_ = pick->pd;
    ctx->props_ = pick->props;
    ctx->queueFamily_ = std::uint32_t(pick->family);
    ctx->timestampBits_ = pick->props.limits.timestampComputeAndGraphics ? pick->tsBits : 0;

    const float priority = 1.0f;
    VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    qci.queueFamilyIndex = ctx->queueFamily_;
    qci.queueCount = 1;
    qci.pQueuePriorities = &priority;
    VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    dci.queueCreateInfoCount = 1;
    dci.pQueueCreateInfos = &qci;
    const char* swapchain = VK_KHR_SWAPCHAIN_EXTENSION_NAME;
    if (ctx->surface_) {
        dci.enabledExtensionCount = 1;
        dci.ppEnabledExtensionNames = &swapchain;
    }
    if (VkResult r = vkCreateDevice(ctx->phys_, &dci, nullptr, &ctx->device_); r != VK_SUCCESS)
        return vk::error("vkCreateDevice", r);
    vkGetDeviceQueue(ctx->device_, ctx->queueFamily_, 0, &ctx->queue_);
    if (debugUtils)
        ctx->setName_ = reinterpret_cast<PFN_vkSetDebugUtilsObjectNameEXT>(
            vkGetInstanceProcAddr(ctx->instance_, "vkSetDebugUtilsObjectNameEXT"));
    ctx->setName(VK_OBJECT_TYPE_QUEUE, reinterpret_cast<std::uint64_t>(ctx->queue_), "bccray.queue");
    return ctx;
}

Context::~Context()
{
    if (device_) {
        vkDeviceWaitIdle(device_);
        vkDestroyDevice(device_, nullptr);
    }
    if (surface_)
        vkDestroySurfaceKHR(instance_, surface_, nullptr);
    if (messenger_) {
        auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
        if (destroy)
            destroy(instance_, messenger_, nullptr);
    }
    if (instance_)
        vkDestroyInstance(instance_, nullptr);
}

} // namespace bccray
