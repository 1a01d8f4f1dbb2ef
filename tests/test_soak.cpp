// Soak test of the embedding API (issue 17): thousands of updateFrame + recordRender cycles on one
// renderer, with changing cameras, transfer functions, schemes and targets, and volumes destroyed
// and created between them. What the renderer holds must stay flat: its own accounting of device
// memory and allocations, the Vulkan handles it owns, the host memory it (and the driver, for its
// objects) allocates through the application's VkAllocationCallbacks, and the process heap
// (mallinfo2) and VK_EXT_memory_budget's heap usage where the device reports it. Validation clean.
// BCCRAY_SOAK_CYCLES sets the cycle count (default 3000, about 9 s on lavapipe; docs/embedding.md,
// "Testing the API").
#include <doctest/doctest.h>

#include <malloc.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "macrocells.hpp"
#include "support.hpp"

using namespace bccray;

namespace {

struct Sample
{
    RendererStats stats;
    long callbackLive = 0, callbackBytes = 0;
    std::size_t heap = 0; // mallinfo2().uordblks
    VkDeviceSize budgetUsage = 0; // VK_EXT_memory_budget's heapUsage summed over the heaps (0: none)
};

bool hasMemoryBudget(VkPhysicalDevice pd)
{
    std::uint32_t n = 0;
    vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, nullptr);
    std::vector<VkExtensionProperties> exts(n);
    vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, exts.data());
    for (const auto& e : exts)
        if (std::string(e.extensionName) == VK_EXT_MEMORY_BUDGET_EXTENSION_NAME)
            return true;
    return false;
}

VkDeviceSize budgetUsage(VkPhysicalDevice pd)
{
    VkPhysicalDeviceMemoryBudgetPropertiesEXT budget{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MEMORY_BUDGET_PROPERTIES_EXT};
    VkPhysicalDeviceMemoryProperties2 props{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MEMORY_PROPERTIES_2};
    props.pNext = &budget;
    vkGetPhysicalDeviceMemoryProperties2(pd, &props);
    VkDeviceSize used = 0;
    for (std::uint32_t i = 0; i < props.memoryProperties.memoryHeapCount; ++i)
        used += budget.heapUsage[i];
    return used;
}

int soakCycles()
{
    const char* v = std::getenv("BCCRAY_SOAK_CYCLES");
    const int n = v ? std::atoi(v) : 0;
    return n > 0 ? n : 3000;
}

} // namespace

TEST_CASE("thousands of updates and renders on one renderer keep memory and handles flat")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    test::CountingAllocator counts;
    const VkAllocationCallbacks cb = counts.callbacks();
    DeviceHandles h{vk->context->instance(), vk->context->physicalDevice(), vk->context->device(),
                    vk->context->queueFamily()};
    h.allocator = &cb;
    // No debug names: below bccray (validation layer or loader) the names of destroyed objects
    // stay (about 460 bytes of heap per volume created and destroyed, measured), which is not the
    // renderer's to flatten.
    // Without them the heap grows as a loop of raw vkCreate/vkDestroy calls does (the layer's and
    // the driver's bookkeeping, about 80 bytes per volume): 45 KB over 20000 cycles.
    auto made = Renderer::create(h);
    REQUIRE_MESSAGE(made.ok(), made.error());
    Renderer& r = **made;

    // Tiny volumes of both grids, tiny images: the cycles measure the API, not the rays.
    auto cc = synthMarschnerLobb(Grid::CC, 8);
    auto bcc = synthMarschnerLobb(Grid::BCC, 8);
    REQUIRE(cc.ok());
    REQUIRE(bcc.ok());
    const Volume* vols[2] = {&*cc, &*bcc};
    const MacrocellGrid cells[2] = {buildMacrocells(*cc), buildMacrocells(*bcc)};
    const Scheme schemes[2][2] = {{Scheme::CCTrilinear, Scheme::CCNearest}, {Scheme::BCCSheared, Scheme::BCCNearest}};
    const int w = 16, hgt = 16;
    // The application's buffer target, made with the loader (not through the callbacks).
    const VkDeviceSize targetBytes = VkDeviceSize(w) * VkDeviceSize(hgt) * 16;
    VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bci.size = targetBytes;
    bci.usage = VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    VkBuffer target = VK_NULL_HANDLE;
    REQUIRE(vkCreateBuffer(vk->context->device(), &bci, nullptr, &target) == VK_SUCCESS);
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(vk->context->device(), target, &req);
    VkPhysicalDeviceMemoryProperties mp;
    vkGetPhysicalDeviceMemoryProperties(vk->context->physicalDevice(), &mp);
    std::uint32_t type = 0;
    while (type < mp.memoryTypeCount && !(req.memoryTypeBits & (1u << type)))
        ++type;
    VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    mai.allocationSize = req.size;
    mai.memoryTypeIndex = type;
    VkDeviceMemory targetMemory = VK_NULL_HANDLE;
    REQUIRE(vkAllocateMemory(vk->context->device(), &mai, nullptr, &targetMemory) == VK_SUCCESS);
    REQUIRE(vkBindBufferMemory(vk->context->device(), target, targetMemory, 0) == VK_SUCCESS);

    auto frameFor = [&](int grid, int cycle) -> Result<Frame> {
        RenderSettings rs;
        rs.width = w;
        rs.height = hgt;
        OrbitView view;
        view.azimuthDeg = 7.0 * cycle;
        view.elevationDeg = 20.0 + double(cycle % 30);
        rs.camera = orbitCamera(*vols[grid], view);
        TransferFunction tf = TransferFunction::defaultPreset();
        for (TfPoint& p : tf.points)
            p.rgba.a *= 0.5 + 0.5 * double(cycle % 5) / 4.0;
        return prepareFrame(*vols[grid], tf, rs, schemes[grid][(cycle / 3) % 2], &cells[grid]);
    };

    // A period: the volume of one grid is destroyed and the other's created, the frame moved to it,
    // then updated and rendered with changing cameras, transfer functions, schemes and targets.
    constexpr int kPeriod = 20;
    const int cycles = (soakCycles() + kPeriod - 1) / kPeriod * kPeriod;
    GpuVolume gv;
    GpuFrame gf;
    Sample warm, last;
    const bool budget = hasMemoryBudget(vk->context->physicalDevice());
    auto sample = [&] {
        Sample s;
        s.stats = r.stats();
        s.callbackLive = counts.live;
        s.callbackBytes = counts.bytes;
        s.heap = mallinfo2().uordblks;
        if (budget)
            s.budgetUsage = budgetUsage(vk->context->physicalDevice());
        return s;
    };
    const auto t0 = std::chrono::steady_clock::now();
    for (int c = 0; c < cycles; ++c) {
        CAPTURE(c);
        const int grid = (c / kPeriod) % 2;
        auto frame = frameFor(grid, c);
        REQUIRE_MESSAGE(frame.ok(), frame.error());
        if (c % kPeriod == 0) {
            r.destroyVolume(gv); // the frame keeps its buffers, and is refused until it gets a volume
            auto v = r.createVolume(*vols[grid], {.queue = vk->context->queue()});
            REQUIRE_MESSAGE(v.ok(), v.error());
            gv = *v;
            if (c == 0) {
                auto f = r.createFrame(gv, *frame);
                REQUIRE_MESSAGE(f.ok(), f.error());
                gf = *f;
            } else {
                REQUIRE(r.recordRender(VK_NULL_HANDLE, gf).code() == ErrorCode::invalid_argument);
                auto e = r.updateFrame(gf, gv, *frame);
                REQUIRE_MESSAGE(e.ok(), e.error());
            }
        } else {
            auto e = r.updateFrame(gf, *frame);
            REQUIRE_MESSAGE(e.ok(), e.error());
        }
        const RenderTarget t = c % 2 ? RenderTarget::storageBuffer(target, 0, targetBytes) : RenderTarget{};
        REQUIRE(r.setTarget(gf, t).ok());
        auto run = vk->submitter->run([&](VkCommandBuffer cmd) { return r.recordRender(cmd, gf); });
        REQUIRE_MESSAGE(run.ok(), run.error());
        if (c % 97 == 0) { // spot checks against the CPU reference
            auto out = r.readback(gf);
            REQUIRE(out.ok());
            CHECK(test::compareImages(renderCpu(*vols[grid], *frame), *out).maxFloat == 0.0f);
        }
        // Measured where the cycle is the same in every period: after four periods (every
        // pipeline variant and buffer size seen), and at the end.
        if (c == 4 * kPeriod - 1)
            warm = sample();
        if (c == cycles - 1)
            last = sample();
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (cycles < 4 * kPeriod)
        warm = last;
    MESSAGE(cycles << " cycles in " << seconds << " s; after warm-up / at the end: device memory "
                   << warm.stats.deviceBytes << " / " << last.stats.deviceBytes << " bytes in "
                   << warm.stats.allocations << " / " << last.stats.allocations << " allocations, owned handles "
                   << warm.stats.ownedHandles << " / " << last.stats.ownedHandles << ", pipelines "
                   << warm.stats.pipelines << " / " << last.stats.pipelines << ", callback allocations "
                   << warm.callbackLive << " / " << last.callbackLive << " (" << warm.callbackBytes << " / "
                   << last.callbackBytes << " bytes), heap " << warm.heap << " / " << last.heap << " bytes, memory budget usage "
                   << (budget ? std::to_string(warm.budgetUsage) + " / " + std::to_string(last.budgetUsage) : "n/a"));
    CHECK(last.stats.deviceBytes == warm.stats.deviceBytes);
    CHECK(last.stats.allocations == warm.stats.allocations);
    CHECK(last.stats.ownedHandles == warm.stats.ownedHandles);
    CHECK(last.stats.pipelines == warm.stats.pipelines);
    CHECK(last.stats.volumes == 1);
    CHECK(last.stats.frames == 1);
    CHECK(last.callbackLive == warm.callbackLive);
    CHECK(last.callbackBytes == warm.callbackBytes);
    // The process heap also holds what the driver and the validation layer keep for themselves
    // (command-buffer recordings, the layer's object tracking): flat within 1 MiB.
    CHECK(last.heap < warm.heap + (std::size_t(1) << 20));
    // The driver's own count of the device's memory in use, where it reports one.
    CHECK(last.budgetUsage <= warm.budgetUsage + (VkDeviceSize(1) << 20));

    r.destroyFrame(gf);
    r.destroyVolume(gv);
    CHECK(r.stats().allocations == 0);
    CHECK(r.stats().deviceBytes == 0);
    CHECK(r.stats().ownedHandles == 0);
    made->reset();
    CHECK(counts.live == 0);
    vkDestroyBuffer(vk->context->device(), target, nullptr);
    vkFreeMemory(vk->context->device(), targetMemory, nullptr);
    test::checkValidationClean();
}
