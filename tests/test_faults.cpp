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
#include <string>
#include <vector>

#include "fault_injection.hpp"
#include "support.hpp"
#include "vk_util.hpp"

using namespace bccray;
using namespace bccray::test::faults;

namespace {

// Fails each of the calls `counted` (those of one render of `frame`) in turn: each render is an
// error with the call's code and name, leaves no object, handle or allocation, and the renderer
// renders `reference` again afterwards. Returns how many failures were injected.
int failEachCall(FaultSession& fs, const Volume& vol, const Frame& frame, const int (&counted)[FnCount],
                 const RenderOutput& reference)
{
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
            CHECK(test::compareImages(reference, again->output).maxFloat == 0.0f);
        }
    }
    return injected;
}

} // namespace

TEST_CASE("every failing call of a render, one at a time, returns its error and leaks nothing")
{
    if (!test::vulkan())
        return;
    const Volume vol = faultVolume();
    const Frame frame = faultFrame(vol);
    const RenderOutput cpu = renderCpu(vol, frame);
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
        const int injected = failEachCall(fs, vol, frame, counted, cpu);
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
    const int w = first.width(), h = first.height();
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
    rs.width = first.width();
    rs.height = first.height();
    OrbitView view;
    view.azimuthDeg = 140.0;
    rs.camera = orbitCamera(vol, view);
    rs.adaptiveThreshold = 0.05;
    auto second = prepareFrame(vol, TransferFunction::defaultPreset(), rs, Scheme::BCCSheared);
    REQUIRE(second.ok());
    REQUIRE(second->tf.entries.size() > first.tf.entries.size()); // the update grows a buffer
    const RenderOutput cpu = renderCpu(vol, *second);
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
    auto probed = probeVulkan(*fs.s, vol, probeFrame(vol, frame.shear), Scheme::BCCSheared, points);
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
    for (Fn f : {CreateDescriptorSetLayout, CreatePipelineLayout, CreatePipelineCache, CreateSampler}) {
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
    CHECK(injected >= 6);
    g_inj.disarm();
    fs.close();
}

TEST_CASE("every failing call of a hardware-filtered render returns its error and leaks nothing")
{
    if (!test::vulkan())
        return;
    const Volume vol = faultVolume(); // BCC: two coset images
    const Frame frame = faultFrame(vol);
    for (bool staged : {false, true}) {
        CAPTURE(staged);
        FaultSession fs(staged);
        fs.s->hardwareFiltering = true;
        g_inj.disarm();
        auto first = renderVulkan(*fs.s, vol, frame);
        REQUIRE_MESSAGE(first.ok(), first.error());
        REQUIRE(first->filtered);
        g_inj.disarm();
        REQUIRE(renderVulkan(*fs.s, vol, frame).ok());
        int counted[FnCount];
        std::memcpy(counted, g_inj.calls, sizeof(counted));
        CHECK(counted[CreateImage] == 2);
        CHECK(counted[CreateImageView] == 2);
        CHECK(counted[BindImageMemory] == 2);
        const int injected = failEachCall(fs, vol, frame, counted, first->output);
        MESSAGE("staged " << staged << ": " << injected << " injected failures, each an error");
        fs.close();
    }
}
