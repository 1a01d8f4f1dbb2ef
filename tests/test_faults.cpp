// Failures injected under the renderer and the submit layer (issue 7: "device loss and
// out-of-memory during a render return an error, not a crash"). The session's
// vkGetInstanceProcAddr (ContextOptions::getInstanceProcAddr, DeviceHandles::getInstanceProcAddr)
// is an interposer that passes every call on to the loader, except the n-th call of one
// function, which fails with the code a driver would return. Every failure must come back as an
// error naming the call and the code, leave no object alive (the validation layer reports leaks
// at vkDestroyDevice), and leave the renderer usable: the next render equals the CPU's.
#include <doctest/doctest.h>

#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "support.hpp"
#include "vk_util.hpp"

using namespace bccray;

namespace {

// The functions that can fail, and how.
enum Fn
{
    AllocateMemory,
    CreateBuffer,
    CreateBufferView,
    MapMemory,
    CreateDescriptorPool,
    AllocateDescriptorSets,
    CreateShaderModule,
    CreateComputePipelines,
    CreateQueryPool,
    CreateCommandPool,
    CreateFence,
    QueueSubmit,
    WaitForFences,
    GetQueryPoolResults,
    CreateDescriptorSetLayout,
    CreatePipelineLayout,
    CreatePipelineCache,
    BindBufferMemory,
    AllocateCommandBuffers,
    BeginCommandBuffer,
    EndCommandBuffer,
    ResetFences,
    ResetCommandBuffer,
    FnCount
};

const char* const kFnNames[FnCount] = {
    "vkAllocateMemory",         "vkCreateBuffer",         "vkCreateBufferView",   "vkMapMemory",
    "vkCreateDescriptorPool",   "vkAllocateDescriptorSets", "vkCreateShaderModule", "vkCreateComputePipelines",
    "vkCreateQueryPool",        "vkCreateCommandPool",    "vkCreateFence",        "vkQueueSubmit",
    "vkWaitForFences",          "vkGetQueryPoolResults",  "vkCreateDescriptorSetLayout",
    "vkCreatePipelineLayout",   "vkCreatePipelineCache",  "vkBindBufferMemory",   "vkAllocateCommandBuffers",
    "vkBeginCommandBuffer",     "vkEndCommandBuffer",     "vkResetFences",        "vkResetCommandBuffer"};

// What a failing call returns: out of device memory for allocations, out of host memory for
// the other objects, device lost for the queue, the fence and the queries.
VkResult failureOf(Fn f)
{
    switch (f) {
    case AllocateMemory:
    case MapMemory:
    case BindBufferMemory:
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

// The interposer's state (the functions it hands out are plain C functions).
struct Injector
{
    PFN_vkGetDeviceProcAddr realDeviceProcAddr = nullptr;
    std::map<std::string, PFN_vkVoidFunction> real;
    int calls[FnCount] = {};
    Fn failing = FnCount; // none
    int failAt = -1;      // the index of the call of `failing` that fails

    void arm(Fn f, int n)
    {
        std::memset(calls, 0, sizeof(calls));
        failing = f;
        failAt = n;
    }
    void disarm() { arm(FnCount, -1); }
    // Counts the call; true if it is the one to fail.
    bool fails(Fn f) { return calls[f]++ == failAt && failing == f; }
    template <class P>
    P next(const char* name)
    {
        return reinterpret_cast<P>(real.at(name));
    }
};
Injector g_inj;

// A failed vkCreate* leaves its output undefined: the interposer writes a handle value that no
// object has, so that code which keeps it (and later destroys it) is caught by the layer.
template <class H>
void poison(H* out)
{
    *out = reinterpret_cast<H>(std::uintptr_t(0xBADC0DE0));
}

VKAPI_ATTR VkResult VKAPI_CALL iAllocateMemory(VkDevice d, const VkMemoryAllocateInfo* i, const VkAllocationCallbacks* a,
                                               VkDeviceMemory* m)
{
    if (g_inj.fails(AllocateMemory)) {
        poison(m);
        return failureOf(AllocateMemory);
    }
    return g_inj.next<PFN_vkAllocateMemory>("vkAllocateMemory")(d, i, a, m);
}
VKAPI_ATTR VkResult VKAPI_CALL iCreateBuffer(VkDevice d, const VkBufferCreateInfo* i, const VkAllocationCallbacks* a,
                                             VkBuffer* b)
{
    if (g_inj.fails(CreateBuffer)) {
        poison(b);
        return failureOf(CreateBuffer);
    }
    return g_inj.next<PFN_vkCreateBuffer>("vkCreateBuffer")(d, i, a, b);
}
VKAPI_ATTR VkResult VKAPI_CALL iCreateBufferView(VkDevice d, const VkBufferViewCreateInfo* i,
                                                 const VkAllocationCallbacks* a, VkBufferView* v)
{
    if (g_inj.fails(CreateBufferView)) {
        poison(v);
        return failureOf(CreateBufferView);
    }
    return g_inj.next<PFN_vkCreateBufferView>("vkCreateBufferView")(d, i, a, v);
}
VKAPI_ATTR VkResult VKAPI_CALL iMapMemory(VkDevice d, VkDeviceMemory m, VkDeviceSize o, VkDeviceSize s,
                                          VkMemoryMapFlags f, void** p)
{
    if (g_inj.fails(MapMemory))
        return failureOf(MapMemory);
    return g_inj.next<PFN_vkMapMemory>("vkMapMemory")(d, m, o, s, f, p);
}
VKAPI_ATTR VkResult VKAPI_CALL iCreateDescriptorPool(VkDevice d, const VkDescriptorPoolCreateInfo* i,
                                                     const VkAllocationCallbacks* a, VkDescriptorPool* p)
{
    if (g_inj.fails(CreateDescriptorPool)) {
        poison(p);
        return failureOf(CreateDescriptorPool);
    }
    return g_inj.next<PFN_vkCreateDescriptorPool>("vkCreateDescriptorPool")(d, i, a, p);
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
VKAPI_ATTR VkResult VKAPI_CALL iCreateShaderModule(VkDevice d, const VkShaderModuleCreateInfo* i,
                                                   const VkAllocationCallbacks* a, VkShaderModule* m)
{
    if (g_inj.fails(CreateShaderModule)) {
        poison(m);
        return failureOf(CreateShaderModule);
    }
    return g_inj.next<PFN_vkCreateShaderModule>("vkCreateShaderModule")(d, i, a, m);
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
VKAPI_ATTR VkResult VKAPI_CALL iCreateQueryPool(VkDevice d, const VkQueryPoolCreateInfo* i,
                                                const VkAllocationCallbacks* a, VkQueryPool* q)
{
    if (g_inj.fails(CreateQueryPool)) {
        poison(q);
        return failureOf(CreateQueryPool);
    }
    return g_inj.next<PFN_vkCreateQueryPool>("vkCreateQueryPool")(d, i, a, q);
}
VKAPI_ATTR VkResult VKAPI_CALL iCreateCommandPool(VkDevice d, const VkCommandPoolCreateInfo* i,
                                                  const VkAllocationCallbacks* a, VkCommandPool* p)
{
    if (g_inj.fails(CreateCommandPool)) {
        poison(p);
        return failureOf(CreateCommandPool);
    }
    return g_inj.next<PFN_vkCreateCommandPool>("vkCreateCommandPool")(d, i, a, p);
}
VKAPI_ATTR VkResult VKAPI_CALL iCreateFence(VkDevice d, const VkFenceCreateInfo* i, const VkAllocationCallbacks* a,
                                            VkFence* f)
{
    if (g_inj.fails(CreateFence)) {
        poison(f);
        return failureOf(CreateFence);
    }
    return g_inj.next<PFN_vkCreateFence>("vkCreateFence")(d, i, a, f);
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

VKAPI_ATTR VkResult VKAPI_CALL iCreateDescriptorSetLayout(VkDevice d, const VkDescriptorSetLayoutCreateInfo* i,
                                                          const VkAllocationCallbacks* a, VkDescriptorSetLayout* l)
{
    if (g_inj.fails(CreateDescriptorSetLayout)) {
        poison(l);
        return failureOf(CreateDescriptorSetLayout);
    }
    return g_inj.next<PFN_vkCreateDescriptorSetLayout>("vkCreateDescriptorSetLayout")(d, i, a, l);
}
VKAPI_ATTR VkResult VKAPI_CALL iCreatePipelineLayout(VkDevice d, const VkPipelineLayoutCreateInfo* i,
                                                     const VkAllocationCallbacks* a, VkPipelineLayout* l)
{
    if (g_inj.fails(CreatePipelineLayout)) {
        poison(l);
        return failureOf(CreatePipelineLayout);
    }
    return g_inj.next<PFN_vkCreatePipelineLayout>("vkCreatePipelineLayout")(d, i, a, l);
}
VKAPI_ATTR VkResult VKAPI_CALL iCreatePipelineCache(VkDevice d, const VkPipelineCacheCreateInfo* i,
                                                    const VkAllocationCallbacks* a, VkPipelineCache* c)
{
    if (g_inj.fails(CreatePipelineCache)) {
        poison(c);
        return failureOf(CreatePipelineCache);
    }
    return g_inj.next<PFN_vkCreatePipelineCache>("vkCreatePipelineCache")(d, i, a, c);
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
VKAPI_ATTR VkResult VKAPI_CALL iResetCommandBuffer(VkCommandBuffer c, VkCommandBufferResetFlags f)
{
    if (g_inj.fails(ResetCommandBuffer))
        return failureOf(ResetCommandBuffer);
    return g_inj.next<PFN_vkResetCommandBuffer>("vkResetCommandBuffer")(c, f);
}

PFN_vkVoidFunction interposed(const char* name)
{
    static const std::map<std::string, PFN_vkVoidFunction> table = {
        {"vkAllocateMemory", reinterpret_cast<PFN_vkVoidFunction>(&iAllocateMemory)},
        {"vkCreateBuffer", reinterpret_cast<PFN_vkVoidFunction>(&iCreateBuffer)},
        {"vkCreateBufferView", reinterpret_cast<PFN_vkVoidFunction>(&iCreateBufferView)},
        {"vkMapMemory", reinterpret_cast<PFN_vkVoidFunction>(&iMapMemory)},
        {"vkCreateDescriptorPool", reinterpret_cast<PFN_vkVoidFunction>(&iCreateDescriptorPool)},
        {"vkAllocateDescriptorSets", reinterpret_cast<PFN_vkVoidFunction>(&iAllocateDescriptorSets)},
        {"vkCreateShaderModule", reinterpret_cast<PFN_vkVoidFunction>(&iCreateShaderModule)},
        {"vkCreateComputePipelines", reinterpret_cast<PFN_vkVoidFunction>(&iCreateComputePipelines)},
        {"vkCreateQueryPool", reinterpret_cast<PFN_vkVoidFunction>(&iCreateQueryPool)},
        {"vkCreateCommandPool", reinterpret_cast<PFN_vkVoidFunction>(&iCreateCommandPool)},
        {"vkCreateFence", reinterpret_cast<PFN_vkVoidFunction>(&iCreateFence)},
        {"vkQueueSubmit", reinterpret_cast<PFN_vkVoidFunction>(&iQueueSubmit)},
        {"vkWaitForFences", reinterpret_cast<PFN_vkVoidFunction>(&iWaitForFences)},
        {"vkGetQueryPoolResults", reinterpret_cast<PFN_vkVoidFunction>(&iGetQueryPoolResults)},
        {"vkCreateDescriptorSetLayout", reinterpret_cast<PFN_vkVoidFunction>(&iCreateDescriptorSetLayout)},
        {"vkCreatePipelineLayout", reinterpret_cast<PFN_vkVoidFunction>(&iCreatePipelineLayout)},
        {"vkCreatePipelineCache", reinterpret_cast<PFN_vkVoidFunction>(&iCreatePipelineCache)},
        {"vkBindBufferMemory", reinterpret_cast<PFN_vkVoidFunction>(&iBindBufferMemory)},
        {"vkAllocateCommandBuffers", reinterpret_cast<PFN_vkVoidFunction>(&iAllocateCommandBuffers)},
        {"vkBeginCommandBuffer", reinterpret_cast<PFN_vkVoidFunction>(&iBeginCommandBuffer)},
        {"vkEndCommandBuffer", reinterpret_cast<PFN_vkVoidFunction>(&iEndCommandBuffer)},
        {"vkResetFences", reinterpret_cast<PFN_vkVoidFunction>(&iResetFences)},
        {"vkResetCommandBuffer", reinterpret_cast<PFN_vkVoidFunction>(&iResetCommandBuffer)},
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

// A validated session whose every device call goes through the injector; its messages survive
// the session (leak reports arrive while the device is destroyed).
struct FaultSession
{
    std::shared_ptr<std::vector<std::string>> log = std::make_shared<std::vector<std::string>>();
    std::unique_ptr<VulkanSession> s;

    explicit FaultSession(bool stageUploads)
    {
        ContextOptions o;
        o.validation = true;
        o.getInstanceProcAddr = &injectInstanceProcAddr;
        o.messageLog = log;
        RendererOptions ro;
        ro.stageUploads = stageUploads;
        auto opened = VulkanSession::open(o, ro);
        REQUIRE_MESSAGE(opened.ok(), opened.error());
        s = std::make_unique<VulkanSession>(std::move(*opened));
    }
    void close()
    {
        s.reset();
        for (const std::string& m : *log)
            FAIL_CHECK("validation layer: " << m);
        log->clear();
    }
};

} // namespace

TEST_CASE("every failing call of a render, one at a time, returns its error and leaks nothing")
{
    if (!test::vulkan())
        return;
    const Volume vol = faultVolume();
    const Frame frame = faultFrame(vol);
    const RenderOutput cpu = renderCpu(vol, frame, Scheme::BCCSheared);
    for (bool staged : {false, true}) {
        CAPTURE(staged);
        FaultSession fs(staged);
        // A first render creates the pipelines (a pipeline failure is tested below); then the
        // calls of one render are counted.
        g_inj.disarm();
        auto first = renderVulkan(*fs.s, vol, frame);
        REQUIRE_MESSAGE(first.ok(), first.error());
        g_inj.disarm();
        REQUIRE(renderVulkan(*fs.s, vol, frame).ok());
        int counted[FnCount];
        std::memcpy(counted, g_inj.calls, sizeof(counted));
        CHECK(counted[AllocateMemory] >= 6);
        CHECK(counted[QueueSubmit] >= 2);
        int injected = 0;
        for (int f = 0; f < FnCount; ++f) {
            for (int n = 0; n < counted[f]; ++n) {
                CAPTURE(kFnNames[f]);
                CAPTURE(n);
                g_inj.arm(Fn(f), n);
                auto r = renderVulkan(*fs.s, vol, frame);
                g_inj.disarm();
                REQUIRE_FALSE(r.ok());
                ++injected;
                CHECK_MESSAGE(r.error().find(vk::resultName(failureOf(Fn(f)))) != std::string::npos, r.error());
                CHECK(r.code() == vk::errorCode(failureOf(Fn(f))));
                CHECK(r.vkResult() == failureOf(Fn(f)));
                CHECK(test::liveObjects(*fs.s->renderer) == 0);
                CHECK(fs.s->renderer->stats().ownedHandles == 0);
                CHECK(fs.s->renderer->stats().allocations == 0);
                // Still usable, and still right.
                auto again = renderVulkan(*fs.s, vol, frame);
                REQUIRE_MESSAGE(again.ok(), again.error());
                CHECK(test::compareImages(cpu, again->output).maxFloat == 0.0f);
            }
        }
        MESSAGE("staged " << staged << ": " << injected << " injected failures, each an error");
        CHECK(injected >= 15);
        fs.close();
    }
}

namespace {

// The embedding path under failures: the volume uploaded by copies recorded into the
// application's command buffer (staged), an rgba32f storage image of the application's as the
// target, a render, then the frame updated to another view with adaptive sampling (its
// transfer-function table grows) and rendered again. Returns the image of the second render,
// read from the target, or the first error; releases everything either way.
Result<std::vector<float>> embeddedRender(VulkanSession& s, const Volume& vol, const Frame& first, const Frame& second)
{
    Renderer& r = *s.renderer;
    const Context& ctx = *s.context;
    const int w = first.params.image.x, h = first.params.image.y;
    VkImageCreateInfo ici{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
    ici.imageType = VK_IMAGE_TYPE_2D;
    ici.format = VK_FORMAT_R32G32B32A32_SFLOAT;
    ici.extent = {std::uint32_t(w), std::uint32_t(h), 1};
    ici.mipLevels = ici.arrayLayers = 1;
    ici.samples = VK_SAMPLE_COUNT_1_BIT;
    ici.tiling = VK_IMAGE_TILING_LINEAR; // read back through a mapping
    ici.usage = VK_IMAGE_USAGE_STORAGE_BIT;
    VkImage image = VK_NULL_HANDLE;
    VkImageView view = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    GpuVolume gv;
    GpuFrame gf;
    auto finish = [&](Result<std::vector<float>> status) {
        r.destroyFrame(gf);
        r.destroyVolume(gv);
        vkDestroyImageView(ctx.device(), view, nullptr);
        vkDestroyImage(ctx.device(), image, nullptr);
        vkFreeMemory(ctx.device(), memory, nullptr);
        return status;
    };
    REQUIRE(vkCreateImage(ctx.device(), &ici, nullptr, &image) == VK_SUCCESS);
    VkMemoryRequirements req;
    vkGetImageMemoryRequirements(ctx.device(), image, &req);
    VkPhysicalDeviceMemoryProperties mp;
    vkGetPhysicalDeviceMemoryProperties(ctx.physicalDevice(), &mp);
    VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    mai.allocationSize = req.size;
    for (std::uint32_t i = 0; i < mp.memoryTypeCount; ++i)
        if ((req.memoryTypeBits & (1u << i)) && (mp.memoryTypes[i].propertyFlags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT)) {
            mai.memoryTypeIndex = i;
            break;
        }
    REQUIRE(vkAllocateMemory(ctx.device(), &mai, nullptr, &memory) == VK_SUCCESS);
    REQUIRE(vkBindImageMemory(ctx.device(), image, memory, 0) == VK_SUCCESS);
    VkImageViewCreateInfo vci{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vci.image = image;
    vci.viewType = VK_IMAGE_VIEW_TYPE_2D;
    vci.format = ici.format;
    vci.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    REQUIRE(vkCreateImageView(ctx.device(), &vci, nullptr, &view) == VK_SUCCESS);

    auto render = [&](bool upload, bool toGeneral) -> Result<void> {
        Result<void> inner;
        auto run = s.submitter->run([&](VkCommandBuffer cmd) {
            if (upload) {
                auto made = r.createVolume(vol, {.commands = cmd});
                if (!made) {
                    inner = made.failure();
                    return;
                }
                gv = *made;
                auto frame = r.createFrame(gv, first);
                if (!frame) {
                    inner = frame.failure();
                    return;
                }
                gf = *frame;
                if (auto e = r.setTarget(gf, RenderTarget::image(view, ici.format, w, h)); !e) {
                    inner = e;
                    return;
                }
            }
            VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
            b.dstAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
            b.oldLayout = toGeneral ? VK_IMAGE_LAYOUT_UNDEFINED : VK_IMAGE_LAYOUT_GENERAL;
            b.newLayout = VK_IMAGE_LAYOUT_GENERAL;
            b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
            b.image = image;
            b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
            vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_HOST_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 0, nullptr,
                                 0, nullptr, 1, &b);
            if (auto e = r.recordRender(cmd, gf); !e) {
                inner = e;
                return;
            }
            VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
            mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
            mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
            vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0,
                                 nullptr, 0, nullptr);
        });
        if (!inner)
            return inner;
        return run;
    };
    if (auto e = render(true, true); !e)
        return finish(e.failure());
    if (auto e = r.finishUpload(gv); !e)
        return finish(e.failure());
    if (auto e = r.updateFrame(gf, second); !e)
        return finish(e.failure());
    if (auto e = render(false, false); !e)
        return finish(e.failure());
    VkSubresourceLayout layout;
    const VkImageSubresource sub{VK_IMAGE_ASPECT_COLOR_BIT, 0, 0};
    vkGetImageSubresourceLayout(ctx.device(), image, &sub, &layout);
    void* mapped = nullptr;
    REQUIRE(vkMapMemory(ctx.device(), memory, 0, VK_WHOLE_SIZE, 0, &mapped) == VK_SUCCESS);
    std::vector<float> out(std::size_t(w) * std::size_t(h) * 4);
    for (int y = 0; y < h; ++y)
        std::memcpy(out.data() + std::size_t(y) * std::size_t(w) * 4,
                    static_cast<const char*>(mapped) + layout.offset + VkDeviceSize(y) * layout.rowPitch,
                    std::size_t(w) * 4 * sizeof(float));
    vkUnmapMemory(ctx.device(), memory);
    return finish(std::move(out));
}

} // namespace

TEST_CASE("every failing call of an embedded frame (recorded upload, image target, update in place) returns its error")
{
    if (!test::vulkan())
        return;
    const Volume vol = faultVolume();
    const Frame first = faultFrame(vol);
    RenderSettings rs;
    rs.width = first.params.image.x;
    rs.height = first.params.image.y;
    OrbitView view;
    view.azimuthDeg = 140.0;
    rs.camera = orbitCamera(vol, view);
    rs.adaptiveThreshold = 0.05;
    auto second = prepareFrame(vol, TransferFunction::defaultPreset(), rs, Scheme::BCCSheared);
    REQUIRE(second.ok());
    REQUIRE(second->tf.entries.size() > first.tf.entries.size()); // the update grows a buffer
    const RenderOutput cpu = renderCpu(vol, *second, Scheme::BCCSheared);
    std::vector<float> want;
    for (const glm::vec4& p : cpu.pixels)
        want.insert(want.end(), {p.r, p.g, p.b, p.a});

    FaultSession fs(true);
    g_inj.disarm();
    auto warm = embeddedRender(*fs.s, vol, first, *second); // creates the pipelines
    REQUIRE_MESSAGE(warm.ok(), warm.error());
    CHECK(*warm == want);
    g_inj.disarm();
    REQUIRE(embeddedRender(*fs.s, vol, first, *second).ok());
    int counted[FnCount];
    std::memcpy(counted, g_inj.calls, sizeof(counted));
    int injected = 0;
    for (int f = 0; f < FnCount; ++f) {
        for (int n = 0; n < counted[f]; ++n) {
            CAPTURE(kFnNames[f]);
            CAPTURE(n);
            g_inj.arm(Fn(f), n);
            auto r = embeddedRender(*fs.s, vol, first, *second);
            g_inj.disarm();
            REQUIRE_FALSE(r.ok());
            ++injected;
            CHECK_MESSAGE(r.error().find(vk::resultName(failureOf(Fn(f)))) != std::string::npos, r.error());
            // The code an application branches on, and the VkResult behind it.
            CHECK(r.code() == vk::errorCode(failureOf(Fn(f))));
            CHECK(r.vkResult() == failureOf(Fn(f)));
            CHECK(test::liveObjects(*fs.s->renderer) == 0);
            CHECK(fs.s->renderer->stats().ownedHandles == 0);
        }
    }
    auto again = embeddedRender(*fs.s, vol, first, *second);
    REQUIRE_MESSAGE(again.ok(), again.error());
    CHECK(*again == want);
    MESSAGE(injected << " injected failures in the embedded path, each an error");
    CHECK(injected >= 20);
    fs.close();
}

TEST_CASE("failing pipeline creation, probes and renderer creation return errors and leak nothing")
{
    if (!test::vulkan())
        return;
    const Volume vol = faultVolume();
    const Frame frame = faultFrame(vol);
    FaultSession fs(false);
    for (Fn f : {CreateShaderModule, CreateComputePipelines}) {
        CAPTURE(kFnNames[f]);
        g_inj.arm(f, 0);
        auto r = renderVulkan(*fs.s, vol, frame);
        g_inj.disarm();
        REQUIRE_FALSE(r.ok());
        CHECK(r.error().find(kFnNames[f]) != std::string::npos);
        CHECK(test::liveObjects(*fs.s->renderer) == 0);
    }
    REQUIRE(renderVulkan(*fs.s, vol, frame).ok());
    // The target pass's pipeline, made by the first setTarget of a format.
    {
        Renderer& r = *fs.s->renderer;
        auto gv = r.createVolume(vol, {.queue = fs.s->context->queue()});
        REQUIRE(gv.ok());
        auto gf = r.createFrame(*gv, frame);
        REQUIRE(gf.ok());
        // Any non-null view: the pipeline is made, and fails, before the view is written anywhere.
        const VkImageView fakeView = reinterpret_cast<VkImageView>(std::uintptr_t(0x1000));
        for (Fn f : {CreateShaderModule, CreateComputePipelines}) {
            CAPTURE(kFnNames[f]);
            g_inj.arm(f, 0);
            auto t = r.setTarget(*gf, RenderTarget::image(fakeView, VK_FORMAT_R16G16B16A16_SFLOAT,
                                                          r.frameInfo(*gf)->width, r.frameInfo(*gf)->height));
            g_inj.disarm();
            REQUIRE_FALSE(t.ok());
            CHECK(t.error().find(kFnNames[f]) != std::string::npos);
        }
        r.destroyFrame(*gf);
        r.destroyVolume(*gv);
        CHECK(r.stats().ownedHandles == 0);
    }

    // Probing: the device lost while waiting for the batch.
    const std::vector<glm::vec3> points = {{0.1f, 0.2f, 0.3f}, {0.0f, 0.0f, 0.0f}};
    g_inj.arm(WaitForFences, 0);
    auto probed = probeVulkan(*fs.s, vol, probeParams(vol, frame.shear), Scheme::BCCSheared, points);
    g_inj.disarm();
    REQUIRE_FALSE(probed.ok());
    CHECK(probed.error().find("VK_ERROR_DEVICE_LOST") != std::string::npos);
    CHECK(probed.code() == ErrorCode::device_lost);
    CHECK(test::liveObjects(*fs.s->renderer) == 0);

    // A renderer that cannot be made says why and leaves nothing behind (close() checks the
    // layer's report of objects left alive).
    DeviceHandles h{fs.s->context->instance(), fs.s->context->physicalDevice(), fs.s->context->device(),
                    fs.s->context->queueFamily()};
    h.getInstanceProcAddr = &injectInstanceProcAddr;
    g_inj.disarm();
    REQUIRE(Renderer::create(h).ok());
    int counted[FnCount];
    std::memcpy(counted, g_inj.calls, sizeof(counted));
    int injected = 0;
    for (Fn f : {CreateDescriptorSetLayout, CreatePipelineLayout, CreatePipelineCache}) {
        CHECK(counted[f] >= 1);
        for (int n = 0; n < counted[f]; ++n) {
            CAPTURE(kFnNames[f]);
            CAPTURE(n);
            g_inj.arm(f, n);
            auto made = Renderer::create(h);
            REQUIRE_FALSE(made.ok());
            CHECK(made.error().find(kFnNames[f]) != std::string::npos);
            ++injected;
        }
    }
    CHECK(injected >= 5);
    g_inj.disarm();
    fs.close();
}
