// The renderer as an application embeds it (<bccray/renderer.hpp>): uploads recorded into the
// application's command buffer or submitted on its queue, staging copies, renders into the
// application's storage images and buffers, frames updated in place, lifetimes, allocation
// callbacks. Every render is compared with the frame's own buffer (readback) and the CPU.
#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "image.hpp"
#include "support.hpp"

using namespace bccray;

namespace {

Volume testVolume(Grid grid, VoxelType type = VoxelType::Float32)
{
    auto v = synthMarschnerLobb(grid, 20);
    REQUIRE_MESSAGE(v.ok(), v.error());
    if (type == VoxelType::Float32)
        return std::move(*v);
    // Quantised to the type's range, as a file of that type would hold it.
    Volume q;
    q.lattice = v->lattice;
    q.boxMin = v->boxMin;
    q.boxMax = v->boxMax;
    q.allocate(type);
    const auto& src = std::get<std::vector<float>>(v->samples);
    for (std::size_t i = 0; i < src.size(); ++i) {
        const double x = std::clamp(double(src[i]), 0.0, 1.0);
        if (type == VoxelType::UInt8)
            std::get<std::vector<std::uint8_t>>(q.samples)[i] = std::uint8_t(std::lround(x * 255.0));
        else if (type == VoxelType::UInt16)
            std::get<std::vector<std::uint16_t>>(q.samples)[i] = std::uint16_t(std::lround(x * 65535.0));
        else
            std::get<std::vector<std::int16_t>>(q.samples)[i] = std::int16_t(std::lround(x * 32767.0));
    }
    q.updateRange();
    return q;
}

Frame testFrame(const Volume& vol, int w, int h, double azimuth = 30.0)
{
    RenderSettings rs;
    rs.width = w;
    rs.height = h;
    OrbitView view;
    view.azimuthDeg = azimuth;
    rs.camera = orbitCamera(vol, view);
    TransferFunction tf = TransferFunction::defaultPreset();
    auto f = prepareFrame(vol, tf, rs, defaultScheme(vol.lattice.grid));
    REQUIRE_MESSAGE(f.ok(), f.error());
    return std::move(*f);
}

// A device-local image (or host-visible buffer) of the application's, made with the loader.
struct AppImage
{
    VkDevice device = VK_NULL_HANDLE;
    VkImage image = VK_NULL_HANDLE;
    VkImageView view = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkBuffer readback = VK_NULL_HANDLE;
    VkDeviceMemory readbackMemory = VK_NULL_HANDLE;
    void* mapped = nullptr;
    VkDeviceSize bytes = 0;

    ~AppImage()
    {
        if (!device)
            return;
        vkDestroyImageView(device, view, nullptr);
        vkDestroyImage(device, image, nullptr);
        vkFreeMemory(device, memory, nullptr);
        vkDestroyBuffer(device, readback, nullptr);
        vkFreeMemory(device, readbackMemory, nullptr);
    }
};

std::uint32_t memoryType(const Context& ctx, std::uint32_t bits, VkMemoryPropertyFlags need)
{
    VkPhysicalDeviceMemoryProperties mp;
    vkGetPhysicalDeviceMemoryProperties(ctx.physicalDevice(), &mp);
    for (std::uint32_t i = 0; i < mp.memoryTypeCount; ++i)
        if ((bits & (1u << i)) && (mp.memoryTypes[i].propertyFlags & need) == need)
            return i;
    FAIL("no memory type");
    return 0;
}

VkBuffer makeBuffer(const Context& ctx, VkDeviceSize bytes, VkBufferUsageFlags usage, VkDeviceMemory* memory,
                    void** mapped)
{
    VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bci.size = bytes;
    bci.usage = usage;
    VkBuffer b = VK_NULL_HANDLE;
    REQUIRE(vkCreateBuffer(ctx.device(), &bci, nullptr, &b) == VK_SUCCESS);
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(ctx.device(), b, &req);
    VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    mai.allocationSize = req.size;
    mai.memoryTypeIndex = memoryType(ctx, req.memoryTypeBits,
                                     VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
    REQUIRE(vkAllocateMemory(ctx.device(), &mai, nullptr, memory) == VK_SUCCESS);
    REQUIRE(vkBindBufferMemory(ctx.device(), b, *memory, 0) == VK_SUCCESS);
    REQUIRE(vkMapMemory(ctx.device(), *memory, 0, VK_WHOLE_SIZE, 0, mapped) == VK_SUCCESS);
    return b;
}

void makeImage(const Context& ctx, AppImage& img, VkFormat format, int w, int h, VkDeviceSize texel)
{
    img.device = ctx.device();
    VkImageCreateInfo ici{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
    ici.imageType = VK_IMAGE_TYPE_2D;
    ici.format = format;
    ici.extent = {std::uint32_t(w), std::uint32_t(h), 1};
    ici.mipLevels = 1;
    ici.arrayLayers = 1;
    ici.samples = VK_SAMPLE_COUNT_1_BIT;
    ici.tiling = VK_IMAGE_TILING_OPTIMAL;
    ici.usage = VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
    ici.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    REQUIRE(vkCreateImage(ctx.device(), &ici, nullptr, &img.image) == VK_SUCCESS);
    VkMemoryRequirements req;
    vkGetImageMemoryRequirements(ctx.device(), img.image, &req);
    VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    mai.allocationSize = req.size;
    mai.memoryTypeIndex = memoryType(ctx, req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    REQUIRE(vkAllocateMemory(ctx.device(), &mai, nullptr, &img.memory) == VK_SUCCESS);
    REQUIRE(vkBindImageMemory(ctx.device(), img.image, img.memory, 0) == VK_SUCCESS);
    VkImageViewCreateInfo vci{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vci.image = img.image;
    vci.viewType = VK_IMAGE_VIEW_TYPE_2D;
    vci.format = format;
    vci.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    REQUIRE(vkCreateImageView(ctx.device(), &vci, nullptr, &img.view) == VK_SUCCESS);
    img.bytes = VkDeviceSize(w) * VkDeviceSize(h) * texel;
    img.readback = makeBuffer(ctx, img.bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, &img.readbackMemory, &img.mapped);
}

void imageBarrier(VkCommandBuffer cmd, VkImage image, VkImageLayout from, VkImageLayout to, VkPipelineStageFlags src,
                  VkAccessFlags srcAccess, VkPipelineStageFlags dst, VkAccessFlags dstAccess)
{
    VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
    b.srcAccessMask = srcAccess;
    b.dstAccessMask = dstAccess;
    b.oldLayout = from;
    b.newLayout = to;
    b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    b.image = image;
    b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    vkCmdPipelineBarrier(cmd, src, dst, 0, 0, nullptr, 0, nullptr, 1, &b);
}

// Renders `f` into the image between the application's barriers and copies it to its buffer.
void renderIntoImage(VulkanSession& s, const GpuFrame& f, AppImage& img)
{
    auto info = s.renderer->frameInfo(f);
    REQUIRE(info.ok());
    auto run = s.submitter->run([&](VkCommandBuffer cmd) {
        imageBarrier(cmd, img.image, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_GENERAL,
                     VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                     VK_ACCESS_SHADER_WRITE_BIT);
        REQUIRE(s.renderer->recordRender(cmd, f).ok());
        imageBarrier(cmd, img.image, VK_IMAGE_LAYOUT_GENERAL, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                     VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                     VK_ACCESS_TRANSFER_READ_BIT);
        VkBufferImageCopy region{};
        region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
        region.imageExtent = {std::uint32_t(info->width), std::uint32_t(info->height), 1};
        vkCmdCopyImageToBuffer(cmd, img.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, img.readback, 1, &region);
        VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
        mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
        mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
        vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr,
                             0, nullptr);
    });
    REQUIRE_MESSAGE(run.ok(), run.error());
}

} // namespace

TEST_CASE("renders into the application's rgba8, rgba16f and rgba32f storage images and buffer")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    Renderer& r = *vk->renderer;
    const Volume vol = testVolume(Grid::BCC);
    const int w = 37, h = 29; // not multiples of the workgroup size
    const Frame frame = testFrame(vol, w, h);
    auto gv = r.createVolume(vol, {.queue = vk->context->queue()});
    REQUIRE_MESSAGE(gv.ok(), gv.error());
    auto gf = r.createFrame(*gv, frame);
    REQUIRE_MESSAGE(gf.ok(), gf.error());

    // The frame's own buffer: the reference, equal to the CPU.
    REQUIRE(vk->submitter->run([&](VkCommandBuffer cmd) { return r.recordRender(cmd, *gf); }).ok());
    auto own = r.readback(*gf);
    REQUIRE(own.ok());
    const RenderOutput cpu = renderCpu(vol, frame);
    CHECK(test::compareImages(cpu, *own).maxFloat == 0.0f);
    const std::vector<std::uint8_t> png = toRgba8(own->pixels);
    const std::size_t n = std::size_t(w) * std::size_t(h);

    SUBCASE("rgba8: the bytes of the PNG")
    {
        AppImage img;
        makeImage(*vk->context, img, VK_FORMAT_R8G8B8A8_UNORM, w, h, 4);
        REQUIRE(r.setTarget(*gf, RenderTarget::image(img.view, VK_FORMAT_R8G8B8A8_UNORM, w, h)).ok());
        renderIntoImage(*vk, *gf, img);
        CHECK(std::memcmp(img.mapped, png.data(), png.size()) == 0);
    }
    SUBCASE("rgba16f: the pixels rounded to half")
    {
        AppImage img;
        makeImage(*vk->context, img, VK_FORMAT_R16G16B16A16_SFLOAT, w, h, 8);
        REQUIRE(r.setTarget(*gf, RenderTarget::image(img.view, VK_FORMAT_R16G16B16A16_SFLOAT, w, h)).ok());
        renderIntoImage(*vk, *gf, img);
        const auto* texels = static_cast<const std::uint16_t*>(img.mapped);
        float worst = 0.0f;
        for (std::size_t i = 0; i < n; ++i)
            for (int c = 0; c < 4; ++c) {
                const float want = own->pixels[i][c];
                const float got = halfToFloat(texels[4 * i + std::size_t(c)]);
                worst = std::max(worst, std::abs(got - want) / std::max(std::abs(want), 6.1e-5f));
            }
        CHECK(worst <= 1.0f / 1024.0f); // half has 11 significant bits
    }
    SUBCASE("rgba32f: the pixels as they are")
    {
        AppImage img;
        makeImage(*vk->context, img, VK_FORMAT_R32G32B32A32_SFLOAT, w, h, 16);
        REQUIRE(r.setTarget(*gf, RenderTarget::image(img.view, VK_FORMAT_R32G32B32A32_SFLOAT, w, h)).ok());
        renderIntoImage(*vk, *gf, img);
        CHECK(std::memcmp(img.mapped, own->pixels.data(), n * sizeof(glm::vec4)) == 0);
    }
    SUBCASE("a buffer at an offset")
    {
        VkDeviceMemory mem = VK_NULL_HANDLE;
        void* mapped = nullptr;
        const VkDeviceSize offset = 256, bytes = n * sizeof(glm::vec4);
        VkBuffer buf = makeBuffer(*vk->context, offset + bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, &mem, &mapped);
        std::memset(mapped, 0xAB, offset + bytes);
        REQUIRE(r.setTarget(*gf, RenderTarget::storageBuffer(buf, offset, offset + bytes)).ok());
        auto run = vk->submitter->run([&](VkCommandBuffer cmd) {
            REQUIRE(r.recordRender(cmd, *gf).ok());
            VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
            mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
            mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
            vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0,
                                 nullptr, 0, nullptr);
        });
        REQUIRE(run.ok());
        CHECK(std::memcmp(static_cast<const char*>(mapped) + offset, own->pixels.data(), bytes) == 0);
        CHECK(static_cast<const unsigned char*>(mapped)[offset - 1] == 0xAB); // nothing before the offset
        // Too small a buffer, a misaligned offset, a wrong image size or format: refused.
        CHECK_FALSE(r.setTarget(*gf, RenderTarget::storageBuffer(buf, offset, offset + bytes - 4)).ok());
        CHECK_FALSE(r.setTarget(*gf, RenderTarget::storageBuffer(buf, 2)).ok());
        REQUIRE(r.setTarget(*gf, {}).ok());
        vkDestroyBuffer(vk->context->device(), buf, nullptr);
        vkFreeMemory(vk->context->device(), mem, nullptr);
    }
    SUBCASE("targets that do not fit are refused")
    {
        AppImage img;
        makeImage(*vk->context, img, VK_FORMAT_R8G8B8A8_UNORM, w, h, 4);
        auto wrongSize = r.setTarget(*gf, RenderTarget::image(img.view, VK_FORMAT_R8G8B8A8_UNORM, w + 1, h));
        REQUIRE_FALSE(wrongSize.ok());
        CHECK(wrongSize.error().find("the frame 37x29") != std::string::npos);
        auto wrongFormat = r.setTarget(*gf, RenderTarget::image(img.view, VK_FORMAT_B8G8R8A8_UNORM, w, h));
        REQUIRE_FALSE(wrongFormat.ok());
        CHECK(wrongFormat.error().find("R8G8B8A8_UNORM") != std::string::npos);
        CHECK_FALSE(r.setTarget(*gf, RenderTarget::image(VK_NULL_HANDLE, VK_FORMAT_R8G8B8A8_UNORM, w, h)).ok());
    }
    r.destroyFrame(*gf);
    r.destroyVolume(*gv);
    CHECK(test::liveObjects(r) == 0);
    test::checkValidationClean();
}

TEST_CASE("uploads through staging copies, recorded or submitted, equal direct writes for every voxel type")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    DeviceHandles h{vk->context->instance(), vk->context->physicalDevice(), vk->context->device(),
                    vk->context->queueFamily()};
    h.setObjectName = vk->context->nameFunction();
    RendererOptions ro;
    ro.stageUploads = true;
    auto staged = Renderer::create(h, ro);
    REQUIRE_MESSAGE(staged.ok(), staged.error());
    Renderer& r = **staged;
    for (VoxelType type : {VoxelType::UInt8, VoxelType::UInt16, VoxelType::Int16, VoxelType::Float32}) {
        for (Grid grid : {Grid::CC, Grid::BCC}) {
            CAPTURE(voxelTypeName(type));
            CAPTURE(gridName(grid));
            const Volume vol = testVolume(grid, type);
            const Frame frame = testFrame(vol, 24, 20);
            const RenderOutput cpu = renderCpu(vol, frame);
            // Without a way to upload, a staged renderer refuses.
            auto nowhere = r.createVolume(vol);
            REQUIRE_FALSE(nowhere.ok());
            CHECK(nowhere.error().find("VolumeUpload") != std::string::npos);
            // Recorded into the application's command buffer, in bricks, rendered in the same one.
            auto gv = r.createVolume(vol, {.maxBrickSamples = vol.sampleCount() / 3 + 1});
            CHECK_FALSE(gv.ok()); // still no way to upload
            Result<GpuVolume> made = fail("not made");
            Result<GpuFrame> frameMade = fail("not made");
            auto run = vk->submitter->run([&](VkCommandBuffer cmd) {
                made = r.createVolume(vol, {.commands = cmd, .maxBrickSamples = vol.sampleCount() / 3 + 1});
                if (!made)
                    return;
                frameMade = r.createFrame(*made, frame);
                if (frameMade)
                    REQUIRE(r.recordRender(cmd, *frameMade).ok());
            });
            REQUIRE(run.ok());
            REQUIRE_MESSAGE(made.ok(), made.error());
            REQUIRE_MESSAGE(frameMade.ok(), frameMade.error());
            CHECK(r.volumeInfo(*made)->bricks > 1); // bricks of a power of two of samples: 3 to 6
            CHECK(r.volumeInfo(*made)->uploadPending);
            REQUIRE(r.finishUpload(*made).ok());
            CHECK_FALSE(r.volumeInfo(*made)->uploadPending);
            auto recorded = r.readback(*frameMade);
            REQUIRE(recorded.ok());
            CHECK(test::compareImages(cpu, *recorded).maxFloat == 0.0f);
            r.destroyFrame(*frameMade);
            r.destroyVolume(*made);
            // Submitted on the application's queue by the helper.
            auto gq = r.createVolume(vol, {.queue = vk->context->queue()});
            REQUIRE_MESSAGE(gq.ok(), gq.error());
            CHECK_FALSE(r.volumeInfo(*gq)->uploadPending); // released after the wait
            auto gf = r.createFrame(*gq, frame);
            REQUIRE(gf.ok());
            REQUIRE(vk->submitter->run([&](VkCommandBuffer cmd) { return r.recordRender(cmd, *gf); }).ok());
            auto submitted = r.readback(*gf);
            REQUIRE(submitted.ok());
            CHECK(test::compareImages(cpu, *submitted).maxFloat == 0.0f);
            r.destroyFrame(*gf);
            r.destroyVolume(*gq);
        }
    }
    CHECK(test::liveObjects(r) == 0);
    staged->reset();
    test::checkValidationClean();
}

TEST_CASE("a frame is updated in place for a new camera, transfer function and settings")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    Renderer& r = *vk->renderer;
    const Volume vol = testVolume(Grid::BCC);
    const Scheme scheme = defaultScheme(Grid::BCC);
    auto gv = r.createVolume(vol, {.queue = vk->context->queue()});
    REQUIRE(gv.ok());
    const Frame first = testFrame(vol, 32, 24, 30.0);
    auto gf = r.createFrame(*gv, first);
    REQUIRE(gf.ok());
    // Views whose shear frames differ (a new pipeline variant), a transfer function of another
    // size, skipping off and on, adaptive sampling (a larger table).
    for (double azimuth : {30.0, 100.0, 200.0, 290.0}) {
        CAPTURE(azimuth);
        RenderSettings rs;
        rs.width = 32;
        rs.height = 24;
        OrbitView view;
        view.azimuthDeg = azimuth;
        view.elevationDeg = azimuth > 150.0 ? -60.0 : 35.0;
        rs.camera = orbitCamera(vol, view);
        rs.skipEmpty = azimuth != 100.0;
        rs.adaptiveThreshold = azimuth == 200.0 ? 0.05 : 0.0;
        TransferFunction tf = TransferFunction::defaultPreset();
        if (azimuth == 290.0)
            tf.points.resize(2);
        auto frame = prepareFrame(vol, tf, rs, scheme);
        REQUIRE(frame.ok());
        REQUIRE(r.updateFrame(*gf, *frame).ok());
        REQUIRE(vk->submitter->run([&](VkCommandBuffer cmd) { return r.recordRender(cmd, *gf); }).ok());
        auto out = r.readback(*gf);
        REQUIRE(out.ok());
        CHECK(test::compareImages(renderCpu(vol, *frame), *out).maxFloat == 0.0f);
    }
    // Another image size needs another frame.
    auto bigger = r.updateFrame(*gf, testFrame(vol, 33, 24));
    REQUIRE_FALSE(bigger.ok());
    CHECK(bigger.error().find("new image size") != std::string::npos);
    r.destroyFrame(*gf);
    // A destroyed frame or volume is refused, and destroying twice is harmless.
    CHECK_FALSE(r.updateFrame(*gf, first).ok());
    r.destroyFrame(*gf);
    GpuVolume copy = *gv;
    r.destroyVolume(*gv);
    r.destroyVolume(copy);
    CHECK_FALSE(r.createFrame(copy, first).ok());
    CHECK(test::liveObjects(r) == 0);
    test::checkValidationClean();
}

TEST_CASE("the application's allocation callbacks see every object, and destroying the renderer releases what is left")
{
    // A session of its own: the validation layer's leak report at vkDestroyDevice is checked.
    auto log = std::make_shared<std::vector<std::string>>();
    {
        ContextOptions o;
        o.validation = true;
        o.messageLog = log;
        auto ctx = Context::create(o);
        REQUIRE_MESSAGE(ctx.ok(), ctx.error());
        auto sub = Submitter::create(**ctx);
        REQUIRE(sub.ok());
        test::CountingAllocator counts;
        const VkAllocationCallbacks cb = counts.callbacks();
        DeviceHandles h{(*ctx)->instance(), (*ctx)->physicalDevice(), (*ctx)->device(), (*ctx)->queueFamily()};
        h.allocator = &cb;
        h.getInstanceProcAddr = &vkGetInstanceProcAddr;
        auto made = Renderer::create(h);
        REQUIRE_MESSAGE(made.ok(), made.error());
        std::unique_ptr<Renderer> r = std::move(*made);
        const Volume vol = testVolume(Grid::CC);
        const Frame frame = testFrame(vol, 16, 16);
        auto gv = r->createVolume(vol);
        REQUIRE(gv.ok());
        auto gf = r->createFrame(*gv, frame, {.timestamps = true});
        REQUIRE(gf.ok());
        REQUIRE((*sub)->run([&](VkCommandBuffer cmd) { return r->recordRender(cmd, *gf); }).ok());
        auto out = r->readback(*gf);
        REQUIRE(out.ok());
        CHECK(test::compareImages(renderCpu(vol, frame), *out).maxFloat == 0.0f);
        CHECK(counts.total > 0);
        CHECK(test::liveObjects(*r) == 2);
        // The frame and the volume are left to the renderer's destructor.
        r.reset();
        CHECK(counts.live == 0);
        sub->reset();
    }
    for (const std::string& m : *log)
        FAIL_CHECK("validation layer: " << m);
}

TEST_CASE("a renderer is refused what it cannot work with")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    DeviceHandles h{vk->context->instance(), vk->context->physicalDevice(), vk->context->device(),
                    vk->context->queueFamily()};
    auto none = Renderer::create(DeviceHandles{});
    REQUIRE_FALSE(none.ok());
    CHECK(none.error().find("needs an instance") != std::string::npos);
    h.queueFamily = 99;
    auto family = Renderer::create(h);
    REQUIRE_FALSE(family.ok());
    CHECK(family.error().find("queue family 99") != std::string::npos);
    h.queueFamily = vk->context->queueFamily();
    h.getInstanceProcAddr = [](VkInstance, const char*) -> PFN_vkVoidFunction { return nullptr; };
    auto noFunctions = Renderer::create(h);
    REQUIRE_FALSE(noFunctions.ok());
    CHECK(noFunctions.error().find("vkGetDeviceProcAddr") != std::string::npos);
    // Two renderers on one device, each with its own objects.
    h.getInstanceProcAddr = nullptr;
    auto second = Renderer::create(h);
    REQUIRE(second.ok());
    const Volume vol = testVolume(Grid::CC);
    auto gv = (*second)->createVolume(vol);
    REQUIRE(gv.ok());
    auto foreign = vk->renderer->createFrame(*gv, testFrame(vol, 8, 8));
    CHECK_FALSE(foreign.ok()); // another renderer's volume
    (*second)->destroyVolume(*gv);
    test::checkValidationClean();
}

TEST_CASE("two renderers on one device render at once from two threads")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    const Context& ctx = *vk->context;
    std::mutex queueMutex; // vkQueueSubmit on one queue is externally synchronised
    struct Job
    {
        Grid grid;
        Volume vol;
        Frame frame;
        RenderOutput want;
        std::string error;
        int matched = 0;
    };
    std::vector<Job> jobs;
    for (Grid g : {Grid::CC, Grid::BCC}) {
        Job j{g, testVolume(g), {}, {}, {}, 0};
        j.frame = testFrame(j.vol, 24, 18, g == Grid::CC ? 30.0 : 120.0);
        j.want = renderCpu(j.vol, j.frame);
        jobs.push_back(std::move(j));
    }
    constexpr int kRenders = 4;
    auto work = [&](Job& j) {
        // Everything here is the thread's own: renderer, volume, frame, command pool and fence.
        DeviceHandles h{ctx.instance(), ctx.physicalDevice(), ctx.device(), ctx.queueFamily()};
        auto r = Renderer::create(h);
        if (!r) {
            j.error = r.error();
            return;
        }
        VkCommandPoolCreateInfo cpi{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
        cpi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
        cpi.queueFamilyIndex = ctx.queueFamily();
        VkCommandPool pool = VK_NULL_HANDLE;
        VkFence fence = VK_NULL_HANDLE;
        VkCommandBuffer cmd = VK_NULL_HANDLE;
        VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
        VkCommandBufferAllocateInfo cai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
        if (vkCreateCommandPool(ctx.device(), &cpi, nullptr, &pool) != VK_SUCCESS ||
            vkCreateFence(ctx.device(), &fci, nullptr, &fence) != VK_SUCCESS) {
            j.error = "pool or fence";
            return;
        }
        cai.commandPool = pool;
        cai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
        cai.commandBufferCount = 1;
        auto gv = (*r)->createVolume(j.vol);
        auto gf = gv ? (*r)->createFrame(*gv, j.frame) : Result<GpuFrame>(fail(gv.error()));
        if (!gf || vkAllocateCommandBuffers(ctx.device(), &cai, &cmd) != VK_SUCCESS) {
            j.error = gf ? "command buffer" : gf.error();
        } else {
            for (int i = 0; i < kRenders && j.error.empty(); ++i) {
                VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
                vkResetCommandBuffer(cmd, 0);
                vkBeginCommandBuffer(cmd, &bi);
                if (!(*r)->recordRender(cmd, *gf))
                    j.error = "record";
                vkEndCommandBuffer(cmd);
                VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
                si.commandBufferCount = 1;
                si.pCommandBuffers = &cmd;
                vkResetFences(ctx.device(), 1, &fence);
                {
                    std::lock_guard lock(queueMutex);
                    if (vkQueueSubmit(ctx.queue(), 1, &si, fence) != VK_SUCCESS)
                        j.error = "submit";
                }
                if (j.error.empty() && vkWaitForFences(ctx.device(), 1, &fence, VK_TRUE, UINT64_MAX) != VK_SUCCESS)
                    j.error = "wait";
                auto out = (*r)->readback(*gf);
                if (j.error.empty() && out && out->pixels == j.want.pixels && out->samples == j.want.samples)
                    ++j.matched;
            }
        }
        if (gf)
            (*r)->destroyFrame(*gf);
        if (gv)
            (*r)->destroyVolume(*gv);
        r->reset();
        vkDestroyFence(ctx.device(), fence, nullptr);
        vkDestroyCommandPool(ctx.device(), pool, nullptr);
    };
    std::thread a(work, std::ref(jobs[0]));
    std::thread b(work, std::ref(jobs[1]));
    a.join();
    b.join();
    for (const Job& j : jobs) {
        CAPTURE(gridName(j.grid));
        CHECK_MESSAGE(j.error.empty(), j.error);
        CHECK(j.matched == kRenders);
    }
    test::checkValidationClean();
}
