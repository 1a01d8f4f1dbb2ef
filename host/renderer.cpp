#include "renderer.hpp"

#include <algorithm>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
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
constexpr std::uint32_t kGroupSize = 8;       // local_size_x/y of shaders/raycast.comp
constexpr std::uint32_t kProbeGroupSize = 64; // local_size_x of shaders/probe.comp

// Compute-shader writes -> host reads: the exit barrier of every recorded dispatch.
void recordHostReadBarrier(VkCommandBuffer cmd)
{
    VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0,
                         nullptr, 0, nullptr);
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

Result<std::unique_ptr<Renderer>> Renderer::create(const DeviceHandles& handles, const RendererOptions& options)
{
    if (!handles.instance || !handles.physicalDevice || !handles.device)
        return fail("renderer needs an instance, a physical device and a device");
    std::unique_ptr<Renderer> r(new Renderer());
    r->h_ = handles;
    vkGetPhysicalDeviceProperties(handles.physicalDevice, &r->props_);
    vkGetPhysicalDeviceMemoryProperties(handles.physicalDevice, &r->mem_);
    {
        std::uint32_t n = 0;
        vkGetPhysicalDeviceQueueFamilyProperties(handles.physicalDevice, &n, nullptr);
        std::vector<VkQueueFamilyProperties> fams(n);
        vkGetPhysicalDeviceQueueFamilyProperties(handles.physicalDevice, &n, fams.data());
        if (handles.queueFamily >= n)
            return fail("queue family " + std::to_string(handles.queueFamily) + " does not exist on this device");
        r->timestampBits_ = fams[handles.queueFamily].timestampValidBits;
    }

    // Host-visible coherent memory for every buffer, device-local where the device has both
    // (lavapipe, integrated GPUs and resizable BAR); staging copies for discrete GPUs come with
    // the embedding API.
    const VkMemoryPropertyFlags need = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    int best = -1;
    for (std::uint32_t i = 0; i < r->mem_.memoryTypeCount; ++i) {
        const VkMemoryPropertyFlags f = r->mem_.memoryTypes[i].propertyFlags;
        if ((f & need) != need)
            continue;
        if (best < 0 || ((f & VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT) &&
                         !(r->mem_.memoryTypes[best].propertyFlags & VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT)))
            best = int(i);
    }
    if (best < 0)
        return fail("the device has no host-visible coherent memory type");
    r->memoryType_ = std::uint32_t(best);

    r->raycast_.name = "raycast";
    r->raycast_.bindings = kRaycastBindings;
    r->raycast_.spirv = &raycastSpirv;
    r->probe_.name = "probe";
    r->probe_.bindings = kProbeBindings;
    r->probe_.spirv = [](int scheme, int) { return probeSpirv(scheme); };
    if (auto e = r->createKernel(r->raycast_); !e)
        return fail(e.error());
    if (auto e = r->createKernel(r->probe_); !e)
        return fail(e.error());

    // Pipeline cache: the driver checks the header (vendor, device, cache UUID) and ignores data
    // from another driver or version, so a stale file costs nothing but a rebuild.
    std::vector<char> data;
    if (!options.pipelineCacheDir.empty()) {
        char file[64];
        std::snprintf(file, sizeof(file), "/pipelines-%04x-%04x.bin", r->props_.vendorID, r->props_.deviceID);
        r->cachePath_ = options.pipelineCacheDir + file;
        if (std::FILE* f = std::fopen(r->cachePath_.c_str(), "rb")) {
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
        if (head[1] == VK_PIPELINE_CACHE_HEADER_VERSION_ONE && head[2] == r->props_.vendorID &&
            head[3] == r->props_.deviceID && std::memcmp(data.data() + 16, r->props_.pipelineCacheUUID, VK_UUID_SIZE) == 0) {
            pci.initialDataSize = data.size();
            pci.pInitialData = data.data();
        }
    }
    if (VkResult e = vkCreatePipelineCache(handles.device, &pci, nullptr, &r->cache_); e != VK_SUCCESS)
        return fail(vk::describe("vkCreatePipelineCache", e));
    r->name(VK_OBJECT_TYPE_PIPELINE_CACHE, r->cache_, "bccray.pipelineCache");
    return r;
}

void Renderer::savePipelineCache()
{
    if (cachePath_.empty() || !cache_)
        return;
    std::size_t size = 0;
    if (vkGetPipelineCacheData(h_.device, cache_, &size, nullptr) != VK_SUCCESS || size == 0)
        return;
    std::vector<char> data(size);
    if (vkGetPipelineCacheData(h_.device, cache_, &size, data.data()) != VK_SUCCESS)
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
    if (VkResult e = vkCreateDescriptorSetLayout(h_.device, &dsl, nullptr, &k.setLayout); e != VK_SUCCESS)
        return fail(vk::describe("vkCreateDescriptorSetLayout", e));
    name(VK_OBJECT_TYPE_DESCRIPTOR_SET_LAYOUT, k.setLayout, (std::string("bccray.") + k.name + ".setLayout").c_str());
    VkPipelineLayoutCreateInfo pl{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    pl.setLayoutCount = 1;
    pl.pSetLayouts = &k.setLayout;
    if (VkResult e = vkCreatePipelineLayout(h_.device, &pl, nullptr, &k.layout); e != VK_SUCCESS)
        return fail(vk::describe("vkCreatePipelineLayout", e));
    name(VK_OBJECT_TYPE_PIPELINE_LAYOUT, k.layout, (std::string("bccray.") + k.name + ".layout").c_str());
    return {};
}

void Renderer::destroyKernel(Kernel& k)
{
    for (auto& entry : k.pipelines)
        vkDestroyPipeline(h_.device, entry.second, nullptr);
    if (k.layout)
        vkDestroyPipelineLayout(h_.device, k.layout, nullptr);
    if (k.setLayout)
        vkDestroyDescriptorSetLayout(h_.device, k.setLayout, nullptr);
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
    VkShaderModuleCreateInfo smi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    smi.codeSize = code.size_bytes();
    smi.pCode = code.data();
    VkShaderModule module = VK_NULL_HANDLE;
    if (VkResult e = vkCreateShaderModule(h_.device, &smi, nullptr, &module); e != VK_SUCCESS)
        return fail(vk::describe("vkCreateShaderModule", e));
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
    VkComputePipelineCreateInfo cpi{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    cpi.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
    cpi.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    cpi.stage.module = module;
    cpi.stage.pName = "main";
    cpi.stage.pSpecializationInfo = &spec;
    cpi.layout = k.layout;
    VkPipeline pipe = VK_NULL_HANDLE;
    VkResult e = vkCreateComputePipelines(h_.device, cache_, 1, &cpi, nullptr, &pipe);
    vkDestroyShaderModule(h_.device, module, nullptr);
    if (e != VK_SUCCESS)
        return fail(vk::describe("vkCreateComputePipelines", e));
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
    return kernelPipeline(raycast_, scheme, variantOf(vol, frame));
}

Result<void> Renderer::allocateSet(const Kernel& k, const GpuBuffer* const* buffers, const GpuVolume& vol,
                                   VkDescriptorPool* pool, VkDescriptorSet* set, const char* n)
{
    const VkDescriptorPoolSize ps[2] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, k.bindings - 1},
                                        {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, BCC_MAX_BRICKS}};
    VkDescriptorPoolCreateInfo dpi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    dpi.maxSets = 1;
    dpi.poolSizeCount = 2;
    dpi.pPoolSizes = ps;
    if (VkResult e = vkCreateDescriptorPool(h_.device, &dpi, nullptr, pool); e != VK_SUCCESS)
        return fail(vk::describe("vkCreateDescriptorPool", e));
    name(VK_OBJECT_TYPE_DESCRIPTOR_POOL, *pool, n);
    VkDescriptorSetAllocateInfo dai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    dai.descriptorPool = *pool;
    dai.descriptorSetCount = 1;
    dai.pSetLayouts = &k.setLayout;
    if (VkResult e = vkAllocateDescriptorSets(h_.device, &dai, set); e != VK_SUCCESS)
        return fail(vk::describe("vkAllocateDescriptorSets", e));
    name(VK_OBJECT_TYPE_DESCRIPTOR_SET, *set, n);
    VkDescriptorBufferInfo infos[kMaxBindings];
    VkWriteDescriptorSet writes[kMaxBindings];
    for (std::uint32_t i = 0; i < k.totalBindings(); ++i) {
        writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        writes[i].dstSet = *set;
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
    vkUpdateDescriptorSets(h_.device, k.totalBindings(), writes, 0, nullptr);
    return {};
}

Renderer::~Renderer()
{
    if (liveObjects_ != 0)
        std::fprintf(stderr, "bccray: renderer destroyed with %d volume(s)/frame(s) still alive\n", liveObjects_);
    assert(liveObjects_ == 0 && "destroy every GpuVolume and GpuFrame before the Renderer");
    savePipelineCache();
    destroyKernel(raycast_);
    destroyKernel(probe_);
    if (cache_)
        vkDestroyPipelineCache(h_.device, cache_, nullptr);
}

Result<GpuBuffer> Renderer::createBuffer(VkDeviceSize size, const char* n, VkBufferUsageFlags usage)
{
    GpuBuffer b;
    b.size = size < 16 ? 16 : size;
    VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bci.size = b.size;
    bci.usage = usage;
    bci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    if (VkResult e = vkCreateBuffer(h_.device, &bci, nullptr, &b.buffer); e != VK_SUCCESS)
        return fail(vk::describe("vkCreateBuffer", e));
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(h_.device, b.buffer, &req);
    if (!(req.memoryTypeBits & (1u << memoryType_))) {
        vkDestroyBuffer(h_.device, b.buffer, nullptr);
        return fail("storage buffers cannot live in host-visible memory on this device");
    }
    VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    mai.allocationSize = req.size;
    mai.memoryTypeIndex = memoryType_;
    if (VkResult e = vkAllocateMemory(h_.device, &mai, nullptr, &b.memory); e != VK_SUCCESS) {
        vkDestroyBuffer(h_.device, b.buffer, nullptr);
        return fail(vk::describe((std::string("allocating ") + std::to_string(req.size >> 20) + " MiB for " + n).c_str(), e));
    }
    VkResult e = vkBindBufferMemory(h_.device, b.buffer, b.memory, 0);
    if (e == VK_SUCCESS)
        e = vkMapMemory(h_.device, b.memory, 0, VK_WHOLE_SIZE, 0, &b.mapped);
    if (e != VK_SUCCESS) {
        destroyBuffer(b);
        return fail(vk::describe("binding or mapping buffer memory", e));
    }
    name(VK_OBJECT_TYPE_BUFFER, b.buffer, n);
    name(VK_OBJECT_TYPE_DEVICE_MEMORY, b.memory, n);
    return b;
}

void Renderer::destroyBuffer(GpuBuffer& b)
{
    if (b.buffer)
        vkDestroyBuffer(h_.device, b.buffer, nullptr);
    if (b.memory)
        vkFreeMemory(h_.device, b.memory, nullptr);
    b = GpuBuffer{};
}

Result<GpuVolume> Renderer::createVolume(const Volume& vol, std::uint64_t maxBrickSamples)
{
    const std::uint64_t count = vol.sampleCount();
    if (count == 0 || count != vol.lattice.sampleCount())
        return fail("volume data does not match its lattice");
    const std::size_t bytes = vol.byteSize();
    const std::uint64_t width = bytes / count;
    const VkFormat format = width == 1 ? VK_FORMAT_R8_UINT : width == 2 ? VK_FORMAT_R16_UINT : VK_FORMAT_R32_UINT;
    VkFormatProperties fp{};
    vkGetPhysicalDeviceFormatProperties(h_.physicalDevice, format, &fp);
    if (!(fp.bufferFeatures & VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT))
        return fail("the device cannot read " + std::string(voxelTypeName(vol.type())) +
                    " samples from a uniform texel buffer");
    // Bricks of a power of two of samples (the shader splits an index with a shift), as large as
    // one texel buffer allows.
    std::uint64_t limit = props_.limits.maxTexelBufferElements;
    if (maxBrickSamples > 0)
        limit = std::min<std::uint64_t>(limit, maxBrickSamples);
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
    ++liveObjects_; // from here on destroyVolume() releases whatever was made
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
        auto buf = createBuffer(n * width, label.c_str(), VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
        if (!buf)
            return fails(buf.error());
        v.bricks[b] = *buf;
        std::memcpy(buf->mapped, src + first * width, n * width);
        VkBufferViewCreateInfo vci{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
        vci.buffer = buf->buffer;
        vci.format = format;
        vci.offset = 0;
        vci.range = VK_WHOLE_SIZE;
        if (VkResult e = vkCreateBufferView(h_.device, &vci, nullptr, &v.views[b]); e != VK_SUCCESS)
            return fails(vk::describe("vkCreateBufferView", e));
        name(VK_OBJECT_TYPE_BUFFER_VIEW, v.views[b], (label + ".view").c_str());
    }
    return v;
}

void Renderer::destroyVolume(GpuVolume& v)
{
    if (v.brickCount == 0)
        return;
    for (int b = 0; b < v.brickCount; ++b) {
        if (v.views[b])
            vkDestroyBufferView(h_.device, v.views[b], nullptr);
        destroyBuffer(v.bricks[b]);
    }
    v = GpuVolume{};
    --liveObjects_;
}

Result<GpuFrame> Renderer::createFrame(const GpuVolume& vol, const Frame& frame, Scheme scheme, bool timestamps)
{
    if (voxelCode(vol.type) != frame.params.features.w)
        return fail("the frame was prepared for " + std::to_string(frame.params.features.w) +
                    "-coded voxels, the volume holds " + std::string(voxelTypeName(vol.type)));
    if (frame.params.macro.w > 0 &&
        frame.cells.size() != std::size_t(frame.params.macro.x) * std::size_t(frame.params.macro.y) *
                                  std::size_t(frame.params.macro.z))
        return fail("the frame's macrocell table does not match its grid");
    auto p = pipeline(vol, scheme, frame);
    if (!p)
        return fail(p.error());
    GpuFrame f;
    f.variant = variantOf(vol, frame).key();
    f.pipeline = *p;
    f.width = frame.params.image.x;
    f.height = frame.params.image.y;
    f.scheme = scheme;
    const VkDeviceSize pixels = VkDeviceSize(f.width) * VkDeviceSize(f.height);
    const VkDeviceSize limit = props_.limits.maxStorageBufferRange;
    if (pixels * sizeof(glm::vec4) > limit)
        return fail("image of " + std::to_string(f.width) + "x" + std::to_string(f.height) +
                    " exceeds this device's maxStorageBufferRange");
    ++liveObjects_; // from here on destroyFrame() releases whatever was made
    f.live = true;
    auto fails = [&](const std::string& why) -> Result<GpuFrame> {
        destroyFrame(f);
        return fail(why);
    };
    auto make = [&](GpuBuffer& dst, VkDeviceSize size, const char* n) {
        auto b = createBuffer(size, n);
        if (!b)
            return Result<void>(fail(b.error()));
        dst = *b;
        return Result<void>();
    };
    if (auto e = make(f.params, sizeof(sh::RenderParams), "bccray.frame.params"); !e)
        return fails(e.error());
    if (auto e = make(f.tf, frame.tf.entries.size() * sizeof(glm::vec4), "bccray.frame.transfer"); !e)
        return fails(e.error());
    if (auto e = make(f.pixels, pixels * sizeof(glm::vec4), "bccray.frame.pixels"); !e)
        return fails(e.error());
    if (auto e = make(f.counts, 2 * pixels * sizeof(std::uint32_t), "bccray.frame.counts"); !e)
        return fails(e.error());
    if (auto e = make(f.cells, frame.cells.size() * sizeof(float), "bccray.frame.macrocells"); !e)
        return fails(e.error());
    std::memcpy(f.params.mapped, &frame.params, sizeof(sh::RenderParams));
    std::memcpy(f.tf.mapped, frame.tf.entries.data(), frame.tf.entries.size() * sizeof(glm::vec4));
    if (!frame.cells.empty())
        std::memcpy(f.cells.mapped, frame.cells.data(), frame.cells.size() * sizeof(float));

    const GpuBuffer* bufs[kRaycastBindings] = {&f.params, nullptr, &f.tf, &f.pixels, &f.counts, &f.cells};
    if (auto e = allocateSet(raycast_, bufs, vol, &f.pool, &f.set, "bccray.frame.set"); !e)
        return fails(e.error());

    if (timestamps) {
        VkQueryPoolCreateInfo qpi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
        qpi.queryType = VK_QUERY_TYPE_TIMESTAMP;
        qpi.queryCount = 2;
        if (VkResult e = vkCreateQueryPool(h_.device, &qpi, nullptr, &f.timestamps); e != VK_SUCCESS)
            return fails(vk::describe("vkCreateQueryPool", e));
        name(VK_OBJECT_TYPE_QUERY_POOL, f.timestamps, "bccray.frame.timestamps");
    }
    return f;
}

void Renderer::destroyFrame(GpuFrame& f)
{
    if (!f.live)
        return;
    if (f.timestamps)
        vkDestroyQueryPool(h_.device, f.timestamps, nullptr);
    if (f.pool)
        vkDestroyDescriptorPool(h_.device, f.pool, nullptr);
    destroyBuffer(f.params);
    destroyBuffer(f.tf);
    destroyBuffer(f.pixels);
    destroyBuffer(f.counts);
    destroyBuffer(f.cells);
    f = GpuFrame{};
    --liveObjects_;
}

void Renderer::recordRender(VkCommandBuffer cmd, const GpuFrame& f, bool warmup) const
{
    const bool timed = f.timestamps != VK_NULL_HANDLE && !warmup;
    if (timed) {
        vkCmdResetQueryPool(cmd, f.timestamps, 0, 2);
        vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, f.timestamps, 0);
    }
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, f.pipeline);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, raycast_.layout, 0, 1, &f.set, 0, nullptr);
    const std::uint32_t gx = warmup ? 1 : (std::uint32_t(f.width) + kGroupSize - 1) / kGroupSize;
    const std::uint32_t gy = warmup ? 1 : (std::uint32_t(f.height) + kGroupSize - 1) / kGroupSize;
    vkCmdDispatch(cmd, gx, gy, 1);
    if (timed)
        vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, f.timestamps, 1);
    recordHostReadBarrier(cmd);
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
    Variant pv;
    pv.voxelType = voxelCode(vol.type);
    pv.bricks = vol.brickCount;
    pv.brickShift = vol.brickShift;
    auto pipe = kernelPipeline(probe_, scheme, pv);
    if (!pipe)
        return fail(pipe.error());
    if (capacity == 0 || capacity > maxProbeBatch())
        return fail("probe batch of " + std::to_string(capacity) + " points is outside 1.." + std::to_string(maxProbeBatch()));
    GpuProbe p;
    p.scheme = scheme;
    p.pipeline = *pipe;
    p.capacity = capacity;
    p.live = true;
    ++liveObjects_;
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
        auto made = createBuffer(b.size, b.n);
        if (!made)
            return fails(made.error());
        *b.dst = *made;
    }
    std::memcpy(p.params.mapped, &params, sizeof(sh::RenderParams));
    const GpuBuffer* set[kProbeBindings] = {&p.params, nullptr, &p.points, &p.values};
    if (auto e = allocateSet(probe_, set, vol, &p.pool, &p.set, "bccray.probe.set"); !e)
        return fails(e.error());
    return p;
}

void Renderer::destroyProbe(GpuProbe& p)
{
    if (!p.live)
        return;
    if (p.pool)
        vkDestroyDescriptorPool(h_.device, p.pool, nullptr);
    destroyBuffer(p.params);
    destroyBuffer(p.points);
    destroyBuffer(p.values);
    p = GpuProbe{};
    --liveObjects_;
}

void Renderer::setProbePoints(GpuProbe& p, const glm::vec3* points, std::size_t count) const
{
    p.count = std::min(count, p.capacity);
    auto* dst = static_cast<glm::vec4*>(p.points.mapped);
    for (std::size_t i = 0; i < p.count; ++i)
        dst[i] = glm::vec4(points[i], 1.0f);
    auto* params = static_cast<sh::RenderParams*>(p.params.mapped);
    params->image.x = int(p.count);
}

void Renderer::recordProbe(VkCommandBuffer cmd, const GpuProbe& p) const
{
    const std::uint32_t groups = std::uint32_t((p.count + kProbeGroupSize - 1) / kProbeGroupSize);
    const std::uint32_t gx = std::min(groups, props_.limits.maxComputeWorkGroupCount[0]);
    const std::uint32_t gy = gx == 0 ? 0 : (groups + gx - 1) / gx;
    if (groups == 0)
        return;
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.pipeline);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, probe_.layout, 0, 1, &p.set, 0, nullptr);
    vkCmdDispatch(cmd, gx, gy, 1);
    recordHostReadBarrier(cmd);
}

const float* Renderer::probeValues(const GpuProbe& p) const
{
    return static_cast<const float*>(p.values.mapped);
}

RenderOutput Renderer::readback(const GpuFrame& f) const
{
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
}

Result<double> Renderer::renderMilliseconds(const GpuFrame& f) const
{
    if (!f.timestamps)
        return fail("frame has no timestamp queries");
    std::uint64_t ts[2] = {0, 0};
    VkResult e = vkGetQueryPoolResults(h_.device, f.timestamps, 0, 2, sizeof(ts), ts, sizeof(std::uint64_t),
                                       VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT);
    if (e != VK_SUCCESS)
        return fail(vk::describe("vkGetQueryPoolResults", e));
    // Only timestampValidBits of a timestamp are meaningful; the difference wraps within them.
    const std::uint64_t mask = timestampBits_ >= 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << timestampBits_) - 1;
    return double((ts[1] - ts[0]) & mask) * double(props_.limits.timestampPeriod) * 1e-6;
}

} // namespace bccray
