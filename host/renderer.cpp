#include "renderer.hpp"

#include <algorithm>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <exception>
#include <functional>
#include <new>
#include <vector>

#include <unistd.h>

#include "spirv.hpp"
#include "vk_util.hpp"

namespace bccray {

namespace {

// params, volume brick 0, transfer function, pixels, counts, macrocells (then bricks 1..)
constexpr std::uint32_t kRaycastBindings = 6;
constexpr std::uint32_t kProbeBindings = 4; // params, volume brick 0, points, values (then bricks 1..)
constexpr std::uint32_t kMaxBindings = kRaycastBindings + BCC_MAX_BRICKS - 1;
// The volume is uniform texel buffers (R8/R16/R32_UINT) in both kernels: texelFetch is faster than a
// storage-buffer load on lavapipe, and maxTexelBufferElements (2^27 there) exceeds
// maxStorageBufferRange (128 MiB).
constexpr std::uint32_t kVolumeBinding = 1;

bool isBrickBinding(std::uint32_t binding, std::uint32_t bricksFrom)
{
    return binding == kVolumeBinding || binding >= bricksFrom;
}
constexpr std::uint32_t kGroupSize = 8;       // local_size_x/y of shaders/raycast.comp and target.comp
constexpr std::uint32_t kProbeGroupSize = 64; // local_size_x of shaders/probe.comp

// -DBCC_TARGET_FORMAT of shaders/target.comp for a storage-image format, -1 if none.
int targetFormatIndex(VkFormat f)
{
    switch (f) {
    case VK_FORMAT_R8G8B8A8_UNORM: return 0;
    case VK_FORMAT_R16G16B16A16_SFLOAT: return 1;
    case VK_FORMAT_R32G32B32A32_SFLOAT: return 2;
    default: return -1;
    }
}

// No exception leaves the API: what the standard library throws inside (allocation failure)
// becomes an error.
template <class F>
auto guarded(const char* what, F&& f) noexcept -> decltype(f())
{
    try {
        return f();
    } catch (const std::bad_alloc&) {
        return Error{std::string(what) + ": out of host memory"};
    } catch (const std::exception& e) {
        return Error{std::string(what) + ": " + e.what()};
    } catch (...) {
        return Error{std::string(what) + ": unexpected exception"};
    }
}

// Compute-shader writes -> host reads: the exit barrier of every recorded dispatch.
void recordHostReadBarrier(const VulkanFunctions& vk, VkCommandBuffer cmd, VkPipelineStageFlags srcStages,
                                  VkAccessFlags srcAccess)
{
    VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    mb.srcAccessMask = srcAccess;
    mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vk.CmdPipelineBarrier(cmd, srcStages, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
}

} // namespace

template <class T>
void Renderer::name(VkObjectType type, T handle, const char* n) const
{
    if (!h_.setObjectName || handle == VK_NULL_HANDLE)
        return;
    VkDebugUtilsObjectNameInfoEXT info{VK_STRUCTURE_TYPE_DEBUG_UTILS_OBJECT_NAME_INFO_EXT};
    info.objectType = type;
    info.objectHandle = reinterpret_cast<std::uint64_t>(handle);
    info.pObjectName = n;
    h_.setObjectName(h_.device, &info);
}

template <class T>
void Renderer::own(std::uint64_t owner, VkObjectType type, T handle)
{
    if (handle != VK_NULL_HANDLE)
        owned_[{type, reinterpret_cast<std::uint64_t>(handle)}] = owner;
}

template <class T>
bool Renderer::disown(std::uint64_t owner, VkObjectType type, T handle)
{
    // A stale copy of a handle whose value the driver has since given to another object does not
    // match that object's owner.
    if (handle == VK_NULL_HANDLE)
        return false;
    auto it = owned_.find({type, reinterpret_cast<std::uint64_t>(handle)});
    if (it == owned_.end() || it->second != owner)
        return false;
    owned_.erase(it);
    return true;
}

Result<std::unique_ptr<Renderer>> Renderer::create(const DeviceHandles& handles, const RendererOptions& options)
{
    return guarded("creating the renderer", [&]() -> Result<std::unique_ptr<Renderer>> {
        if (!handles.instance || !handles.physicalDevice || !handles.device)
            return fail("renderer needs an instance, a physical device and a device");
        std::unique_ptr<Renderer> r(new Renderer());
        if (auto e = r->init(handles, options); !e)
            return fail(e.error()); // the destructor releases what init made
        return r;
    });
}

Result<void> Renderer::init(const DeviceHandles& handles, const RendererOptions& options)
{
    auto fns = VulkanFunctions::load(handles.getInstanceProcAddr, handles.instance, handles.device);
    if (!fns)
        return fail(fns.error());
    vk_ = *fns;
    h_ = handles;
    alloc_ = handles.allocator;
    options_ = options;
    vk_.GetPhysicalDeviceProperties(handles.physicalDevice, &props_);
    vk_.GetPhysicalDeviceMemoryProperties(handles.physicalDevice, &mem_);
    if (props_.apiVersion < VK_API_VERSION_1_2)
        return fail("bccray needs a Vulkan 1.2 device; " + std::string(props_.deviceName) + " is Vulkan " +
                    std::to_string(VK_API_VERSION_MAJOR(props_.apiVersion)) + "." +
                    std::to_string(VK_API_VERSION_MINOR(props_.apiVersion)));
    {
        std::uint32_t n = 0;
        vk_.GetPhysicalDeviceQueueFamilyProperties(handles.physicalDevice, &n, nullptr);
        std::vector<VkQueueFamilyProperties> fams(n);
        vk_.GetPhysicalDeviceQueueFamilyProperties(handles.physicalDevice, &n, fams.data());
        if (handles.queueFamily >= n)
            return fail("queue family " + std::to_string(handles.queueFamily) + " does not exist on this device");
        if (!(fams[handles.queueFamily].queueFlags & VK_QUEUE_COMPUTE_BIT))
            return fail("queue family " + std::to_string(handles.queueFamily) + " has no compute queues");
        timestampBits_ = fams[handles.queueFamily].timestampValidBits;
    }

    // Memory. Device: volumes and the frames' inputs, in the largest device-local heap (not a
    // small BAR window), written directly where that memory is host-visible too (lavapipe,
    // integrated GPUs, resizable BAR), else through staging copies. Upload: the staging
    // buffers, host-visible coherent, preferably not device-local. Readback: what the host reads
    // (pixels, counts, probes), host-visible coherent, preferably cached.
    const VkMemoryPropertyFlags host = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    const VkMemoryPropertyFlags local = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
    int largestHeap = -1;
    for (std::uint32_t i = 0; i < mem_.memoryHeapCount; ++i)
        if ((mem_.memoryHeaps[i].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) &&
            (largestHeap < 0 || mem_.memoryHeaps[i].size > mem_.memoryHeaps[largestHeap].size))
            largestHeap = int(i);
    int device = -1, upload = -1, readback = -1;
    auto flagsOf = [&](int t) { return mem_.memoryTypes[t].propertyFlags; };
    for (std::uint32_t i = 0; i < mem_.memoryTypeCount; ++i) {
        const VkMemoryPropertyFlags f = mem_.memoryTypes[i].propertyFlags;
        const int t = int(i);
        if ((f & local) && int(mem_.memoryTypes[i].heapIndex) == largestHeap &&
            (device < 0 || ((f & host) == host && (flagsOf(device) & host) != host)))
            device = t;
        if ((f & host) != host)
            continue;
        if (upload < 0 || (!(f & local) && (flagsOf(upload) & local)))
            upload = t;
        if (readback < 0 || ((f & VK_MEMORY_PROPERTY_HOST_CACHED_BIT) &&
                             !(flagsOf(readback) & VK_MEMORY_PROPERTY_HOST_CACHED_BIT)))
            readback = t;
    }
    if (upload < 0)
        return fail("the device has no host-visible coherent memory type");
    uploadType_ = std::uint32_t(upload);
    readbackType_ = std::uint32_t(readback);
    deviceType_ = device < 0 ? uploadType_ : std::uint32_t(device);
    stageVolumes_ = options.stageUploads || (flagsOf(int(deviceType_)) & host) != host;

    raycast_.name = "raycast";
    raycast_.bindings = kRaycastBindings;
    raycast_.spirv = &raycastSpirv;
    probe_.name = "probe";
    probe_.bindings = kProbeBindings;
    probe_.spirv = [](int scheme, int) { return probeSpirv(scheme); };
    if (auto e = createKernel(raycast_); !e)
        return fail(e.error());
    if (auto e = createKernel(probe_); !e)
        return fail(e.error());

    // The target pass: the pixels buffer and a storage image; the extent as a push constant.
    {
        VkDescriptorSetLayoutBinding b[2]{};
        b[0] = {0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
        b[1] = {1, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
        VkDescriptorSetLayoutCreateInfo dsl{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
        dsl.bindingCount = 2;
        dsl.pBindings = b;
        if (VkResult e = vk_.CreateDescriptorSetLayout(h_.device, &dsl, alloc_, &targetSetLayout_); e != VK_SUCCESS) {
            targetSetLayout_ = VK_NULL_HANDLE; // a failed create leaves the handle undefined
            return fail(vk::describe("vkCreateDescriptorSetLayout", e));
        }
        name(VK_OBJECT_TYPE_DESCRIPTOR_SET_LAYOUT, targetSetLayout_, "bccray.target.setLayout");
        const VkPushConstantRange range{VK_SHADER_STAGE_COMPUTE_BIT, 0, 2 * sizeof(std::int32_t)};
        VkPipelineLayoutCreateInfo pl{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
        pl.setLayoutCount = 1;
        pl.pSetLayouts = &targetSetLayout_;
        pl.pushConstantRangeCount = 1;
        pl.pPushConstantRanges = &range;
        if (VkResult e = vk_.CreatePipelineLayout(h_.device, &pl, alloc_, &targetLayout_); e != VK_SUCCESS) {
            targetLayout_ = VK_NULL_HANDLE;
            return fail(vk::describe("vkCreatePipelineLayout", e));
        }
        name(VK_OBJECT_TYPE_PIPELINE_LAYOUT, targetLayout_, "bccray.target.layout");
    }

    // Pipeline cache: the driver checks the header (vendor, device, cache UUID) and ignores data
    // from another driver or version, so a stale file costs nothing but a rebuild.
    std::vector<char> data;
    if (!options.pipelineCacheDir.empty()) {
        char file[64];
        std::snprintf(file, sizeof(file), "/pipelines-%04x-%04x.bin", props_.vendorID, props_.deviceID);
        cachePath_ = options.pipelineCacheDir + file;
        if (std::FILE* f = std::fopen(cachePath_.c_str(), "rb")) {
            char buf[1 << 16];
            for (std::size_t n; (n = std::fread(buf, 1, sizeof(buf), f)) > 0;)
                data.insert(data.end(), buf, buf + n);
            std::fclose(f);
        }
    }
    VkPipelineCacheCreateInfo pci{VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO};
    // A header that does not match this device is dropped here rather than handed to the driver.
    if (data.size() >= 16 + VK_UUID_SIZE) {
        std::uint32_t head[4];
        std::memcpy(head, data.data(), sizeof(head));
        if (head[1] == VK_PIPELINE_CACHE_HEADER_VERSION_ONE && head[2] == props_.vendorID &&
            head[3] == props_.deviceID && std::memcmp(data.data() + 16, props_.pipelineCacheUUID, VK_UUID_SIZE) == 0) {
            pci.initialDataSize = data.size();
            pci.pInitialData = data.data();
        }
    }
    if (VkResult e = vk_.CreatePipelineCache(h_.device, &pci, alloc_, &cache_); e != VK_SUCCESS) {
        cache_ = VK_NULL_HANDLE;
        return fail(vk::describe("vkCreatePipelineCache", e));
    }
    name(VK_OBJECT_TYPE_PIPELINE_CACHE, cache_, "bccray.pipelineCache");
    return {};
}

void Renderer::savePipelineCache()
{
    if (cachePath_.empty() || !cache_)
        return;
    std::size_t size = 0;
    if (vk_.GetPipelineCacheData(h_.device, cache_, &size, nullptr) != VK_SUCCESS || size == 0)
        return;
    std::vector<char> data(size);
    if (vk_.GetPipelineCacheData(h_.device, cache_, &size, data.data()) != VK_SUCCESS)
        return;
    // A cache is an optimisation: failing to write it is not an error. Written under a temporary
    // name and renamed, so that a concurrent run never reads half a file.
    const std::string tmp = cachePath_ + ".tmp" + std::to_string(::getpid()) + "-" +
                            std::to_string(reinterpret_cast<std::uintptr_t>(this));
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f)
        return;
    const bool ok = std::fwrite(data.data(), 1, size, f) == size;
    if (std::fclose(f) != 0 || !ok || std::rename(tmp.c_str(), cachePath_.c_str()) != 0)
        std::remove(tmp.c_str());
}

Result<void> Renderer::createKernel(Kernel& k)
{
    VkDescriptorSetLayoutBinding b[kMaxBindings]{};
    for (std::uint32_t i = 0; i < k.totalBindings(); ++i) {
        b[i].binding = i;
        b[i].descriptorType = isBrickBinding(i, k.bindings) ? VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER
                                                             : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        b[i].descriptorCount = 1;
        b[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    }
    VkDescriptorSetLayoutCreateInfo dsl{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    dsl.bindingCount = k.totalBindings();
    dsl.pBindings = b;
    if (VkResult e = vk_.CreateDescriptorSetLayout(h_.device, &dsl, alloc_, &k.setLayout); e != VK_SUCCESS) {
        k.setLayout = VK_NULL_HANDLE;
        return fail(vk::describe("vkCreateDescriptorSetLayout", e));
    }
    name(VK_OBJECT_TYPE_DESCRIPTOR_SET_LAYOUT, k.setLayout, (std::string("bccray.") + k.name + ".setLayout").c_str());
    VkPipelineLayoutCreateInfo pl{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    pl.setLayoutCount = 1;
    pl.pSetLayouts = &k.setLayout;
    if (VkResult e = vk_.CreatePipelineLayout(h_.device, &pl, alloc_, &k.layout); e != VK_SUCCESS) {
        k.layout = VK_NULL_HANDLE;
        return fail(vk::describe("vkCreatePipelineLayout", e));
    }
    name(VK_OBJECT_TYPE_PIPELINE_LAYOUT, k.layout, (std::string("bccray.") + k.name + ".layout").c_str());
    return {};
}

void Renderer::destroyKernel(Kernel& k)
{
    for (auto& entry : k.pipelines)
        vk_.DestroyPipeline(h_.device, entry.second, alloc_);
    if (k.layout)
        vk_.DestroyPipelineLayout(h_.device, k.layout, alloc_);
    if (k.setLayout)
        vk_.DestroyDescriptorSetLayout(h_.device, k.setLayout, alloc_);
    k = Kernel{};
}

std::uint32_t Renderer::Variant::key() const
{
    return std::uint32_t(adaptive) | std::uint32_t(stackAxis) << 1 | std::uint32_t(fetchBound) << 3 |
           std::uint32_t(voxelType) << 4 | std::uint32_t(mode) << 6 | std::uint32_t(shading) << 8 |
           std::uint32_t(preclass) << 9 | std::uint32_t(jitter) << 10 | std::uint32_t(skip) << 11 |
           std::uint32_t(bricks - 1) << 12 | std::uint32_t(brickShift) << 15;
}

int Renderer::Variant::featureSet() const
{
    if (mode == BCC_MODE_DVR)
        return (shading ? 1 : 0) + (preclass ? 2 : 0);
    if (preclass)
        return -1;
    if (mode == BCC_MODE_MIP)
        return shading ? -1 : 4;
    return shading ? 6 : 5;
}

Renderer::Variant Renderer::variantOf(const GpuVolume& vol, const Frame& frame)
{
    const sh::RenderParams& P = frame.params;
    Variant v;
    v.adaptive = P.sampling.x > 0.0f;
    v.stackAxis = P.shear.x;
    v.fetchBound = frame.fetchBound;
    v.voxelType = P.features.w;
    v.mode = P.features.x;
    v.shading = P.features.y != 0;
    v.preclass = P.features.z != 0;
    v.jitter = P.jitter.x != 0;
    v.skip = P.macro.w > 0;
    v.bricks = vol.brickCount;
    v.brickShift = vol.brickShift;
    return v;
}

Result<VkPipeline> Renderer::kernelPipeline(Kernel& k, Scheme scheme, const Variant& variant)
{
    const int s = int(scheme);
    if (s < 0 || s >= kSchemeCount || variant.stackAxis < 0 || variant.stackAxis > 2 || variant.voxelType < 0 ||
        variant.voxelType > BCC_VOXEL_FLOAT32 || variant.mode < 0 || variant.mode > BCC_MODE_ISO ||
        variant.bricks < 1 || variant.bricks > BCC_MAX_BRICKS || variant.brickShift < 0 || variant.brickShift > 30)
        return fail("unknown scheme " + std::to_string(s) + " or pipeline variant");
    const auto slotKey = std::make_pair(s, variant.key());
    if (auto it = k.pipelines.find(slotKey); it != k.pipelines.end())
        return it->second;
    // Created on first use: a run pays only for the schemes and features it uses.
    const auto code = k.spirv(s, variant.featureSet());
    if (code.empty())
        return fail("no SPIR-V embedded for scheme " + std::to_string(s) + " with these features");
    // constant_id i is constants[i] (ids a kernel does not declare are ignored).
    // Ids 4..6 are compile-time feature sets now; their entries are ignored.
    constexpr std::uint32_t kConstants = 11;
    const std::int32_t constants[kConstants] = {variant.adaptive ? 1 : 0, variant.stackAxis,
                                                variant.fetchBound ? 1 : 0, variant.voxelType, variant.mode,
                                                variant.shading ? 1 : 0, variant.preclass ? 1 : 0,
                                                variant.jitter ? 1 : 0, variant.skip ? 1 : 0,
                                                variant.bricks, variant.brickShift};
    VkSpecializationMapEntry entries[kConstants];
    for (std::uint32_t i = 0; i < kConstants; ++i)
        entries[i] = {i, std::uint32_t(i * sizeof(std::int32_t)), sizeof(std::int32_t)};
    VkSpecializationInfo spec{};
    spec.mapEntryCount = kConstants;
    spec.pMapEntries = entries;
    spec.dataSize = sizeof(constants);
    spec.pData = constants;
    auto made = createComputePipeline(code, k.layout, &spec);
    if (!made)
        return made;
    const VkPipeline pipe = *made;
    k.pipelines.emplace(slotKey, pipe);
    static constexpr const char* kVoxelNames[] = {"uint8", "uint16", "int16", "float32"};
    static constexpr const char* kModeNames[] = {"dvr", "mip", "iso"};
    const std::string n = std::string("bccray.") + k.name + "." + std::string(gridName(schemeGrid(scheme))) + "." +
                          std::string(interpName(scheme)) + "." + kVoxelNames[variant.voxelType] + "." +
                          kModeNames[variant.mode] + ".axis" + std::to_string(variant.stackAxis) +
                          (variant.adaptive ? ".adaptive" : "") + (variant.fetchBound ? ".fetchbound" : "") +
                          (variant.shading ? ".shaded" : "") + (variant.preclass ? ".preclass" : "") +
                          (variant.jitter ? ".jitter" : "") + (variant.skip ? ".skip" : "") +
                          (variant.bricks > 1 ? ".bricks" + std::to_string(variant.bricks) : "");
    name(VK_OBJECT_TYPE_PIPELINE, pipe, n.c_str());
    return pipe;
}

Result<VkPipeline> Renderer::pipeline(const GpuVolume& vol, Scheme scheme, const Frame& frame)
{
    return guarded("creating a pipeline", [&] { return kernelPipeline(raycast_, scheme, variantOf(vol, frame)); });
}

Result<VkPipeline> Renderer::createComputePipeline(std::span<const std::uint32_t> code, VkPipelineLayout layout,
                                                   const VkSpecializationInfo* spec)
{
    VkShaderModuleCreateInfo smi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    smi.codeSize = code.size_bytes();
    smi.pCode = code.data();
    VkShaderModule module = VK_NULL_HANDLE;
    if (VkResult e = vk_.CreateShaderModule(h_.device, &smi, alloc_, &module); e != VK_SUCCESS)
        return fail(vk::describe("vkCreateShaderModule", e));
    VkComputePipelineCreateInfo cpi{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    cpi.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
    cpi.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    cpi.stage.module = module;
    cpi.stage.pName = "main";
    cpi.stage.pSpecializationInfo = spec;
    cpi.layout = layout;
    VkPipeline pipe = VK_NULL_HANDLE;
    VkResult e = vk_.CreateComputePipelines(h_.device, cache_, 1, &cpi, alloc_, &pipe);
    vk_.DestroyShaderModule(h_.device, module, alloc_);
    if (e != VK_SUCCESS)
        return fail(vk::describe("vkCreateComputePipelines", e));
    return pipe;
}

Result<VkPipeline> Renderer::targetPipeline(VkFormat format)
{
    if (auto it = targetPipelines_.find(format); it != targetPipelines_.end())
        return it->second;
    const auto code = targetSpirv(targetFormatIndex(format));
    if (code.empty())
        return fail("no target pass for image format " + std::to_string(int(format)));
    auto pipe = createComputePipeline(code, targetLayout_, nullptr);
    if (!pipe)
        return pipe;
    targetPipelines_.emplace(format, *pipe);
    name(VK_OBJECT_TYPE_PIPELINE, *pipe, "bccray.target");
    return pipe;
}

Result<void> Renderer::allocateSet(std::uint64_t owner, VkDescriptorSetLayout layout,
                                   std::span<const VkDescriptorPoolSize> sizes, VkDescriptorPool* pool,
                                   VkDescriptorSet* set, const char* n)
{
    VkDescriptorPoolCreateInfo dpi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    dpi.maxSets = 1;
    dpi.poolSizeCount = std::uint32_t(sizes.size());
    dpi.pPoolSizes = sizes.data();
    if (VkResult e = vk_.CreateDescriptorPool(h_.device, &dpi, alloc_, pool); e != VK_SUCCESS) {
        *pool = VK_NULL_HANDLE;
        return fail(vk::describe("vkCreateDescriptorPool", e));
    }
    own(owner, VK_OBJECT_TYPE_DESCRIPTOR_POOL, *pool);
    name(VK_OBJECT_TYPE_DESCRIPTOR_POOL, *pool, n);
    VkDescriptorSetAllocateInfo dai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    dai.descriptorPool = *pool;
    dai.descriptorSetCount = 1;
    dai.pSetLayouts = &layout;
    if (VkResult e = vk_.AllocateDescriptorSets(h_.device, &dai, set); e != VK_SUCCESS) {
        disown(owner, VK_OBJECT_TYPE_DESCRIPTOR_POOL, *pool);
        vk_.DestroyDescriptorPool(h_.device, *pool, alloc_);
        *pool = VK_NULL_HANDLE;
        *set = VK_NULL_HANDLE;
        return fail(vk::describe("vkAllocateDescriptorSets", e));
    }
    name(VK_OBJECT_TYPE_DESCRIPTOR_SET, *set, n);
    return {};
}

Result<void> Renderer::allocateKernelSet(std::uint64_t owner, const Kernel& k, VkDescriptorPool* pool,
                                         VkDescriptorSet* set, const char* n)
{
    const VkDescriptorPoolSize ps[2] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, k.bindings - 1},
                                        {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, BCC_MAX_BRICKS}};
    return allocateSet(owner, k.setLayout, ps, pool, set, n);
}

void Renderer::writeSet(const Kernel& k, VkDescriptorSet set, const GpuBuffer* const* buffers,
                        const GpuVolume& vol) const
{
    VkDescriptorBufferInfo infos[kMaxBindings];
    VkWriteDescriptorSet writes[kMaxBindings];
    for (std::uint32_t i = 0; i < k.totalBindings(); ++i) {
        writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        writes[i].dstSet = set;
        writes[i].dstBinding = i;
        writes[i].descriptorCount = 1;
        if (isBrickBinding(i, k.bindings)) {
            // Bricks the volume does not have repeat brick 0 (the shader never reads them).
            const std::uint32_t brick = i == kVolumeBinding ? 0 : i - k.bindings + 1;
            writes[i].descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
            writes[i].pTexelBufferView = &vol.views[brick < std::uint32_t(vol.brickCount) ? brick : 0];
        } else {
            infos[i] = {buffers[i]->buffer, 0, VK_WHOLE_SIZE};
            writes[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
            writes[i].pBufferInfo = &infos[i];
        }
    }
    vk_.UpdateDescriptorSets(h_.device, k.totalBindings(), writes, 0, nullptr);
}

void Renderer::releaseOwned()
{
    // Views before their buffers, buffers before their memory.
    for (VkObjectType type : {VK_OBJECT_TYPE_DESCRIPTOR_POOL, VK_OBJECT_TYPE_QUERY_POOL, VK_OBJECT_TYPE_BUFFER_VIEW,
                              VK_OBJECT_TYPE_BUFFER, VK_OBJECT_TYPE_DEVICE_MEMORY}) {
        for (auto it = owned_.begin(); it != owned_.end();) {
            if (it->first.first != type) {
                ++it;
                continue;
            }
            const std::uint64_t handle = it->first.second;
            switch (type) {
            case VK_OBJECT_TYPE_DESCRIPTOR_POOL:
                vk_.DestroyDescriptorPool(h_.device, reinterpret_cast<VkDescriptorPool>(handle), alloc_);
                break;
            case VK_OBJECT_TYPE_QUERY_POOL:
                vk_.DestroyQueryPool(h_.device, reinterpret_cast<VkQueryPool>(handle), alloc_);
                break;
            case VK_OBJECT_TYPE_BUFFER_VIEW:
                vk_.DestroyBufferView(h_.device, reinterpret_cast<VkBufferView>(handle), alloc_);
                break;
            case VK_OBJECT_TYPE_BUFFER:
                vk_.DestroyBuffer(h_.device, reinterpret_cast<VkBuffer>(handle), alloc_);
                break;
            default:
                vk_.FreeMemory(h_.device, reinterpret_cast<VkDeviceMemory>(handle), alloc_);
                break;
            }
            it = owned_.erase(it);
        }
    }
    live_.clear();
}

Renderer::~Renderer()
{
    if (!vk_.DestroyPipeline)
        return; // the functions never loaded: nothing was made
    try {
        savePipelineCache();
    } catch (...) {
        // A cache is an optimisation; running out of memory while saving it is not an error.
    }
    releaseOwned();
    destroyKernel(raycast_);
    destroyKernel(probe_);
    for (auto& entry : targetPipelines_)
        vk_.DestroyPipeline(h_.device, entry.second, alloc_);
    if (targetLayout_)
        vk_.DestroyPipelineLayout(h_.device, targetLayout_, alloc_);
    if (targetSetLayout_)
        vk_.DestroyDescriptorSetLayout(h_.device, targetSetLayout_, alloc_);
    if (cache_)
        vk_.DestroyPipelineCache(h_.device, cache_, alloc_);
}

Result<GpuBuffer> Renderer::createBuffer(std::uint64_t owner, VkDeviceSize size, const char* n,
                                         VkBufferUsageFlags usage, Memory memory)
{
    GpuBuffer b;
    b.size = size < 16 ? 16 : size;
    VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bci.size = b.size;
    bci.usage = usage;
    bci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    if (VkResult e = vk_.CreateBuffer(h_.device, &bci, alloc_, &b.buffer); e != VK_SUCCESS)
        return fail(vk::describe("vkCreateBuffer", e));
    own(owner, VK_OBJECT_TYPE_BUFFER, b.buffer);
    VkMemoryRequirements req;
    vk_.GetBufferMemoryRequirements(h_.device, b.buffer, &req);
    // The chosen type, else any type the buffer allows with the same essential properties.
    std::uint32_t type = memory == Memory::Upload ? uploadType_ : memory == Memory::Readback ? readbackType_ : deviceType_;
    // What the buffer's use needs: the host writes device memory directly unless it is staged.
    const VkMemoryPropertyFlags host = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    const VkMemoryPropertyFlags need =
        memory != Memory::Device ? host : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | (stageVolumes_ ? 0 : host);
    if (!(req.memoryTypeBits & (1u << type))) {
        type = ~0u;
        for (std::uint32_t i = 0; i < mem_.memoryTypeCount && type == ~0u; ++i)
            if ((req.memoryTypeBits & (1u << i)) && (mem_.memoryTypes[i].propertyFlags & need) == need)
                type = i;
        if (type == ~0u) {
            destroyBuffer(owner, b);
            return fail(std::string("no memory type on this device can hold ") + n);
        }
    }
    VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    mai.allocationSize = req.size;
    mai.memoryTypeIndex = type;
    if (VkResult e = vk_.AllocateMemory(h_.device, &mai, alloc_, &b.memory); e != VK_SUCCESS) {
        b.memory = VK_NULL_HANDLE;
        destroyBuffer(owner, b);
        return fail(vk::describe((std::string("allocating ") + std::to_string(req.size >> 20) + " MiB for " + n).c_str(), e));
    }
    own(owner, VK_OBJECT_TYPE_DEVICE_MEMORY, b.memory);
    VkResult e = vk_.BindBufferMemory(h_.device, b.buffer, b.memory, 0);
    if (e == VK_SUCCESS && (mem_.memoryTypes[type].propertyFlags & host) == host)
        e = vk_.MapMemory(h_.device, b.memory, 0, VK_WHOLE_SIZE, 0, &b.mapped);
    if (e != VK_SUCCESS) {
        destroyBuffer(owner, b);
        return fail(vk::describe("binding or mapping buffer memory", e));
    }
    name(VK_OBJECT_TYPE_BUFFER, b.buffer, n);
    name(VK_OBJECT_TYPE_DEVICE_MEMORY, b.memory, n);
    return b;
}

void Renderer::destroyBuffer(std::uint64_t owner, GpuBuffer& b)
{
    if (disown(owner, VK_OBJECT_TYPE_BUFFER, b.buffer))
        vk_.DestroyBuffer(h_.device, b.buffer, alloc_);
    if (disown(owner, VK_OBJECT_TYPE_DEVICE_MEMORY, b.memory))
        vk_.FreeMemory(h_.device, b.memory, alloc_); // unmaps
    b = GpuBuffer{};
}

Result<void> Renderer::submitAndWait(VkQueue queue, const std::function<void(VkCommandBuffer)>& fill)
{
    VkCommandPool pool = VK_NULL_HANDLE;
    VkFence fence = VK_NULL_HANDLE;
    auto finish = [&](Result<void> status) {
        if (fence)
            vk_.DestroyFence(h_.device, fence, alloc_);
        if (pool)
            vk_.DestroyCommandPool(h_.device, pool, alloc_); // frees the command buffer
        return status;
    };
    VkCommandPoolCreateInfo cpi{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    cpi.flags = VK_COMMAND_POOL_CREATE_TRANSIENT_BIT;
    cpi.queueFamilyIndex = h_.queueFamily;
    if (VkResult e = vk_.CreateCommandPool(h_.device, &cpi, alloc_, &pool); e != VK_SUCCESS) {
        pool = VK_NULL_HANDLE;
        return finish(fail(vk::describe("vkCreateCommandPool", e)));
    }
    name(VK_OBJECT_TYPE_COMMAND_POOL, pool, "bccray.upload.pool");
    VkCommandBufferAllocateInfo cai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    cai.commandPool = pool;
    cai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    cai.commandBufferCount = 1;
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    if (VkResult e = vk_.AllocateCommandBuffers(h_.device, &cai, &cmd); e != VK_SUCCESS)
        return finish(fail(vk::describe("vkAllocateCommandBuffers", e)));
    VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    if (VkResult e = vk_.BeginCommandBuffer(cmd, &bi); e != VK_SUCCESS)
        return finish(fail(vk::describe("vkBeginCommandBuffer", e)));
    fill(cmd);
    if (VkResult e = vk_.EndCommandBuffer(cmd); e != VK_SUCCESS)
        return finish(fail(vk::describe("vkEndCommandBuffer", e)));
    VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    if (VkResult e = vk_.CreateFence(h_.device, &fci, alloc_, &fence); e != VK_SUCCESS) {
        fence = VK_NULL_HANDLE;
        return finish(fail(vk::describe("vkCreateFence", e)));
    }
    VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    si.commandBufferCount = 1;
    si.pCommandBuffers = &cmd;
    if (VkResult e = vk_.QueueSubmit(queue, 1, &si, fence); e != VK_SUCCESS)
        return finish(fail(vk::describe("vkQueueSubmit (volume upload)", e)));
    if (VkResult e = vk_.WaitForFences(h_.device, 1, &fence, VK_TRUE, UINT64_MAX); e != VK_SUCCESS)
        return finish(fail(vk::describe("vkWaitForFences (volume upload)", e)));
    return finish({});
}

Result<GpuVolume> Renderer::createVolume(const Volume& vol, const VolumeUpload& upload)
{
    return guarded("uploading the volume", [&] { return uploadVolume(vol, upload); });
}

Result<GpuVolume> Renderer::uploadVolume(const Volume& vol, const VolumeUpload& upload)
{
    const std::uint64_t count = vol.sampleCount();
    if (count == 0 || count != vol.lattice.sampleCount())
        return fail("volume data does not match its lattice");
    if (stageVolumes_ && !upload.commands && !upload.queue)
        return fail("this device's volume memory is not host-visible: createVolume needs a command buffer "
                    "or a queue to upload through (VolumeUpload)");
    const std::size_t bytes = vol.byteSize();
    const std::uint64_t width = bytes / count;
    const VkFormat format = width == 1 ? VK_FORMAT_R8_UINT : width == 2 ? VK_FORMAT_R16_UINT : VK_FORMAT_R32_UINT;
    VkFormatProperties fp{};
    vk_.GetPhysicalDeviceFormatProperties(h_.physicalDevice, format, &fp);
    if (!(fp.bufferFeatures & VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT))
        return fail("the device cannot read " + std::string(voxelTypeName(vol.type())) +
                    " samples from a uniform texel buffer");
    // Bricks of a power of two of samples (the shader splits an index with a shift), as large as
    // one texel buffer allows.
    std::uint64_t limit = props_.limits.maxTexelBufferElements;
    if (upload.maxBrickSamples > 0)
        limit = std::min<std::uint64_t>(limit, upload.maxBrickSamples);
    int shift = 0;
    while (shift < 30 && (std::uint64_t(1) << (shift + 1)) <= limit)
        ++shift;
    if (count <= limit)
        shift = 30; // one brick: the whole volume, whatever its size
    const std::uint64_t per = std::uint64_t(1) << shift;
    const std::uint64_t brickCount = (count + per - 1) / per;
    if (brickCount > BCC_MAX_BRICKS)
        return fail("volume has " + std::to_string(count) + " samples, more than " + std::to_string(BCC_MAX_BRICKS) +
                    " texel buffers of " + std::to_string(per) + " (this device's maxTexelBufferElements is " +
                    std::to_string(props_.limits.maxTexelBufferElements) + ") hold");
    GpuVolume v;
    v.lattice = vol.lattice;
    v.type = vol.type();
    v.brickShift = shift;
    adopt(v); // from here on destroyVolume() releases whatever was made
    v.brickCount = int(brickCount);
    auto fails = [&](const std::string& why) -> Result<GpuVolume> {
        destroyVolume(v);
        return fail(why);
    };
    const auto* src = static_cast<const unsigned char*>(vol.bytes());
    for (std::uint64_t b = 0; b < brickCount; ++b) {
        const std::uint64_t first = b * per;
        const std::uint64_t n = std::min(per, count - first);
        const std::string label = "bccray.volume.brick" + std::to_string(b);
        auto buf = createBuffer(v.id, n * width, label.c_str(),
                                VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT |
                                    (stageVolumes_ ? VK_BUFFER_USAGE_TRANSFER_DST_BIT : 0),
                                Memory::Device);
        if (!buf)
            return fails(buf.error());
        v.bricks[b] = *buf;
        void* dst = buf->mapped;
        if (stageVolumes_) {
            auto st = createBuffer(v.id, n * width, (label + ".staging").c_str(), VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                                   Memory::Upload);
            if (!st)
                return fails(st.error());
            v.staging[b] = *st;
            dst = st->mapped;
        }
        std::memcpy(dst, src + first * width, n * width);
        VkBufferViewCreateInfo vci{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
        vci.buffer = buf->buffer;
        vci.format = format;
        vci.offset = 0;
        vci.range = VK_WHOLE_SIZE;
        if (VkResult e = vk_.CreateBufferView(h_.device, &vci, alloc_, &v.views[b]); e != VK_SUCCESS) {
            v.views[b] = VK_NULL_HANDLE;
            return fails(vk::describe("vkCreateBufferView", e));
        }
        own(v.id, VK_OBJECT_TYPE_BUFFER_VIEW, v.views[b]);
        name(VK_OBJECT_TYPE_BUFFER_VIEW, v.views[b], (label + ".view").c_str());
    }
    if (!stageVolumes_)
        return v;
    // Staging copies, then one barrier: transfer writes -> the shaders' reads.
    auto record = [&](VkCommandBuffer cmd) {
        for (int b = 0; b < v.brickCount; ++b) {
            const VkBufferCopy region{0, 0, v.staging[b].size};
            vk_.CmdCopyBuffer(cmd, v.staging[b].buffer, v.bricks[b].buffer, 1, &region);
        }
        VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
        mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
        mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
        vk_.CmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb,
                               0, nullptr, 0, nullptr);
    };
    if (upload.commands) {
        record(upload.commands);
        return v;
    }
    if (auto e = submitAndWait(upload.queue, record); !e)
        return fails(e.error());
    finishUpload(v);
    return v;
}

void Renderer::finishUpload(GpuVolume& v)
{
    if (!mine(v))
        return;
    for (auto& b : v.staging)
        destroyBuffer(v.id, b);
}

void Renderer::destroyVolume(GpuVolume& v)
{
    if (!mine(v))
        return; // never made, already destroyed, or another renderer's
    live_.erase(v.id);
    for (int b = 0; b < v.brickCount; ++b) {
        if (disown(v.id, VK_OBJECT_TYPE_BUFFER_VIEW, v.views[b]))
            vk_.DestroyBufferView(h_.device, v.views[b], alloc_);
        destroyBuffer(v.id, v.bricks[b]);
        destroyBuffer(v.id, v.staging[b]);
    }
    v = GpuVolume{};
}

Result<void> Renderer::ensureBuffer(std::uint64_t owner, GpuBuffer& b, VkDeviceSize size, const char* n,
                                    VkBufferUsageFlags usage, Memory memory)
{
    if (b.buffer && b.size >= size)
        return {};
    auto made = createBuffer(owner, size, n, usage, memory);
    if (!made)
        return fail(made.error());
    destroyBuffer(owner, b);
    b = *made;
    return {};
}

Result<void> Renderer::writeFrame(GpuFrame& f, const GpuVolume& vol, const Frame& frame)
{
    if (!mine(vol))
        return fail("the volume is not this renderer's, or was destroyed");
    if (schemeGrid(f.scheme) != vol.lattice.grid)
        return fail("scheme " + std::string(interpName(f.scheme)) + " is for the " +
                    std::string(gridName(schemeGrid(f.scheme))) + " grid, the volume is " +
                    std::string(gridName(vol.lattice.grid)));
    if (voxelCode(vol.type) != frame.params.features.w)
        return fail("the frame was prepared for " + std::to_string(frame.params.features.w) +
                    "-coded voxels, the volume holds " + std::string(voxelTypeName(vol.type)));
    if (frame.params.image.x != f.width || frame.params.image.y != f.height)
        return fail("the frame is " + std::to_string(frame.params.image.x) + "x" + std::to_string(frame.params.image.y) +
                    ", the GpuFrame " + std::to_string(f.width) + "x" + std::to_string(f.height) +
                    ": create a new frame for a new image size");
    if (frame.params.macro.w > 0 &&
        frame.cells.size() != std::size_t(frame.params.macro.x) * std::size_t(frame.params.macro.y) *
                                  std::size_t(frame.params.macro.z))
        return fail("the frame's macrocell table does not match its grid");
    if (frame.tf.entries.empty())
        return fail("the frame has no transfer-function table");
    auto p = kernelPipeline(raycast_, f.scheme, variantOf(vol, frame));
    if (!p)
        return fail(p.error());
    // The shaders' inputs: written by the host into host-coherent memory, or, where volumes are
    // staged (device-local memory the host cannot write), into staging buffers that recordRender
    // copies from. Buffers that must grow are all made first, so that a failure leaves the frame
    // as it was.
    struct Input
    {
        GpuBuffer* buffer;
        VkDeviceSize size;
        const void* data;
        const char* name;
    };
    const Input inputs[3] = {
        {&f.params, sizeof(sh::RenderParams), &frame.params, "bccray.frame.params"},
        {&f.tf, frame.tf.entries.size() * sizeof(glm::vec4), frame.tf.entries.data(), "bccray.frame.transfer"},
        {&f.cells, frame.cells.size() * sizeof(float), frame.cells.data(), "bccray.frame.macrocells"}};
    GpuBuffer* targets[6] = {};
    GpuBuffer fresh[6];
    auto discard = [&](const std::string& why) -> Result<void> {
        for (auto& b : fresh)
            destroyBuffer(f.id, b);
        return fail(why);
    };
    for (int i = 0; i < 3; ++i) {
        const Input& in = inputs[i];
        const VkDeviceSize need = in.size < 16 ? 16 : in.size;
        if (!in.buffer->buffer || in.buffer->size < need) {
            auto made = stageVolumes_
                            ? createBuffer(f.id, need, in.name,
                                           VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                                           Memory::Device)
                            : createBuffer(f.id, need, in.name, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, Memory::Device);
            if (!made)
                return discard(made.error());
            targets[i] = in.buffer;
            fresh[i] = *made;
        }
        if (stageVolumes_ && (!f.staging[i].buffer || f.staging[i].size < need)) {
            auto made = createBuffer(f.id, need, (std::string(in.name) + ".staging").c_str(),
                                     VK_BUFFER_USAGE_TRANSFER_SRC_BIT, Memory::Upload);
            if (!made)
                return discard(made.error());
            targets[3 + i] = &f.staging[i];
            fresh[3 + i] = *made;
        }
    }
    bool rebind = f.volume != vol.id;
    for (int i = 0; i < 6; ++i) {
        if (!targets[i])
            continue;
        destroyBuffer(f.id, *targets[i]);
        *targets[i] = fresh[i];
        rebind = rebind || i < 3;
    }
    for (int i = 0; i < 3; ++i) {
        const Input& in = inputs[i];
        void* dst = stageVolumes_ ? f.staging[i].mapped : in.buffer->mapped;
        if (in.size > 0)
            std::memcpy(dst, in.data, in.size);
        f.inputBytes[i] = in.size;
    }
    f.pipeline = *p;
    f.variant = variantOf(vol, frame).key();
    // The set is written only when what it names changed: rewriting a set invalidates command
    // buffers that have recorded it.
    if (rebind) {
        const GpuBuffer* bufs[kRaycastBindings] = {&f.params, nullptr, &f.tf, &f.pixels, &f.counts, &f.cells};
        writeSet(raycast_, f.set, bufs, vol);
        f.volume = vol.id;
    }
    return {};
}

Result<GpuFrame> Renderer::createFrame(const GpuVolume& vol, const Frame& frame, Scheme scheme, bool timestamps)
{
    return guarded("creating a frame", [&]() -> Result<GpuFrame> {
        if (int(scheme) < 0 || int(scheme) >= kSchemeCount)
            return fail("unknown scheme " + std::to_string(int(scheme)));
        if (schemeGrid(scheme) != vol.lattice.grid)
            return fail("scheme " + std::string(interpName(scheme)) + " is for the " +
                        std::string(gridName(schemeGrid(scheme))) + " grid, the volume is " +
                        std::string(gridName(vol.lattice.grid)));
        const int w = frame.params.image.x, h = frame.params.image.y;
        if (w <= 0 || h <= 0)
            return fail("image of " + std::to_string(w) + "x" + std::to_string(h) + " pixels");
        const VkDeviceSize pixels = VkDeviceSize(w) * VkDeviceSize(h);
        if (pixels * sizeof(glm::vec4) > props_.limits.maxStorageBufferRange)
            return fail("image of " + std::to_string(w) + "x" + std::to_string(h) +
                        " exceeds this device's maxStorageBufferRange");
        GpuFrame f;
        f.width = w;
        f.height = h;
        f.scheme = scheme;
        adopt(f); // from here on destroyFrame() releases whatever was made
        auto fails = [&](const std::string& why) -> Result<GpuFrame> {
            destroyFrame(f);
            return fail(why);
        };
        if (auto e = ensureBuffer(f.id, f.pixels, pixels * sizeof(glm::vec4), "bccray.frame.pixels",
                                  VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                                  Memory::Readback); !e)
            return fails(e.error());
        if (auto e = ensureBuffer(f.id, f.counts, 2 * pixels * sizeof(std::uint32_t), "bccray.frame.counts",
                                      VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, Memory::Readback); !e)
            return fails(e.error());
        if (auto e = allocateKernelSet(f.id, raycast_, &f.pool, &f.set, "bccray.frame.set"); !e)
            return fails(e.error());
        if (auto e = writeFrame(f, vol, frame); !e)
            return fails(e.error());
        if (timestamps && timestampBits_ > 0) { // a queue family without timestamps: none
            VkQueryPoolCreateInfo qpi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
            qpi.queryType = VK_QUERY_TYPE_TIMESTAMP;
            qpi.queryCount = 2;
            if (VkResult e = vk_.CreateQueryPool(h_.device, &qpi, alloc_, &f.timestamps); e != VK_SUCCESS) {
                f.timestamps = VK_NULL_HANDLE;
                return fails(vk::describe("vkCreateQueryPool", e));
            }
            own(f.id, VK_OBJECT_TYPE_QUERY_POOL, f.timestamps);
            name(VK_OBJECT_TYPE_QUERY_POOL, f.timestamps, "bccray.frame.timestamps");
        }
        return f;
    });
}

Result<void> Renderer::updateFrame(GpuFrame& f, const GpuVolume& vol, const Frame& frame)
{
    return guarded("updating a frame", [&]() -> Result<void> {
        if (!mine(f))
            return fail("the frame is not this renderer's, or was destroyed");
        return writeFrame(f, vol, frame);
    });
}

Result<void> Renderer::setTarget(GpuFrame& f, const RenderTarget& t)
{
    return guarded("setting the render target", [&]() -> Result<void> {
        if (!mine(f))
            return fail("the frame is not this renderer's, or was destroyed");
        return bindTarget(f, t);
    });
}

Result<void> Renderer::bindTarget(GpuFrame& f, const RenderTarget& t)
{
    const VkDeviceSize bytes = VkDeviceSize(f.width) * VkDeviceSize(f.height) * sizeof(glm::vec4);
    switch (t.kind) {
    case RenderTarget::Kind::None:
        f.target = RenderTarget{};
        return {};
    case RenderTarget::Kind::Buffer:
        if (!t.buffer)
            return fail("the target buffer is null");
        if (t.offset % 4 != 0)
            return fail("the target buffer offset " + std::to_string(t.offset) + " is not a multiple of 4");
        if (t.bufferSize != VK_WHOLE_SIZE && (t.offset > t.bufferSize || t.bufferSize - t.offset < bytes))
            return fail("the target buffer holds " + std::to_string(t.bufferSize) + " bytes, the image needs " +
                        std::to_string(bytes) + " from offset " + std::to_string(t.offset));
        f.target = t;
        return {};
    case RenderTarget::Kind::Image:
        break;
    default:
        return fail("unknown render target kind");
    }
    if (!t.imageView)
        return fail("the target image view is null");
    if (targetFormatIndex(t.format) < 0)
        return fail("target image format " + std::to_string(int(t.format)) +
                    " is none of R8G8B8A8_UNORM, R16G16B16A16_SFLOAT, R32G32B32A32_SFLOAT");
    if (t.width != f.width || t.height != f.height)
        return fail("the target image is " + std::to_string(t.width) + "x" + std::to_string(t.height) +
                    ", the frame " + std::to_string(f.width) + "x" + std::to_string(f.height));
    VkFormatProperties fp{};
    vk_.GetPhysicalDeviceFormatProperties(h_.physicalDevice, t.format, &fp);
    if (!(fp.optimalTilingFeatures & VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT) &&
        !(fp.linearTilingFeatures & VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT))
        return fail("this device cannot store to images of format " + std::to_string(int(t.format)));
    auto pipe = targetPipeline(t.format);
    if (!pipe)
        return fail(pipe.error());
    if (!f.targetPool) {
        const VkDescriptorPoolSize ps[2] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1}, {VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, 1}};
        if (auto e = allocateSet(f.id, targetSetLayout_, ps, &f.targetPool, &f.targetSet, "bccray.frame.target"); !e)
            return e;
    }
    const VkDescriptorBufferInfo pixels{f.pixels.buffer, 0, VK_WHOLE_SIZE};
    const VkDescriptorImageInfo image{VK_NULL_HANDLE, t.imageView, VK_IMAGE_LAYOUT_GENERAL};
    VkWriteDescriptorSet w[2]{{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET}, {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET}};
    w[0].dstSet = f.targetSet;
    w[0].dstBinding = 0;
    w[0].descriptorCount = 1;
    w[0].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    w[0].pBufferInfo = &pixels;
    w[1].dstSet = f.targetSet;
    w[1].dstBinding = 1;
    w[1].descriptorCount = 1;
    w[1].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_IMAGE;
    w[1].pImageInfo = &image;
    vk_.UpdateDescriptorSets(h_.device, 2, w, 0, nullptr);
    f.targetPipeline = *pipe;
    f.target = t;
    return {};
}

void Renderer::destroyFrame(GpuFrame& f)
{
    if (!mine(f))
        return;
    live_.erase(f.id);
    if (disown(f.id, VK_OBJECT_TYPE_QUERY_POOL, f.timestamps))
        vk_.DestroyQueryPool(h_.device, f.timestamps, alloc_);
    if (disown(f.id, VK_OBJECT_TYPE_DESCRIPTOR_POOL, f.pool))
        vk_.DestroyDescriptorPool(h_.device, f.pool, alloc_);
    if (disown(f.id, VK_OBJECT_TYPE_DESCRIPTOR_POOL, f.targetPool))
        vk_.DestroyDescriptorPool(h_.device, f.targetPool, alloc_);
    destroyBuffer(f.id, f.params);
    destroyBuffer(f.id, f.tf);
    destroyBuffer(f.id, f.pixels);
    destroyBuffer(f.id, f.counts);
    destroyBuffer(f.id, f.cells);
    for (auto& b : f.staging)
        destroyBuffer(f.id, b);
    f = GpuFrame{};
}

void Renderer::recordRender(VkCommandBuffer cmd, const GpuFrame& f, bool warmup) const
{
    if (!mine(f))
        return; // a destroyed or foreign frame records nothing
    {
        // Earlier work on the frame's own buffers (renders, target passes, input copies, earlier
        // in this command buffer or on the queue) -> this render's copies, dispatches and reads.
        VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
        mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
        mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                           VK_ACCESS_TRANSFER_WRITE_BIT;
        const VkPipelineStageFlags stages = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
        vk_.CmdPipelineBarrier(cmd, stages, stages, 0, 1, &mb, 0, nullptr, 0, nullptr);
    }
    if (f.staging[0].buffer) {
        const GpuBuffer* dst[3] = {&f.params, &f.tf, &f.cells};
        for (int i = 0; i < 3; ++i) {
            if (f.inputBytes[i] == 0)
                continue;
            const VkBufferCopy region{0, 0, f.inputBytes[i]};
            vk_.CmdCopyBuffer(cmd, f.staging[i].buffer, dst[i]->buffer, 1, &region);
        }
        VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
        mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
        mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
        vk_.CmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb, 0,
                               nullptr, 0, nullptr);
    }
    const bool timed = f.timestamps != VK_NULL_HANDLE && !warmup;
    if (timed) {
        vk_.CmdResetQueryPool(cmd, f.timestamps, 0, 2);
        vk_.CmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, f.timestamps, 0);
    }
    vk_.CmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, f.pipeline);
    vk_.CmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, raycast_.layout, 0, 1, &f.set, 0, nullptr);
    const std::uint32_t gx = warmup ? 1 : (std::uint32_t(f.width) + kGroupSize - 1) / kGroupSize;
    const std::uint32_t gy = warmup ? 1 : (std::uint32_t(f.height) + kGroupSize - 1) / kGroupSize;
    vk_.CmdDispatch(cmd, gx, gy, 1);
    if (timed)
        vk_.CmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, f.timestamps, 1);
    if (!warmup && f.target.kind != RenderTarget::Kind::None) {
        recordTargetPass(cmd, f);
        recordHostReadBarrier(vk_, cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                              VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT);
        return;
    }
    recordHostReadBarrier(vk_, cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT);
}

void Renderer::recordTargetPass(VkCommandBuffer cmd, const GpuFrame& f) const
{
    const bool image = f.target.kind == RenderTarget::Kind::Image;
    // The rays' pixel writes -> the target pass's reads of them.
    VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
    mb.dstAccessMask = image ? VK_ACCESS_SHADER_READ_BIT : VK_ACCESS_TRANSFER_READ_BIT;
    vk_.CmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                           image ? VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT : VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &mb,
                           0, nullptr, 0, nullptr);
    if (!image) {
        const VkBufferCopy region{0, f.target.offset, VkDeviceSize(f.width) * VkDeviceSize(f.height) * sizeof(glm::vec4)};
        vk_.CmdCopyBuffer(cmd, f.pixels.buffer, f.target.buffer, 1, &region);
        return;
    }
    vk_.CmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, f.targetPipeline);
    vk_.CmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, targetLayout_, 0, 1, &f.targetSet, 0, nullptr);
    const std::int32_t extent[2] = {f.width, f.height};
    vk_.CmdPushConstants(cmd, targetLayout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(extent), extent);
    vk_.CmdDispatch(cmd, (std::uint32_t(f.width) + kGroupSize - 1) / kGroupSize,
                    (std::uint32_t(f.height) + kGroupSize - 1) / kGroupSize, 1);
}

std::size_t Renderer::maxProbeBatch() const
{
    // Points are vec4 (16 bytes) in one storage binding; the y dimension of the dispatch wraps
    // the rest.
    const std::size_t byRange = std::size_t(props_.limits.maxStorageBufferRange) / sizeof(glm::vec4);
    const std::size_t byGroups = std::size_t(props_.limits.maxComputeWorkGroupCount[0]) *
                                 std::size_t(props_.limits.maxComputeWorkGroupCount[1]) * kProbeGroupSize;
    return std::min({byRange, byGroups, std::size_t(1) << 24});
}

Result<GpuProbe> Renderer::createProbe(const GpuVolume& vol, const sh::RenderParams& params, Scheme scheme,
                                       std::size_t capacity)
{
    return guarded("creating a probe", [&]() -> Result<GpuProbe> {
        if (!mine(vol))
            return fail("the volume is not this renderer's, or was destroyed");
        Variant pv;
        pv.voxelType = voxelCode(vol.type);
        pv.bricks = vol.brickCount;
        pv.brickShift = vol.brickShift;
        auto pipe = kernelPipeline(probe_, scheme, pv);
        if (!pipe)
            return fail(pipe.error());
        if (capacity == 0 || capacity > maxProbeBatch())
            return fail("probe batch of " + std::to_string(capacity) + " points is outside 1.." +
                        std::to_string(maxProbeBatch()));
        GpuProbe p;
        p.scheme = scheme;
        p.pipeline = *pipe;
        p.capacity = capacity;
        adopt(p);
        auto fails = [&](const std::string& why) -> Result<GpuProbe> {
            destroyProbe(p);
            return fail(why);
        };
        struct
        {
            GpuBuffer* dst;
            VkDeviceSize size;
            const char* n;
        } bufs[] = {{&p.params, sizeof(sh::RenderParams), "bccray.probe.params"},
                    {&p.points, capacity * sizeof(glm::vec4), "bccray.probe.points"},
                    {&p.values, capacity * sizeof(float), "bccray.probe.values"}};
        for (auto& b : bufs) {
            auto made = createBuffer(p.id, b.size, b.n, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, Memory::Readback);
            if (!made)
                return fails(made.error());
            *b.dst = *made;
        }
        std::memcpy(p.params.mapped, &params, sizeof(sh::RenderParams));
        if (auto e = allocateKernelSet(p.id, probe_, &p.pool, &p.set, "bccray.probe.set"); !e)
            return fails(e.error());
        const GpuBuffer* set[kProbeBindings] = {&p.params, nullptr, &p.points, &p.values};
        writeSet(probe_, p.set, set, vol);
        return p;
    });
}

void Renderer::destroyProbe(GpuProbe& p)
{
    if (!mine(p))
        return;
    live_.erase(p.id);
    if (disown(p.id, VK_OBJECT_TYPE_DESCRIPTOR_POOL, p.pool))
        vk_.DestroyDescriptorPool(h_.device, p.pool, alloc_);
    destroyBuffer(p.id, p.params);
    destroyBuffer(p.id, p.points);
    destroyBuffer(p.id, p.values);
    p = GpuProbe{};
}

void Renderer::setProbePoints(GpuProbe& p, const glm::vec3* points, std::size_t count) const
{
    if (!mine(p))
        return;
    p.count = std::min(count, p.capacity);
    auto* dst = static_cast<glm::vec4*>(p.points.mapped);
    for (std::size_t i = 0; i < p.count; ++i)
        dst[i] = glm::vec4(points[i], 1.0f);
    auto* params = static_cast<sh::RenderParams*>(p.params.mapped);
    params->image.x = int(p.count);
}

void Renderer::recordProbe(VkCommandBuffer cmd, const GpuProbe& p) const
{
    if (!mine(p))
        return;
    const std::uint32_t groups = std::uint32_t((p.count + kProbeGroupSize - 1) / kProbeGroupSize);
    const std::uint32_t gx = std::min(groups, props_.limits.maxComputeWorkGroupCount[0]);
    const std::uint32_t gy = gx == 0 ? 0 : (groups + gx - 1) / gx;
    if (groups == 0)
        return;
    vk_.CmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.pipeline);
    vk_.CmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, probe_.layout, 0, 1, &p.set, 0, nullptr);
    vk_.CmdDispatch(cmd, gx, gy, 1);
    recordHostReadBarrier(vk_, cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT);
}

const float* Renderer::probeValues(const GpuProbe& p) const
{
    if (!mine(p))
        return nullptr;
    return static_cast<const float*>(p.values.mapped);
}

Result<RenderOutput> Renderer::readback(const GpuFrame& f) const
{
    return guarded("reading the image back", [&]() -> Result<RenderOutput> {
        if (!mine(f))
            return fail("the frame is not this renderer's, or was destroyed");
        RenderOutput out;
        out.width = f.width;
        out.height = f.height;
        const std::size_t n = std::size_t(f.width) * std::size_t(f.height);
        out.pixels.resize(n);
        out.samples.resize(n);
        out.leapt.resize(n);
        std::memcpy(out.pixels.data(), f.pixels.mapped, n * sizeof(glm::vec4));
        const auto* counts = static_cast<const std::uint32_t*>(f.counts.mapped);
        std::memcpy(out.samples.data(), counts, n * sizeof(std::uint32_t));
        std::memcpy(out.leapt.data(), counts + n, n * sizeof(std::uint32_t));
        return out;
    });
}

Result<double> Renderer::renderMilliseconds(const GpuFrame& f) const
{
    return guarded("reading the timestamps", [&]() -> Result<double> {
        if (!mine(f))
            return fail("the frame is not this renderer's, or was destroyed");
        if (!f.timestamps)
            return fail("the frame has no timestamp queries");
        std::uint64_t ts[2] = {0, 0};
        // No wait: the results are there once a timed render has completed, and a frame that was never
        // rendered timed must not hang its caller.
        VkResult e = vk_.GetQueryPoolResults(h_.device, f.timestamps, 0, 2, sizeof(ts), ts, sizeof(std::uint64_t),
                                             VK_QUERY_RESULT_64_BIT);
        if (e == VK_NOT_READY)
            return fail("no timed render of the frame has completed");
        if (e != VK_SUCCESS)
            return fail(vk::describe("vkGetQueryPoolResults", e));
        // Only timestampValidBits of a timestamp are meaningful; the difference wraps within them.
        const std::uint64_t mask = timestampBits_ >= 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << timestampBits_) - 1;
        return double((ts[1] - ts[0]) & mask) * double(props_.limits.timestampPeriod) * 1e-6;
    });
}

} // namespace bccray
