#include "frame_access.hpp"
#include "pipelines.hpp"

#include <bit>
#include <string>

#include "device.hpp"
#include "pipeline_cache.hpp"
#include "registry.hpp"
#include "spirv.hpp"
#include "vk_util.hpp"

namespace bccray {

using namespace iface;

namespace {

bool isBrickBinding(std::uint32_t binding, std::uint32_t bricksFrom)
{
    return binding == kVolumeBinding || binding >= bricksFrom;
}

} // namespace

int targetFormatIndex(VkFormat f)
{
    switch (f) {
    case VK_FORMAT_R8G8B8A8_UNORM: return BCC_TARGET_FORMAT_RGBA8;
    case VK_FORMAT_R16G16B16A16_SFLOAT: return BCC_TARGET_FORMAT_RGBA16F;
    case VK_FORMAT_R32G32B32A32_SFLOAT: return BCC_TARGET_FORMAT_RGBA32F;
    default: return -1;
    }
}

std::uint32_t Variant::key() const
{
    return std::uint32_t(adaptive) | std::uint32_t(stackAxis) << 1 | std::uint32_t(fetchBound) << 3 |
           std::uint32_t(voxelType) << 4 | std::uint32_t(mode) << 6 | std::uint32_t(shading) << 8 |
           std::uint32_t(preclass) << 9 | std::uint32_t(jitter) << 10 | std::uint32_t(skip) << 11 |
           std::uint32_t(bricks - 1) << 12 | std::uint32_t(brickShift) << 15 | std::uint32_t(latticeGradients) << 20 |
           std::uint32_t(packed) << 21 | std::uint32_t(block) << 22 | std::uint32_t(filtered) << 23;
}

int Variant::featureSet() const
{
    return sh::featureSetOf(mode, shading, preclass);
}

// The schemes whose reconstruction reads quads through fetchQuad (shaders/shared/recon_cc.h,
// recon_bcc.h): CC trilinear, and on BCC sheared trilinear and the plane schemes, whose quads lie in
// planes of the view's stack.
bool schemeReadsPackedNeighbours(Scheme s)
{
    return s == Scheme::CCTrilinear || s == Scheme::BCCSheared || s == Scheme::BCCBilinear ||
           s == Scheme::BCCBilinearMid;
}

Variant Variant::of(const Frame& frame, int bricks, int brickShift, bool packedNeighbours, bool filteredImages)
{
    const sh::RenderParams& P = detail::paramsOf(frame);
    Variant v;
    v.adaptive = P.sampling.x > 0.0f;
    v.stackAxis = P.shear.x;
    v.fetchBound = frame.fetchBound;
    v.voxelType = P.features.w;
    v.mode = P.features.x;
    v.shading = P.features.y != BCC_SHADING_NONE;
    v.latticeGradients = P.features.y == BCC_SHADING_LATTICE;
    v.packed = packedNeighbours && schemeReadsPackedNeighbours(frame.scheme());
    v.preclass = P.features.z != 0;
    v.jitter = P.jitter.x != 0;
    v.skip = P.macro.w > 0;
    v.bricks = bricks;
    v.brickShift = brickShift;
    v.block = P.ownedMin.w > 0.0f || glm::ivec3(P.storageOrigin) != glm::ivec3(0) ||
              glm::ivec3(P.storage) != glm::ivec3(P.lattice);
    v.filtered = filteredImages && schemeHasHardwareFiltering(frame.scheme()) && !v.preclass && !v.block;
    if (v.filtered)
        v.packed = false;
    return v;
}

Result<void> Pipelines::init(const Device& d, const std::string& cacheDir)
{
    d_ = &d;
    raycast.name = "raycast";
    raycast.bindings = kRaycastBindings;
    raycast.texelBindings = 1u << kRaycastTransfer | 1u << kRaycastGradients | 1u << kRaycastPacked;
    raycast.uniformBindings = 1u << kRaycastParams;
    raycast.spirv = [](int scheme, int featureSet, bool filtered) {
        return filtered ? filteredRaycastSpirv(scheme, featureSet) : raycastSpirv(scheme, featureSet);
    };
    probe.name = "probe";
    probe.bindings = kProbeBindings;
    probe.uniformBindings = 1u << kProbeParams;
    probe.spirv = [](int scheme, int, bool filtered) { return filtered ? filteredProbeSpirv(scheme) : probeSpirv(scheme); };
    VkSamplerCreateInfo sci{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
    sci.magFilter = VK_FILTER_LINEAR;
    sci.minFilter = VK_FILTER_LINEAR;
    sci.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
    sci.addressModeU = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    sci.addressModeV = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    sci.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    sci.minLod = 0.0f;
    sci.maxLod = 0.0f;
    if (VkResult e = d.vk.CreateSampler(d.device(), &sci, d.alloc, &filteredSampler); e != VK_SUCCESS) {
        filteredSampler = VK_NULL_HANDLE;
        return vk::error("vkCreateSampler", e);
    }
    d.name(VK_OBJECT_TYPE_SAMPLER, filteredSampler, "bccray.filtered.sampler");
    if (auto e = createKernel(raycast); !e)
        return e;
    if (auto e = createKernel(probe); !e)
        return e;
    VkDescriptorSetLayoutBinding b[2]{};
    b[0] = {kTargetPixels, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    b[1] = {kTargetImage, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    VkDescriptorSetLayoutCreateInfo dsl{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    dsl.bindingCount = 2;
    dsl.pBindings = b;
    if (VkResult e = d.vk.CreateDescriptorSetLayout(d.device(), &dsl, d.alloc, &targetSetLayout); e != VK_SUCCESS) {
        targetSetLayout = VK_NULL_HANDLE; // a failed create leaves the handle undefined
        return vk::error("vkCreateDescriptorSetLayout", e);
    }
    d.name(VK_OBJECT_TYPE_DESCRIPTOR_SET_LAYOUT, targetSetLayout, "bccray.target.setLayout");
    const VkPushConstantRange range{VK_SHADER_STAGE_COMPUTE_BIT, 0, 2 * sizeof(std::int32_t)};
    VkPipelineLayoutCreateInfo pl{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    pl.setLayoutCount = 1;
    pl.pSetLayouts = &targetSetLayout;
    pl.pushConstantRangeCount = 1;
    pl.pPushConstantRanges = &range;
    if (VkResult e = d.vk.CreatePipelineLayout(d.device(), &pl, d.alloc, &targetLayout); e != VK_SUCCESS) {
        targetLayout = VK_NULL_HANDLE;
        return vk::error("vkCreatePipelineLayout", e);
    }
    d.name(VK_OBJECT_TYPE_PIPELINE_LAYOUT, targetLayout, "bccray.target.layout");
    auto cache = openPipelineCache(d, cacheDir, cachePath_);
    if (!cache)
        return cache.failure();
    cache_ = *cache;
    return {};
}

void Pipelines::destroy()
{
    if (!d_)
        return;
    const Device& d = *d_;
    try {
        savePipelineCache(d, cache_, cachePath_);
    } catch (...) {
        // A cache is an optimisation; running out of memory while saving it is not an error.
    }
    destroyKernel(raycast);
    destroyKernel(probe);
    for (auto& entry : targetPipelines_)
        d.vk.DestroyPipeline(d.device(), entry.second, d.alloc);
    targetPipelines_.clear();
    if (targetLayout)
        d.vk.DestroyPipelineLayout(d.device(), targetLayout, d.alloc);
    if (targetSetLayout)
        d.vk.DestroyDescriptorSetLayout(d.device(), targetSetLayout, d.alloc);
    if (cache_)
        d.vk.DestroyPipelineCache(d.device(), cache_, d.alloc);
    if (filteredSampler)
        d.vk.DestroySampler(d.device(), filteredSampler, d.alloc);
    filteredSampler = VK_NULL_HANDLE;
    targetLayout = VK_NULL_HANDLE;
    targetSetLayout = VK_NULL_HANDLE;
    cache_ = VK_NULL_HANDLE;
    d_ = nullptr;
}

std::size_t Pipelines::count() const
{
    return raycast.pipelines.size() + probe.pipelines.size() + targetPipelines_.size();
}

VkDescriptorType Kernel::typeOf(std::uint32_t i) const
{
    if (isBrickBinding(i, bindings) || isTexel(i))
        return VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
    return isUniform(i) ? VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
}

Result<void> Pipelines::createKernel(Kernel& k)
{
    const Device& d = *d_;
    VkDescriptorSetLayoutBinding b[kMaxBindings + BCC_FILTERED_IMAGES]{};
    for (std::uint32_t i = 0; i < k.totalBindings(); ++i) {
        b[i].binding = i;
        b[i].descriptorType = k.typeOf(i);
        b[i].descriptorCount = 1;
        b[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    }
    for (std::uint32_t i = 0; i < BCC_FILTERED_IMAGES; ++i) {
        VkDescriptorSetLayoutBinding& f = b[k.filteredBinding() + i];
        f.binding = k.filteredBinding() + i;
        f.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
        f.descriptorCount = 1;
        f.stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
        f.pImmutableSamplers = &filteredSampler;
    }
    VkDescriptorSetLayoutCreateInfo dsl{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    dsl.bindingCount = k.totalBindings() + BCC_FILTERED_IMAGES;
    dsl.pBindings = b;
    if (VkResult e = d.vk.CreateDescriptorSetLayout(d.device(), &dsl, d.alloc, &k.setLayout); e != VK_SUCCESS) {
        k.setLayout = VK_NULL_HANDLE;
        return vk::error("vkCreateDescriptorSetLayout", e);
    }
    d.name(VK_OBJECT_TYPE_DESCRIPTOR_SET_LAYOUT, k.setLayout, (std::string("bccray.") + k.name + ".setLayout").c_str());
    VkPipelineLayoutCreateInfo pl{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    pl.setLayoutCount = 1;
    pl.pSetLayouts = &k.setLayout;
    if (VkResult e = d.vk.CreatePipelineLayout(d.device(), &pl, d.alloc, &k.layout); e != VK_SUCCESS) {
        k.layout = VK_NULL_HANDLE;
        return vk::error("vkCreatePipelineLayout", e);
    }
    d.name(VK_OBJECT_TYPE_PIPELINE_LAYOUT, k.layout, (std::string("bccray.") + k.name + ".layout").c_str());
    return {};
}

void Pipelines::destroyKernel(Kernel& k)
{
    const Device& d = *d_;
    for (auto& entry : k.pipelines)
        d.vk.DestroyPipeline(d.device(), entry.second, d.alloc);
    if (k.layout)
        d.vk.DestroyPipelineLayout(d.device(), k.layout, d.alloc);
    if (k.setLayout)
        d.vk.DestroyDescriptorSetLayout(d.device(), k.setLayout, d.alloc);
    k.pipelines.clear();
    k.layout = VK_NULL_HANDLE;
    k.setLayout = VK_NULL_HANDLE;
}

Result<VkPipeline> Pipelines::kernelPipeline(Kernel& k, Scheme scheme, const Variant& variant)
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
    const auto code = k.spirv(s, variant.featureSet(), variant.filtered);
    if (code.empty())
        return fail(ErrorCode::unsupported, "no SPIR-V embedded for scheme " + std::to_string(s) + " with these features" +
                                                (variant.filtered ? " and hardware filtering" : ""));
    const std::int32_t constants[kConstantCount] = {variant.adaptive ? 1 : 0, variant.stackAxis,
                                                    variant.fetchBound ? 1 : 0, variant.voxelType, variant.mode,
                                                    variant.shading ? 1 : 0, variant.preclass ? 1 : 0,
                                                    variant.jitter ? 1 : 0, variant.skip ? 1 : 0,
                                                    variant.bricks, variant.brickShift,
                                                    variant.latticeGradients ? 1 : 0, variant.packed ? 1 : 0,
                                                    variant.block ? 1 : 0};
    VkSpecializationMapEntry entries[kConstantCount];
    for (std::uint32_t i = 0; i < kConstantCount; ++i)
        entries[i] = {i, std::uint32_t(i * sizeof(std::int32_t)), sizeof(std::int32_t)};
    VkSpecializationInfo spec{};
    spec.mapEntryCount = kConstantCount;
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
                          (variant.shading ? ".shaded" : "") + (variant.latticeGradients ? ".lattice-gradients" : "") + (variant.packed ? ".packed" : "") + (variant.block ? ".block" : "") + (variant.filtered ? ".filtered" : "") +
                          (variant.preclass ? ".preclass" : "") +
                          (variant.jitter ? ".jitter" : "") + (variant.skip ? ".skip" : "") +
                          (variant.bricks > 1 ? ".bricks" + std::to_string(variant.bricks) : "");
    d_->name(VK_OBJECT_TYPE_PIPELINE, pipe, n.c_str());
    return pipe;
}

Result<VkPipeline> Pipelines::createComputePipeline(std::span<const std::uint32_t> code, VkPipelineLayout layout,
                                                    const VkSpecializationInfo* spec)
{
    const Device& d = *d_;
    VkShaderModuleCreateInfo smi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    smi.codeSize = code.size_bytes();
    smi.pCode = code.data();
    VkShaderModule module = VK_NULL_HANDLE;
    if (VkResult e = d.vk.CreateShaderModule(d.device(), &smi, d.alloc, &module); e != VK_SUCCESS)
        return vk::error("vkCreateShaderModule", e);
    VkComputePipelineCreateInfo cpi{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    cpi.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
    cpi.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    cpi.stage.module = module;
    cpi.stage.pName = "main";
    cpi.stage.pSpecializationInfo = spec;
    cpi.layout = layout;
    VkPipeline pipe = VK_NULL_HANDLE;
    VkResult e = d.vk.CreateComputePipelines(d.device(), cache_, 1, &cpi, d.alloc, &pipe);
    d.vk.DestroyShaderModule(d.device(), module, d.alloc);
    if (e != VK_SUCCESS)
        return vk::error("vkCreateComputePipelines", e);
    return pipe;
}

Result<VkPipeline> Pipelines::targetPipeline(VkFormat format)
{
    if (auto it = targetPipelines_.find(format); it != targetPipelines_.end())
        return it->second;
    const auto code = targetSpirv(targetFormatIndex(format));
    if (code.empty())
        return fail(ErrorCode::unsupported, "no target pass for image format " + std::to_string(int(format)));
    auto pipe = createComputePipeline(code, targetLayout, nullptr);
    if (!pipe)
        return pipe;
    targetPipelines_.emplace(format, *pipe);
    d_->name(VK_OBJECT_TYPE_PIPELINE, *pipe, "bccray.target");
    return pipe;
}

Result<DescriptorSet> Pipelines::allocateSet(Registry& reg, std::uint64_t owner, VkDescriptorSetLayout layout,
                                             std::span<const VkDescriptorPoolSize> sizes, const char* n) const
{
    const Device& d = *d_;
    DescriptorSet s;
    VkDescriptorPoolCreateInfo dpi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    dpi.maxSets = 1;
    dpi.poolSizeCount = std::uint32_t(sizes.size());
    dpi.pPoolSizes = sizes.data();
    if (VkResult e = d.vk.CreateDescriptorPool(d.device(), &dpi, d.alloc, &s.pool); e != VK_SUCCESS)
        return vk::error("vkCreateDescriptorPool", e);
    reg.own(owner, VK_OBJECT_TYPE_DESCRIPTOR_POOL, s.pool);
    d.name(VK_OBJECT_TYPE_DESCRIPTOR_POOL, s.pool, n);
    VkDescriptorSetAllocateInfo dai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    dai.descriptorPool = s.pool;
    dai.descriptorSetCount = 1;
    dai.pSetLayouts = &layout;
    if (VkResult e = d.vk.AllocateDescriptorSets(d.device(), &dai, &s.set); e != VK_SUCCESS) {
        reg.disown(owner, VK_OBJECT_TYPE_DESCRIPTOR_POOL, s.pool);
        d.vk.DestroyDescriptorPool(d.device(), s.pool, d.alloc);
        return vk::error("vkAllocateDescriptorSets", e);
    }
    d.name(VK_OBJECT_TYPE_DESCRIPTOR_SET, s.set, n);
    return s;
}

Result<DescriptorSet> Pipelines::allocateKernelSet(Registry& reg, std::uint64_t owner, const Kernel& k,
                                                   const char* n) const
{
    const std::uint32_t texels = std::uint32_t(std::popcount(k.texelBindings));
    const std::uint32_t uniforms = std::uint32_t(std::popcount(k.uniformBindings));
    VkDescriptorPoolSize ps[4] = {{VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, BCC_MAX_BRICKS + texels},
                                  {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, k.bindings - 1 - texels - uniforms},
                                  {VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, BCC_FILTERED_IMAGES},
                                  {VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, uniforms}};
    return allocateSet(reg, owner, k.setLayout, std::span(ps, uniforms > 0 ? 4 : 3), n);
}

void Pipelines::writeKernelSet(const Kernel& k, VkDescriptorSet set, const VkBuffer* buffers,
                               const VkBufferView* views, std::span<const VkBufferView> bricks,
                               std::span<const VkImageView> filtered) const
{
    VkDescriptorBufferInfo infos[kMaxBindings];
    VkDescriptorImageInfo images[BCC_FILTERED_IMAGES];
    VkWriteDescriptorSet writes[kMaxBindings + BCC_FILTERED_IMAGES];
    for (std::uint32_t i = 0; i < k.totalBindings(); ++i) {
        writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        writes[i].dstSet = set;
        writes[i].dstBinding = i;
        writes[i].descriptorCount = 1;
        if (isBrickBinding(i, k.bindings)) {
            // Bricks the volume does not have repeat brick 0 (the shader never reads them).
            const std::uint32_t brick = i == kVolumeBinding ? 0 : i - k.bindings + 1;
            writes[i].descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
            writes[i].pTexelBufferView = &bricks[brick < bricks.size() ? brick : 0];
        } else if (k.isTexel(i)) {
            writes[i].descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
            writes[i].pTexelBufferView = &views[i];
        } else {
            infos[i] = {buffers[i], 0, VK_WHOLE_SIZE};
            writes[i].descriptorType = k.typeOf(i);
            writes[i].pBufferInfo = &infos[i];
        }
    }
    std::uint32_t n = k.totalBindings();
    for (std::uint32_t i = 0; i < filtered.size() && i < BCC_FILTERED_IMAGES; ++i, ++n) {
        images[i] = {VK_NULL_HANDLE, filtered[i], VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
        writes[n] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        writes[n].dstSet = set;
        writes[n].dstBinding = k.filteredBinding() + i;
        writes[n].descriptorCount = 1;
        writes[n].descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
        writes[n].pImageInfo = &images[i];
    }
    d_->vk.UpdateDescriptorSets(d_->device(), n, writes, 0, nullptr);
}

} // namespace bccray
