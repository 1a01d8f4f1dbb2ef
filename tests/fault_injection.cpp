// fault_injection.cpp - the interposer of fault_injection.hpp: a function per device call that
// can fail, counting its calls, failing the armed one.
#include "fault_injection.hpp"

#include <cstdint>

namespace bccray::test::faults {

const char* const kFnNames[FnCount] = {
    "vkAllocateMemory",         "vkCreateBuffer",         "vkCreateBufferView",   "vkMapMemory",
    "vkCreateDescriptorPool",   "vkAllocateDescriptorSets", "vkCreateShaderModule", "vkCreateComputePipelines",
    "vkCreateQueryPool",        "vkCreateCommandPool",    "vkCreateFence",        "vkQueueSubmit",
    "vkWaitForFences",          "vkGetQueryPoolResults",  "vkCreateDescriptorSetLayout",
    "vkCreatePipelineLayout",   "vkCreatePipelineCache",  "vkBindBufferMemory",   "vkAllocateCommandBuffers",
    "vkBeginCommandBuffer",     "vkEndCommandBuffer",     "vkResetFences",        "vkResetCommandBuffer",
    "vkCreateImage",            "vkCreateImageView",      "vkBindImageMemory",    "vkCreateSampler"};

// What a failing call returns: out of device memory for allocations, out of host memory for
// the other objects, device lost for the queue, the fence and the queries.
VkResult failureOf(Fn f)
{
    switch (f) {
    case AllocateMemory:
    case MapMemory:
    case BindBufferMemory:
    case BindImageMemory:
        return VK_ERROR_OUT_OF_DEVICE_MEMORY;
    case QueueSubmit:
    case WaitForFences:
    case GetQueryPoolResults:
        return VK_ERROR_DEVICE_LOST;
    case AllocateDescriptorSets:
        return VK_ERROR_OUT_OF_POOL_MEMORY;
    default:
        return VK_ERROR_OUT_OF_HOST_MEMORY;
    }
}

Injector g_inj;

namespace {

// A failed vkCreate* leaves its output undefined: the interposer writes a handle value that no
// object has, so that code which keeps it (and later destroys it) is caught by the layer.
template <class H>
void poison(H* out)
{
    *out = reinterpret_cast<H>(std::uintptr_t(0xBADC0DE0));
}

// A vkCreate* or vkAllocate* call of one object (device, create info, allocator, handle out):
// fails as `F` is armed, leaving a poisoned handle, or calls the driver's.
template <Fn F, class Info, class H>
VKAPI_ATTR VkResult VKAPI_CALL iCreate(VkDevice d, const Info* i, const VkAllocationCallbacks* a, H* out)
{
    if (g_inj.fails(F)) {
        poison(out);
        return failureOf(F);
    }
    using Next = VkResult(VKAPI_PTR*)(VkDevice, const Info*, const VkAllocationCallbacks*, H*);
    return g_inj.next<Next>(kFnNames[F])(d, i, a, out);
}
VKAPI_ATTR VkResult VKAPI_CALL iMapMemory(VkDevice d, VkDeviceMemory m, VkDeviceSize o, VkDeviceSize s,
                                          VkMemoryMapFlags f, void** p)
{
    if (g_inj.fails(MapMemory))
        return failureOf(MapMemory);
    return g_inj.next<PFN_vkMapMemory>("vkMapMemory")(d, m, o, s, f, p);
}
VKAPI_ATTR VkResult VKAPI_CALL iAllocateDescriptorSets(VkDevice d, const VkDescriptorSetAllocateInfo* i,
                                                       VkDescriptorSet* s)
{
    if (g_inj.fails(AllocateDescriptorSets)) {
        for (std::uint32_t k = 0; k < i->descriptorSetCount; ++k)
            poison(&s[k]);
        return failureOf(AllocateDescriptorSets);
    }
    return g_inj.next<PFN_vkAllocateDescriptorSets>("vkAllocateDescriptorSets")(d, i, s);
}
VKAPI_ATTR VkResult VKAPI_CALL iCreateComputePipelines(VkDevice d, VkPipelineCache c, std::uint32_t n,
                                                       const VkComputePipelineCreateInfo* i,
                                                       const VkAllocationCallbacks* a, VkPipeline* p)
{
    if (g_inj.fails(CreateComputePipelines)) {
        for (std::uint32_t k = 0; k < n; ++k)
            p[k] = VK_NULL_HANDLE;
        return failureOf(CreateComputePipelines);
    }
    return g_inj.next<PFN_vkCreateComputePipelines>("vkCreateComputePipelines")(d, c, n, i, a, p);
}
VKAPI_ATTR VkResult VKAPI_CALL iQueueSubmit(VkQueue q, std::uint32_t n, const VkSubmitInfo* s, VkFence f)
{
    if (g_inj.fails(QueueSubmit))
        return failureOf(QueueSubmit);
    return g_inj.next<PFN_vkQueueSubmit>("vkQueueSubmit")(q, n, s, f);
}
// Device loss while waiting: the work has run (the real wait comes first), so that the objects
// the caller releases next are no longer in use, as after a real loss.
VKAPI_ATTR VkResult VKAPI_CALL iWaitForFences(VkDevice d, std::uint32_t n, const VkFence* f, VkBool32 all,
                                              std::uint64_t t)
{
    const VkResult r = g_inj.next<PFN_vkWaitForFences>("vkWaitForFences")(d, n, f, all, t);
    if (g_inj.fails(WaitForFences))
        return failureOf(WaitForFences);
    return r;
}
VKAPI_ATTR VkResult VKAPI_CALL iGetQueryPoolResults(VkDevice d, VkQueryPool q, std::uint32_t first, std::uint32_t n,
                                                    std::size_t size, void* data, VkDeviceSize stride,
                                                    VkQueryResultFlags flags)
{
    if (g_inj.fails(GetQueryPoolResults))
        return failureOf(GetQueryPoolResults);
    return g_inj.next<PFN_vkGetQueryPoolResults>("vkGetQueryPoolResults")(d, q, first, n, size, data, stride, flags);
}


VKAPI_ATTR VkResult VKAPI_CALL iBindBufferMemory(VkDevice d, VkBuffer b, VkDeviceMemory m, VkDeviceSize o)
{
    if (g_inj.fails(BindBufferMemory))
        return failureOf(BindBufferMemory);
    return g_inj.next<PFN_vkBindBufferMemory>("vkBindBufferMemory")(d, b, m, o);
}
VKAPI_ATTR VkResult VKAPI_CALL iAllocateCommandBuffers(VkDevice d, const VkCommandBufferAllocateInfo* i,
                                                       VkCommandBuffer* c)
{
    if (g_inj.fails(AllocateCommandBuffers)) {
        for (std::uint32_t k = 0; k < i->commandBufferCount; ++k)
            c[k] = VK_NULL_HANDLE;
        return failureOf(AllocateCommandBuffers);
    }
    return g_inj.next<PFN_vkAllocateCommandBuffers>("vkAllocateCommandBuffers")(d, i, c);
}
VKAPI_ATTR VkResult VKAPI_CALL iBeginCommandBuffer(VkCommandBuffer c, const VkCommandBufferBeginInfo* i)
{
    if (g_inj.fails(BeginCommandBuffer))
        return failureOf(BeginCommandBuffer);
    return g_inj.next<PFN_vkBeginCommandBuffer>("vkBeginCommandBuffer")(c, i);
}
VKAPI_ATTR VkResult VKAPI_CALL iEndCommandBuffer(VkCommandBuffer c)
{
    // The real end first: a command buffer left recording could not be reset or freed cleanly.
    const VkResult r = g_inj.next<PFN_vkEndCommandBuffer>("vkEndCommandBuffer")(c);
    if (g_inj.fails(EndCommandBuffer))
        return failureOf(EndCommandBuffer);
    return r;
}
VKAPI_ATTR VkResult VKAPI_CALL iResetFences(VkDevice d, std::uint32_t n, const VkFence* f)
{
    if (g_inj.fails(ResetFences))
        return failureOf(ResetFences);
    return g_inj.next<PFN_vkResetFences>("vkResetFences")(d, n, f);
}
VKAPI_ATTR VkResult VKAPI_CALL iBindImageMemory(VkDevice d, VkImage im, VkDeviceMemory m, VkDeviceSize o)
{
    if (g_inj.fails(BindImageMemory))
        return failureOf(BindImageMemory);
    return g_inj.next<PFN_vkBindImageMemory>("vkBindImageMemory")(d, im, m, o);
}

VKAPI_ATTR VkResult VKAPI_CALL iResetCommandBuffer(VkCommandBuffer c, VkCommandBufferResetFlags f)
{
    if (g_inj.fails(ResetCommandBuffer))
        return failureOf(ResetCommandBuffer);
    return g_inj.next<PFN_vkResetCommandBuffer>("vkResetCommandBuffer")(c, f);
}

PFN_vkVoidFunction interposed(const char* name)
{
    static const std::map<std::string, PFN_vkVoidFunction> table = {
        {"vkAllocateMemory", reinterpret_cast<PFN_vkVoidFunction>(&iCreate<AllocateMemory, VkMemoryAllocateInfo, VkDeviceMemory>)},
        {"vkCreateBuffer", reinterpret_cast<PFN_vkVoidFunction>(&iCreate<CreateBuffer, VkBufferCreateInfo, VkBuffer>)},
        {"vkCreateBufferView", reinterpret_cast<PFN_vkVoidFunction>(&iCreate<CreateBufferView, VkBufferViewCreateInfo, VkBufferView>)},
        {"vkMapMemory", reinterpret_cast<PFN_vkVoidFunction>(&iMapMemory)},
        {"vkCreateDescriptorPool", reinterpret_cast<PFN_vkVoidFunction>(&iCreate<CreateDescriptorPool, VkDescriptorPoolCreateInfo, VkDescriptorPool>)},
        {"vkAllocateDescriptorSets", reinterpret_cast<PFN_vkVoidFunction>(&iAllocateDescriptorSets)},
        {"vkCreateShaderModule", reinterpret_cast<PFN_vkVoidFunction>(&iCreate<CreateShaderModule, VkShaderModuleCreateInfo, VkShaderModule>)},
        {"vkCreateComputePipelines", reinterpret_cast<PFN_vkVoidFunction>(&iCreateComputePipelines)},
        {"vkCreateQueryPool", reinterpret_cast<PFN_vkVoidFunction>(&iCreate<CreateQueryPool, VkQueryPoolCreateInfo, VkQueryPool>)},
        {"vkCreateCommandPool", reinterpret_cast<PFN_vkVoidFunction>(&iCreate<CreateCommandPool, VkCommandPoolCreateInfo, VkCommandPool>)},
        {"vkCreateFence", reinterpret_cast<PFN_vkVoidFunction>(&iCreate<CreateFence, VkFenceCreateInfo, VkFence>)},
        {"vkQueueSubmit", reinterpret_cast<PFN_vkVoidFunction>(&iQueueSubmit)},
        {"vkWaitForFences", reinterpret_cast<PFN_vkVoidFunction>(&iWaitForFences)},
        {"vkGetQueryPoolResults", reinterpret_cast<PFN_vkVoidFunction>(&iGetQueryPoolResults)},
        {"vkCreateDescriptorSetLayout", reinterpret_cast<PFN_vkVoidFunction>(&iCreate<CreateDescriptorSetLayout, VkDescriptorSetLayoutCreateInfo, VkDescriptorSetLayout>)},
        {"vkCreatePipelineLayout", reinterpret_cast<PFN_vkVoidFunction>(&iCreate<CreatePipelineLayout, VkPipelineLayoutCreateInfo, VkPipelineLayout>)},
        {"vkCreatePipelineCache", reinterpret_cast<PFN_vkVoidFunction>(&iCreate<CreatePipelineCache, VkPipelineCacheCreateInfo, VkPipelineCache>)},
        {"vkBindBufferMemory", reinterpret_cast<PFN_vkVoidFunction>(&iBindBufferMemory)},
        {"vkAllocateCommandBuffers", reinterpret_cast<PFN_vkVoidFunction>(&iAllocateCommandBuffers)},
        {"vkBeginCommandBuffer", reinterpret_cast<PFN_vkVoidFunction>(&iBeginCommandBuffer)},
        {"vkEndCommandBuffer", reinterpret_cast<PFN_vkVoidFunction>(&iEndCommandBuffer)},
        {"vkResetFences", reinterpret_cast<PFN_vkVoidFunction>(&iResetFences)},
        {"vkResetCommandBuffer", reinterpret_cast<PFN_vkVoidFunction>(&iResetCommandBuffer)},
        {"vkCreateImage", reinterpret_cast<PFN_vkVoidFunction>(&iCreate<CreateImage, VkImageCreateInfo, VkImage>)},
        {"vkCreateImageView", reinterpret_cast<PFN_vkVoidFunction>(&iCreate<CreateImageView, VkImageViewCreateInfo, VkImageView>)},
        {"vkBindImageMemory", reinterpret_cast<PFN_vkVoidFunction>(&iBindImageMemory)},
        {"vkCreateSampler", reinterpret_cast<PFN_vkVoidFunction>(&iCreate<CreateSampler, VkSamplerCreateInfo, VkSampler>)},
    };
    auto it = table.find(name);
    return it == table.end() ? nullptr : it->second;
}

VKAPI_ATTR PFN_vkVoidFunction VKAPI_CALL injectDeviceProcAddr(VkDevice d, const char* name)
{
    PFN_vkVoidFunction real = g_inj.realDeviceProcAddr(d, name);
    if (PFN_vkVoidFunction mine = interposed(name); mine && real) {
        g_inj.real[name] = real;
        return mine;
    }
    return real;
}

} // namespace

VKAPI_ATTR PFN_vkVoidFunction VKAPI_CALL injectInstanceProcAddr(VkInstance inst, const char* name)
{
    if (std::strcmp(name, "vkGetDeviceProcAddr") == 0) {
        g_inj.realDeviceProcAddr = reinterpret_cast<PFN_vkGetDeviceProcAddr>(vkGetInstanceProcAddr(inst, name));
        return reinterpret_cast<PFN_vkVoidFunction>(&injectDeviceProcAddr);
    }
    return vkGetInstanceProcAddr(inst, name);
}

Volume faultVolume()
{
    auto v = synthMarschnerLobb(Grid::BCC, 12);
    REQUIRE(v.ok());
    return std::move(*v);
}

Frame faultFrame(const Volume& vol)
{
    RenderSettings rs;
    rs.width = 16;
    rs.height = 12;
    rs.camera = orbitCamera(vol, OrbitView{});
    TransferFunction tf = TransferFunction::defaultPreset();
    auto f = prepareFrame(vol, tf, rs, Scheme::BCCSheared);
    REQUIRE(f.ok());
    return std::move(*f);
}

} // namespace bccray::test::faults
