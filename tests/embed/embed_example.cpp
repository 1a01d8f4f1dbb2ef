// embed_example.cpp - an application that embeds bccray on its own Vulkan objects
// (docs/embedding.md): its instance, device, queue, command buffer, storage image and readback buffer;
// bccray records the render into the application's command buffer between the application's
// barriers. Renders what `bccray render --grid G --res N --size WxH [--interp I]` renders and writes
// it to a PNG. Built by the test suite against the installed package and as a subdirectory
// (tests/CMakeLists.txt, label embed), which compares its image with the command's.
//
//   embed_example OUT.png [cc|bcc] [N] [WxH] [interp]      (bcc 64 512x512, the grid's default)
//
// Environment: BCCRAY_EMBED_VALIDATE=1 enables VK_LAYER_KHRONOS_validation with synchronisation
// validation (exit 3 if it reports a warning or an error); BCCRAY_EMBED_STAGE_UPLOADS=1 sends the
// volume through the recorded staging copies even where device memory is host-visible.
// Exit codes: 0 written, 1 a bccray or Vulkan failure, 2 usage, 3 validation messages.
#include <bccray/bccray.hpp>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

// bccray's engine carries stb_image_write too (its PNG output): this copy stays private.
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

namespace {

int gValidationMessages = 0;

VKAPI_ATTR VkBool32 VKAPI_CALL onMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                         VkDebugUtilsMessageTypeFlagsEXT, const VkDebugUtilsMessengerCallbackDataEXT* data,
                                         void*)
{
    if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
        ++gValidationMessages;
        std::fprintf(stderr, "embed_example: validation: %s\n", data && data->pMessage ? data->pMessage : "?");
    }
    return VK_FALSE;
}

bool envSet(const char* name)
{
    const char* v = std::getenv(name);
    return v && std::strcmp(v, "1") == 0;
}

int fail(const std::string& message)
{
    std::fprintf(stderr, "embed_example: %s\n", message.c_str());
    return 1;
}

std::string vkFailure(const char* call, VkResult r)
{
    return std::string(call) + " failed (VkResult " + std::to_string(int(r)) + ")";
}

// The application's Vulkan objects, released in reverse order of creation.
struct App
{
    VkInstance instance = VK_NULL_HANDLE;
    VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
    VkPhysicalDevice physicalDevice = VK_NULL_HANDLE;
    std::uint32_t family = 0;
    VkDevice device = VK_NULL_HANDLE;
    VkQueue queue = VK_NULL_HANDLE;
    VkCommandPool pool = VK_NULL_HANDLE;
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    VkFence fence = VK_NULL_HANDLE;
    VkImage image = VK_NULL_HANDLE;
    VkDeviceMemory imageMemory = VK_NULL_HANDLE;
    VkImageView view = VK_NULL_HANDLE;
    VkBuffer readback = VK_NULL_HANDLE;
    VkDeviceMemory readbackMemory = VK_NULL_HANDLE;
    bool readbackCoherent = true;
    PFN_vkSetDebugUtilsObjectNameEXT setObjectName = nullptr;

    ~App()
    {
        if (device) {
            vkDeviceWaitIdle(device);
            vkDestroyBuffer(device, readback, nullptr);
            vkFreeMemory(device, readbackMemory, nullptr);
            vkDestroyImageView(device, view, nullptr);
            vkDestroyImage(device, image, nullptr);
            vkFreeMemory(device, imageMemory, nullptr);
            vkDestroyFence(device, fence, nullptr);
            vkDestroyCommandPool(device, pool, nullptr); // frees cmd
            vkDestroyDevice(device, nullptr);
        }
        if (messenger) {
            auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
                vkGetInstanceProcAddr(instance, "vkDestroyDebugUtilsMessengerEXT"));
            if (destroy)
                destroy(instance, messenger, nullptr);
        }
        if (instance)
            vkDestroyInstance(instance, nullptr);
    }
};

// A memory type among `bits` with all of `want`; -1 if none.
int memoryType(VkPhysicalDevice pd, std::uint32_t bits, VkMemoryPropertyFlags want)
{
    VkPhysicalDeviceMemoryProperties mp;
    vkGetPhysicalDeviceMemoryProperties(pd, &mp);
    for (std::uint32_t i = 0; i < mp.memoryTypeCount; ++i)
        if ((bits & (1u << i)) && (mp.memoryTypes[i].propertyFlags & want) == want)
            return int(i);
    return -1;
}

std::string createInstance(App& a, bool validate)
{
    VkApplicationInfo info{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    info.pApplicationName = "bccray_embed_example";
    info.apiVersion = VK_API_VERSION_1_2; // bccray's SPIR-V targets Vulkan 1.2
    const char* layer = "VK_LAYER_KHRONOS_validation";
    const char* ext = VK_EXT_DEBUG_UTILS_EXTENSION_NAME;
    VkDebugUtilsMessengerCreateInfoEXT dbg{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    dbg.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    dbg.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                      VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    dbg.pfnUserCallback = &onMessage;
    const VkValidationFeatureEnableEXT sync = VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT;
    VkValidationFeaturesEXT features{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
    features.pNext = &dbg; // messages from instance creation itself are caught too
    features.enabledValidationFeatureCount = 1;
    features.pEnabledValidationFeatures = &sync;
    VkInstanceCreateInfo ici{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    ici.pApplicationInfo = &info;
    if (validate) {
        ici.pNext = &features;
        ici.enabledLayerCount = 1;
        ici.ppEnabledLayerNames = &layer;
        ici.enabledExtensionCount = 1;
        ici.ppEnabledExtensionNames = &ext;
    }
    if (VkResult r = vkCreateInstance(&ici, nullptr, &a.instance); r != VK_SUCCESS)
        return vkFailure("vkCreateInstance", r);
    if (validate) {
        auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(a.instance, "vkCreateDebugUtilsMessengerEXT"));
        if (!create || create(a.instance, &dbg, nullptr, &a.messenger) != VK_SUCCESS)
            return "cannot create the debug messenger";
        a.setObjectName = reinterpret_cast<PFN_vkSetDebugUtilsObjectNameEXT>(
            vkGetInstanceProcAddr(a.instance, "vkSetDebugUtilsObjectNameEXT"));
    }
    return {};
}

// The first physical device with a compute queue, its device, queue, command buffer and fence.
std::string createDevice(App& a)
{
    std::uint32_t n = 0;
    vkEnumeratePhysicalDevices(a.instance, &n, nullptr);
    std::vector<VkPhysicalDevice> devices(n);
    if (n)
        vkEnumeratePhysicalDevices(a.instance, &n, devices.data());
    for (VkPhysicalDevice pd : devices) {
        std::uint32_t m = 0;
        vkGetPhysicalDeviceQueueFamilyProperties(pd, &m, nullptr);
        std::vector<VkQueueFamilyProperties> families(m);
        vkGetPhysicalDeviceQueueFamilyProperties(pd, &m, families.data());
        for (std::uint32_t i = 0; i < m && !a.physicalDevice; ++i)
            if (families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) {
                a.physicalDevice = pd;
                a.family = i;
            }
        if (a.physicalDevice)
            break;
    }
    if (!a.physicalDevice)
        return "no Vulkan device with a compute queue";
    const float priority = 1.0f;
    VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    qci.queueFamilyIndex = a.family;
    qci.queueCount = 1;
    qci.pQueuePriorities = &priority;
    VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    dci.queueCreateInfoCount = 1;
    dci.pQueueCreateInfos = &qci;
    if (VkResult r = vkCreateDevice(a.physicalDevice, &dci, nullptr, &a.device); r != VK_SUCCESS)
        return vkFailure("vkCreateDevice", r);
    vkGetDeviceQueue(a.device, a.family, 0, &a.queue);
    VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pci.queueFamilyIndex = a.family;
    if (VkResult r = vkCreateCommandPool(a.device, &pci, nullptr, &a.pool); r != VK_SUCCESS)
        return vkFailure("vkCreateCommandPool", r);
    VkCommandBufferAllocateInfo cai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    cai.commandPool = a.pool;
    cai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    cai.commandBufferCount = 1;
    if (VkResult r = vkAllocateCommandBuffers(a.device, &cai, &a.cmd); r != VK_SUCCESS)
        return vkFailure("vkAllocateCommandBuffers", r);
    VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    if (VkResult r = vkCreateFence(a.device, &fci, nullptr, &a.fence); r != VK_SUCCESS)
        return vkFailure("vkCreateFence", r);
    return {};
}

// The target: a device-local RGBA8 storage image and its view, and a host-visible buffer to copy
// it into.
std::string createTarget(App& a, int width, int height)
{
    VkImageCreateInfo ici{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
    ici.imageType = VK_IMAGE_TYPE_2D;
    ici.format = VK_FORMAT_R8G8B8A8_UNORM;
    ici.extent = {std::uint32_t(width), std::uint32_t(height), 1};
    ici.mipLevels = 1;
    ici.arrayLayers = 1;
    ici.samples = VK_SAMPLE_COUNT_1_BIT;
    ici.tiling = VK_IMAGE_TILING_OPTIMAL;
    ici.usage = VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
    ici.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    ici.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    if (VkResult r = vkCreateImage(a.device, &ici, nullptr, &a.image); r != VK_SUCCESS)
        return vkFailure("vkCreateImage", r);
    VkMemoryRequirements req;
    vkGetImageMemoryRequirements(a.device, a.image, &req);
    int type = memoryType(a.physicalDevice, req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    if (type < 0)
        return "no device-local memory for the image";
    VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    mai.allocationSize = req.size;
    mai.memoryTypeIndex = std::uint32_t(type);
    if (VkResult r = vkAllocateMemory(a.device, &mai, nullptr, &a.imageMemory); r != VK_SUCCESS)
        return vkFailure("vkAllocateMemory", r);
    if (VkResult r = vkBindImageMemory(a.device, a.image, a.imageMemory, 0); r != VK_SUCCESS)
        return vkFailure("vkBindImageMemory", r);
    VkImageViewCreateInfo vci{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vci.image = a.image;
    vci.viewType = VK_IMAGE_VIEW_TYPE_2D;
    vci.format = VK_FORMAT_R8G8B8A8_UNORM;
    vci.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    if (VkResult r = vkCreateImageView(a.device, &vci, nullptr, &a.view); r != VK_SUCCESS)
        return vkFailure("vkCreateImageView", r);

    VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bci.size = VkDeviceSize(width) * VkDeviceSize(height) * 4;
    bci.usage = VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    bci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    if (VkResult r = vkCreateBuffer(a.device, &bci, nullptr, &a.readback); r != VK_SUCCESS)
        return vkFailure("vkCreateBuffer", r);
    vkGetBufferMemoryRequirements(a.device, a.readback, &req);
    type = memoryType(a.physicalDevice, req.memoryTypeBits,
                      VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
    if (type < 0) {
        type = memoryType(a.physicalDevice, req.memoryTypeBits, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT);
        a.readbackCoherent = false;
    }
    if (type < 0)
        return "no host-visible memory for the readback buffer";
    mai.allocationSize = req.size;
    mai.memoryTypeIndex = std::uint32_t(type);
    if (VkResult r = vkAllocateMemory(a.device, &mai, nullptr, &a.readbackMemory); r != VK_SUCCESS)
        return vkFailure("vkAllocateMemory", r);
    if (VkResult r = vkBindBufferMemory(a.device, a.readback, a.readbackMemory, 0); r != VK_SUCCESS)
        return vkFailure("vkBindBufferMemory", r);
    return {};
}

void imageBarrier(VkCommandBuffer cmd, VkImage image, VkImageLayout from, VkImageLayout to, VkPipelineStageFlags srcStage,
                  VkAccessFlags srcAccess, VkPipelineStageFlags dstStage, VkAccessFlags dstAccess)
{
    VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
    b.srcAccessMask = srcAccess;
    b.dstAccessMask = dstAccess;
    b.oldLayout = from;
    b.newLayout = to;
    b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    b.image = image;
    b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    vkCmdPipelineBarrier(cmd, srcStage, dstStage, 0, 0, nullptr, 0, nullptr, 1, &b);
}

struct Args
{
    std::string output;
    bccray::Grid grid = bccray::Grid::BCC;
    int n = 64;
    int width = 512, height = 512;
    std::string interp; // empty: the grid's default scheme
};

bool parseArgs(int argc, char** argv, Args& a)
{
    if (argc < 2 || argc > 6)
        return false;
    a.output = argv[1];
    if (argc > 2) {
        if (std::strcmp(argv[2], "cc") == 0)
            a.grid = bccray::Grid::CC;
        else if (std::strcmp(argv[2], "bcc") != 0)
            return false;
    }
    if (argc > 3 && std::sscanf(argv[3], "%d", &a.n) != 1)
        return false;
    char x = 0;
    if (argc > 4 && (std::sscanf(argv[4], "%d%c%d", &a.width, &x, &a.height) != 3 || x != 'x' || a.width < 1 ||
                     a.height < 1 || a.width > 16384 || a.height > 16384))
        return false;
    if (argc > 5)
        a.interp = argv[5];
    return true;
}

// Everything bccray makes is released here, before the App (the device) goes.
int render(App& app, const Args& args)
{
    // The scene of `bccray render --grid G --res N --size WxH`: Marschner-Lobb, the default
    // transfer function, orbit camera and settings.
    auto vol = bccray::synthMarschnerLobb(args.grid, args.n);
    if (!vol)
        return fail(vol.error());
    auto scheme = args.interp.empty() ? bccray::Result<bccray::Scheme>(bccray::defaultScheme(args.grid))
                                      : bccray::findScheme(args.grid, args.interp);
    if (!scheme)
        return fail(scheme.error());
    const bccray::TransferFunction tf = bccray::TransferFunction::defaultPreset();
    bccray::RenderSettings settings;
    settings.width = args.width;
    settings.height = args.height;
    settings.camera = bccray::orbitCamera(*vol, bccray::OrbitView{});
    auto frame = bccray::prepareFrame(*vol, tf, settings, *scheme);
    if (!frame)
        return fail(frame.error());

    bccray::DeviceHandles handles{app.instance, app.physicalDevice, app.device, app.family};
    handles.setObjectName = app.setObjectName;
    bccray::RendererOptions options;
    options.stageUploads = envSet("BCCRAY_EMBED_STAGE_UPLOADS");
    auto created = bccray::Renderer::create(handles, options);
    if (!created)
        return fail(created.error());
    std::unique_ptr<bccray::Renderer> r = std::move(*created);

    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    if (VkResult e = vkBeginCommandBuffer(app.cmd, &begin); e != VK_SUCCESS)
        return fail(vkFailure("vkBeginCommandBuffer", e));
    // The upload's copies (if any) and its barrier to compute-shader reads go first in the
    // command buffer that renders.
    bccray::VolumeUpload upload;
    upload.commands = app.cmd;
    auto gpuVol = r->createVolume(*vol, upload);
    if (!gpuVol)
        return fail(gpuVol.error());
    auto gpuFrame = r->createFrame(*gpuVol, *frame);
    if (!gpuFrame) {
        r->destroyVolume(*gpuVol);
        return fail(gpuFrame.error());
    }
    auto done = [&](int code) {
        vkDeviceWaitIdle(app.device); // nothing of bccray's may be pending when it is destroyed
        r->destroyFrame(*gpuFrame);
        r->destroyVolume(*gpuVol);
        r.reset();
        return code;
    };
    if (auto t = r->setTarget(*gpuFrame, bccray::RenderTarget::image(app.view, VK_FORMAT_R8G8B8A8_UNORM, args.width,
                                                                    args.height));
        !t)
        return done(fail(t.error()));

    // The application's barriers around bccray's render (<bccray/renderer.hpp>, synchronisation).
    imageBarrier(app.cmd, app.image, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_GENERAL, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT,
                 0, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT);
    if (auto e = r->recordRender(app.cmd, *gpuFrame); !e) {
        vkEndCommandBuffer(app.cmd);
        return done(fail(e.error()));
    }
    imageBarrier(app.cmd, app.image, VK_IMAGE_LAYOUT_GENERAL, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                 VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                 VK_ACCESS_TRANSFER_READ_BIT);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {std::uint32_t(args.width), std::uint32_t(args.height), 1};
    vkCmdCopyImageToBuffer(app.cmd, app.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, app.readback, 1, &region);
    VkBufferMemoryBarrier toHost{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER};
    toHost.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    toHost.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    toHost.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    toHost.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    toHost.buffer = app.readback;
    toHost.size = VK_WHOLE_SIZE;
    vkCmdPipelineBarrier(app.cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 0, nullptr, 1, &toHost, 0,
                         nullptr);
    if (VkResult e = vkEndCommandBuffer(app.cmd); e != VK_SUCCESS)
        return done(fail(vkFailure("vkEndCommandBuffer", e)));

    VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &app.cmd;
    if (VkResult e = vkQueueSubmit(app.queue, 1, &submit, app.fence); e != VK_SUCCESS)
        return done(fail(vkFailure("vkQueueSubmit", e)));
    if (VkResult e = vkWaitForFences(app.device, 1, &app.fence, VK_TRUE, UINT64_MAX); e != VK_SUCCESS)
        return done(fail(vkFailure("vkWaitForFences", e)));
    if (auto e = r->finishUpload(*gpuVol); !e) // the upload's command buffer has completed
        return done(fail(e.error()));

    void* mapped = nullptr;
    if (VkResult e = vkMapMemory(app.device, app.readbackMemory, 0, VK_WHOLE_SIZE, 0, &mapped); e != VK_SUCCESS)
        return done(fail(vkFailure("vkMapMemory", e)));
    if (!app.readbackCoherent) {
        VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE};
        range.memory = app.readbackMemory;
        range.size = VK_WHOLE_SIZE;
        vkInvalidateMappedMemoryRanges(app.device, 1, &range);
    }
    // Tightly packed rows from the top: the PNG's order.
    const int written = stbi_write_png(args.output.c_str(), args.width, args.height, 4, mapped, args.width * 4);
    vkUnmapMemory(app.device, app.readbackMemory);
    if (!written)
        return done(fail("cannot write " + args.output));
    return done(0);
}

} // namespace

int main(int argc, char** argv)
{
    Args args;
    if (!parseArgs(argc, argv, args)) {
        std::fprintf(stderr, "usage: embed_example OUT.png [cc|bcc] [N] [WxH] [interp]\n");
        return 2;
    }
    const bool validate = envSet("BCCRAY_EMBED_VALIDATE");
    int code = 0;
    {
        App app;
        std::string e = createInstance(app, validate);
        if (e.empty())
            e = createDevice(app);
        if (e.empty())
            e = createTarget(app, args.width, args.height);
        code = e.empty() ? render(app, args) : fail(e);
    } // the device and instance go here; validation may still report on their destruction
    if (validate && gValidationMessages > 0) {
        std::fprintf(stderr, "embed_example: %d validation message(s)\n", gValidationMessages);
        return 3;
    }
    return code;
}
