#include "presenter.hpp"

#include <algorithm>
#include <cstring>
#include <limits>

#include "vk_util.hpp"

namespace bccray::view {

namespace {

constexpr VkFormat kRenderFormat = VK_FORMAT_R8G8B8A8_UNORM;

VkImageMemoryBarrier imageBarrier(VkImage image, VkImageLayout from, VkImageLayout to, VkAccessFlags src,
                                  VkAccessFlags dst)
{
    VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
    b.srcAccessMask = src;
    b.dstAccessMask = dst;
    b.oldLayout = from;
    b.newLayout = to;
    b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    b.image = image;
    b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    return b;
}

void barrier(VkCommandBuffer cmd, VkPipelineStageFlags src, VkPipelineStageFlags dst, const VkImageMemoryBarrier& b)
{
    vkCmdPipelineBarrier(cmd, src, dst, 0, 0, nullptr, 0, nullptr, 1, &b);
}

} // namespace

Result<std::unique_ptr<Presenter>> Presenter::create(const Context& ctx, Renderer& renderer, int width, int height)
{
    std::unique_ptr<Presenter> p(new Presenter());
    p->ctx_ = &ctx;
    p->renderer_ = &renderer;
    p->device_ = ctx.device();
    if (!ctx.surface())
        return fail(ErrorCode::invalid_argument, "the viewer's context has no window surface");

    // The blit needs the render image as a source and the swapchain format as a destination.
    VkFormatProperties fp{};
    vkGetPhysicalDeviceFormatProperties(ctx.physicalDevice(), kRenderFormat, &fp);
    const VkFormatFeatureFlags need = VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT | VK_FORMAT_FEATURE_BLIT_SRC_BIT;
    if ((fp.optimalTilingFeatures & need) != need)
        return fail(ErrorCode::unsupported, "the device cannot blit from an R8G8B8A8_UNORM storage image");

    VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pci.queueFamilyIndex = ctx.queueFamily();
    if (VkResult r = vkCreateCommandPool(p->device_, &pci, nullptr, &p->pool_); r != VK_SUCCESS)
        return vk::error("vkCreateCommandPool", r);
    for (FrameSlot& s : p->slots_) {
        VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
        ai.commandPool = p->pool_;
        ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
        ai.commandBufferCount = 1;
        if (VkResult r = vkAllocateCommandBuffers(p->device_, &ai, &s.cmd); r != VK_SUCCESS)
            return vk::error("vkAllocateCommandBuffers", r);
        VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
        fci.flags = VK_FENCE_CREATE_SIGNALED_BIT;
        if (VkResult r = vkCreateFence(p->device_, &fci, nullptr, &s.fence); r != VK_SUCCESS)
            return vk::error("vkCreateFence", r);
        VkSemaphoreCreateInfo sci{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
        if (VkResult r = vkCreateSemaphore(p->device_, &sci, nullptr, &s.acquired); r != VK_SUCCESS)
            return vk::error("vkCreateSemaphore", r);
    }
    if (auto r = p->createSwapchain(width, height); !r)
        return r.failure();
    return p;
}

Presenter::~Presenter()
{
    if (!device_)
        return;
    vkDeviceWaitIdle(device_);
    for (FrameSlot& s : slots_) {
        renderer_->destroyFrame(s.frame);
        destroyImage(s);
        if (s.fence)
            vkDestroyFence(device_, s.fence, nullptr);
        if (s.acquired)
            vkDestroySemaphore(device_, s.acquired, nullptr);
    }
    destroySwapchain();
    if (panelPass_)
        vkDestroyRenderPass(device_, panelPass_, nullptr);
    if (shotMemory_) {
        vkDestroyBuffer(device_, shotBuffer_, nullptr);
        vkFreeMemory(device_, shotMemory_, nullptr);
    }
    if (pool_)
        vkDestroyCommandPool(device_, pool_, nullptr); // frees the command buffers
}

Result<std::uint32_t> Presenter::memoryType(std::uint32_t bits, VkMemoryPropertyFlags want) const
{
    VkPhysicalDeviceMemoryProperties mp{};
    vkGetPhysicalDeviceMemoryProperties(ctx_->physicalDevice(), &mp);
    for (std::uint32_t i = 0; i < mp.memoryTypeCount; ++i)
        if ((bits & (1u << i)) && (mp.memoryTypes[i].propertyFlags & want) == want)
            return i;
    return fail(ErrorCode::unsupported, "no suitable memory type for the viewer's images");
}

void Presenter::destroySwapchain(VkSwapchainKHR keep)
{
    for (VkFramebuffer f : framebuffers_)
        vkDestroyFramebuffer(device_, f, nullptr);
    for (VkImageView v : views_)
        vkDestroyImageView(device_, v, nullptr);
    for (VkSemaphore s : done_)
        vkDestroySemaphore(device_, s, nullptr);
    framebuffers_.clear();
    views_.clear();
    done_.clear();
    images_.clear();
    if (swapchain_ && swapchain_ != keep)
        vkDestroySwapchainKHR(device_, swapchain_, nullptr);
    swapchain_ = VK_NULL_HANDLE;
}

Result<void> Presenter::createSwapchain(int width, int height)
{
    VkPhysicalDevice pd = ctx_->physicalDevice();
    VkSurfaceKHR surface = ctx_->surface();
    VkSurfaceCapabilitiesKHR caps{};
    if (VkResult r = vkGetPhysicalDeviceSurfaceCapabilitiesKHR(pd, surface, &caps); r != VK_SUCCESS)
        return vk::error("vkGetPhysicalDeviceSurfaceCapabilitiesKHR", r);
    VkExtent2D extent = caps.currentExtent;
    if (extent.width == std::numeric_limits<std::uint32_t>::max()) {
        extent.width = std::clamp(std::uint32_t(width), caps.minImageExtent.width, caps.maxImageExtent.width);
        extent.height = std::clamp(std::uint32_t(height), caps.minImageExtent.height, caps.maxImageExtent.height);
    }
    if (extent.width == 0 || extent.height == 0)
        return {}; // minimised: keep what there is

    std::uint32_t n = 0;
    vkGetPhysicalDeviceSurfaceFormatsKHR(pd, surface, &n, nullptr);
    std::vector<VkSurfaceFormatKHR> formats(n);
    vkGetPhysicalDeviceSurfaceFormatsKHR(pd, surface, &n, formats.data());
    // 8-bit UNORM: the blit then copies the render's bytes unchanged (an sRGB format would encode
    // them again).
    VkSurfaceFormatKHR pick{VK_FORMAT_UNDEFINED, VK_COLOR_SPACE_SRGB_NONLINEAR_KHR};
    for (const auto& f : formats)
        if ((f.format == VK_FORMAT_B8G8R8A8_UNORM || f.format == VK_FORMAT_R8G8B8A8_UNORM) &&
            f.colorSpace == VK_COLOR_SPACE_SRGB_NONLINEAR_KHR) {
            pick = f;
            break;
        }
    if (pick.format == VK_FORMAT_UNDEFINED)
        return fail(ErrorCode::unsupported, "the window offers no 8-bit UNORM swapchain format");
    VkFormatProperties fp{};
    vkGetPhysicalDeviceFormatProperties(pd, pick.format, &fp);
    if (!(fp.optimalTilingFeatures & VK_FORMAT_FEATURE_BLIT_DST_BIT))
        return fail(ErrorCode::unsupported, "the device cannot blit to the window's swapchain format");
    if (!(caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_DST_BIT) ||
        !(caps.supportedUsageFlags & VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT))
        return fail(ErrorCode::unsupported, "the window's swapchain images cannot be blitted to or drawn on");
    canRead_ = (caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_SRC_BIT) != 0;

    if (pick.format != format_ && panelPass_) {
        vkDestroyRenderPass(device_, panelPass_, nullptr);
        panelPass_ = VK_NULL_HANDLE;
    }
    format_ = pick.format;
    if (!panelPass_) {
        VkAttachmentDescription a{};
        a.format = format_;
        a.samples = VK_SAMPLE_COUNT_1_BIT;
        a.loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
        a.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        a.stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
        a.stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
        a.initialLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
        a.finalLayout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
        VkAttachmentReference ref{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
        VkSubpassDescription sub{};
        sub.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
        sub.colorAttachmentCount = 1;
        sub.pColorAttachments = &ref;
        VkSubpassDependency deps[2]{};
        deps[0].srcSubpass = VK_SUBPASS_EXTERNAL; // the blit's writes
        deps[0].dstSubpass = 0;
        deps[0].srcStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
        deps[0].srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
        deps[0].dstStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
        deps[0].dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
        deps[1].srcSubpass = 0; // the screenshot's copy
        deps[1].dstSubpass = VK_SUBPASS_EXTERNAL;
        deps[1].srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
        deps[1].srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
        deps[1].dstStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
        deps[1].dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
        VkRenderPassCreateInfo rpi{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
        rpi.attachmentCount = 1;
        rpi.pAttachments = &a;
        rpi.subpassCount = 1;
        rpi.pSubpasses = &sub;
        rpi.dependencyCount = 2;
        rpi.pDependencies = deps;
        if (VkResult r = vkCreateRenderPass(device_, &rpi, nullptr, &panelPass_); r != VK_SUCCESS)
            return vk::error("vkCreateRenderPass", r);
    }

    VkSwapchainCreateInfoKHR sci{VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR};
    sci.surface = surface;
    sci.minImageCount = std::max(caps.minImageCount, 2u);
    if (caps.maxImageCount > 0)
        sci.minImageCount = std::min(sci.minImageCount, caps.maxImageCount);
    sci.imageFormat = pick.format;
    sci.imageColorSpace = pick.colorSpace;
    sci.imageExtent = extent;
    sci.imageArrayLayers = 1;
    sci.imageUsage = VK_IMAGE_USAGE_TRANSFER_DST_BIT | VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT |
                     (canRead_ ? VK_IMAGE_USAGE_TRANSFER_SRC_BIT : 0);
    sci.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
    sci.preTransform = (caps.supportedTransforms & VK_SURFACE_TRANSFORM_IDENTITY_BIT_KHR)
                           ? VK_SURFACE_TRANSFORM_IDENTITY_BIT_KHR
                           : caps.currentTransform;
    sci.compositeAlpha = VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR;
    if (!(caps.supportedCompositeAlpha & VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR))
        for (VkCompositeAlphaFlagBitsKHR a : {VK_COMPOSITE_ALPHA_INHERIT_BIT_KHR, VK_COMPOSITE_ALPHA_PRE_MULTIPLIED_BIT_KHR,
                                              VK_COMPOSITE_ALPHA_POST_MULTIPLIED_BIT_KHR})
            if (caps.supportedCompositeAlpha & a) {
                sci.compositeAlpha = a;
                break;
            }
    sci.presentMode = VK_PRESENT_MODE_FIFO_KHR; // always there
    sci.clipped = VK_TRUE;
    const VkSwapchainKHR old = swapchain_;
    sci.oldSwapchain = old;
    VkSwapchainKHR created = VK_NULL_HANDLE;
    VkResult r = vkCreateSwapchainKHR(device_, &sci, nullptr, &created);
    destroySwapchain(); // the old one (retired by the new one's creation, or useless after a failure)
    if (r != VK_SUCCESS)
        return vk::error("vkCreateSwapchainKHR", r);
    swapchain_ = created;
    extent_ = extent;

    vkGetSwapchainImagesKHR(device_, swapchain_, &n, nullptr);
    images_.resize(n);
    vkGetSwapchainImagesKHR(device_, swapchain_, &n, images_.data());
    for (VkImage image : images_) {
        VkImageViewCreateInfo vci{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
        vci.image = image;
        vci.viewType = VK_IMAGE_VIEW_TYPE_2D;
        vci.format = format_;
        vci.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
        VkImageView view = VK_NULL_HANDLE;
        if (VkResult e = vkCreateImageView(device_, &vci, nullptr, &view); e != VK_SUCCESS)
            return vk::error("vkCreateImageView", e);
        views_.push_back(view);
        VkFramebufferCreateInfo fci{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
        fci.renderPass = panelPass_;
        fci.attachmentCount = 1;
        fci.pAttachments = &view;
        fci.width = extent.width;
        fci.height = extent.height;
        fci.layers = 1;
        VkFramebuffer fb = VK_NULL_HANDLE;
        if (VkResult e = vkCreateFramebuffer(device_, &fci, nullptr, &fb); e != VK_SUCCESS)
            return vk::error("vkCreateFramebuffer", e);
        framebuffers_.push_back(fb);
        VkSemaphoreCreateInfo smi{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
        VkSemaphore done = VK_NULL_HANDLE;
        if (VkResult e = vkCreateSemaphore(device_, &smi, nullptr, &done); e != VK_SUCCESS)
            return vk::error("vkCreateSemaphore", e);
        done_.push_back(done);
    }
    return {};
}

Result<void> Presenter::recreate(int width, int height)
{
    if (width <= 0 || height <= 0)
        return {};
    // Every frame that used the old images must be done with them.
    if (VkResult r = vkDeviceWaitIdle(device_); r != VK_SUCCESS)
        return vk::error("vkDeviceWaitIdle", r);
    return createSwapchain(width, height);
}

Result<FrameSlot*> Presenter::nextSlot()
{
    FrameSlot& s = slots_[next_];
    next_ = (next_ + 1) % kFramesInFlight;
    if (VkResult r = vkWaitForFences(device_, 1, &s.fence, VK_TRUE, UINT64_MAX); r != VK_SUCCESS)
        return vk::error("vkWaitForFences", r);
    return &s;
}

void Presenter::destroyImage(FrameSlot& s)
{
    if (s.view)
        vkDestroyImageView(device_, s.view, nullptr);
    if (s.image)
        vkDestroyImage(device_, s.image, nullptr);
    if (s.memory)
        vkFreeMemory(device_, s.memory, nullptr);
    s.view = VK_NULL_HANDLE;
    s.image = VK_NULL_HANDLE;
    s.memory = VK_NULL_HANDLE;
    s.width = s.height = 0;
    s.rendered = false;
}

Result<void> Presenter::createImage(FrameSlot& s, int width, int height)
{
    destroyImage(s);
    VkImageCreateInfo ici{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
    ici.imageType = VK_IMAGE_TYPE_2D;
    ici.format = kRenderFormat;
    ici.extent = {std::uint32_t(width), std::uint32_t(height), 1};
    ici.mipLevels = 1;
    ici.arrayLayers = 1;
    ici.samples = VK_SAMPLE_COUNT_1_BIT;
    ici.tiling = VK_IMAGE_TILING_OPTIMAL;
    ici.usage = VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
    ici.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    if (VkResult r = vkCreateImage(device_, &ici, nullptr, &s.image); r != VK_SUCCESS)
        return vk::error("vkCreateImage", r);
    VkMemoryRequirements req{};
    vkGetImageMemoryRequirements(device_, s.image, &req);
    auto type = memoryType(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    if (!type)
        type = memoryType(req.memoryTypeBits, 0);
    if (!type)
        return type.failure();
    VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    ai.allocationSize = req.size;
    ai.memoryTypeIndex = *type;
    if (VkResult r = vkAllocateMemory(device_, &ai, nullptr, &s.memory); r != VK_SUCCESS)
        return vk::error("vkAllocateMemory (the viewer's render image)", r);
    if (VkResult r = vkBindImageMemory(device_, s.image, s.memory, 0); r != VK_SUCCESS)
        return vk::error("vkBindImageMemory", r);
    VkImageViewCreateInfo vci{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vci.image = s.image;
    vci.viewType = VK_IMAGE_VIEW_TYPE_2D;
    vci.format = kRenderFormat;
    vci.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    if (VkResult r = vkCreateImageView(device_, &vci, nullptr, &s.view); r != VK_SUCCESS)
        return vk::error("vkCreateImageView", r);
    s.width = width;
    s.height = height;
    return {};
}

Result<void> Presenter::prepare(FrameSlot& s, GpuVolume volume, const Frame& frame, std::uint64_t version)
{
    const int w = frame.width(), h = frame.height();
    auto info = renderer_->frameInfo(s.frame);
    const bool reuse = info && info->width == w && info->height == h && s.width == w && s.height == h &&
                       info->scheme == frame.scheme();
    if (reuse) {
        auto u = info->volume == volume ? renderer_->updateFrame(s.frame, frame)
                                        : renderer_->updateFrame(s.frame, volume, frame);
        if (!u)
            return u.failure();
    } else {
        renderer_->destroyFrame(s.frame);
        s.frame = GpuFrame();
        if (s.width != w || s.height != h)
            if (auto c = createImage(s, w, h); !c)
                return c.failure();
        auto f = renderer_->createFrame(volume, frame);
        if (!f)
            return f.failure();
        s.frame = *f;
        if (auto t = renderer_->setTarget(s.frame, RenderTarget::image(s.view, kRenderFormat, w, h)); !t)
            return t.failure();
    }
    s.version = version;
    return {};
}

Result<void> Presenter::dropFrames()
{
    if (VkResult r = vkDeviceWaitIdle(device_); r != VK_SUCCESS)
        return vk::error("vkDeviceWaitIdle", r);
    for (FrameSlot& s : slots_) {
        renderer_->destroyFrame(s.frame);
        s.frame = GpuFrame();
        s.version = 0;
    }
    return {};
}

Result<void> Presenter::wait(const FrameSlot& s)
{
    if (VkResult r = vkWaitForFences(device_, 1, &s.fence, VK_TRUE, UINT64_MAX); r != VK_SUCCESS)
        return vk::error("vkWaitForFences", r);
    return {};
}

Result<void> Presenter::screenshotBuffer(VkDeviceSize bytes)
{
    if (bytes <= shotBytes_)
        return {};
    if (shotMemory_) {
        vkDestroyBuffer(device_, shotBuffer_, nullptr);
        vkFreeMemory(device_, shotMemory_, nullptr);
        shotBuffer_ = VK_NULL_HANDLE;
        shotMemory_ = VK_NULL_HANDLE;
        shotBytes_ = 0;
    }
    VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bci.size = bytes;
    bci.usage = VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    if (VkResult e = vkCreateBuffer(device_, &bci, nullptr, &shotBuffer_); e != VK_SUCCESS)
        return vk::error("vkCreateBuffer (screenshot)", e);
    VkMemoryRequirements req{};
    vkGetBufferMemoryRequirements(device_, shotBuffer_, &req);
    auto type = memoryType(req.memoryTypeBits, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
    if (!type)
        return type.failure();
    VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    ai.allocationSize = req.size;
    ai.memoryTypeIndex = *type;
    VkResult e = vkAllocateMemory(device_, &ai, nullptr, &shotMemory_);
    if (e == VK_SUCCESS)
        e = vkBindBufferMemory(device_, shotBuffer_, shotMemory_, 0);
    if (e == VK_SUCCESS)
        e = vkMapMemory(device_, shotMemory_, 0, VK_WHOLE_SIZE, 0, &shotMapped_);
    if (e != VK_SUCCESS)
        return vk::error("the screenshot buffer", e);
    shotBytes_ = bytes;
    return {};
}

Result<void> Presenter::present(FrameSlot& s, const Present& what, bool* outOfDate)
{
    *outOfDate = false;
    if (!swapchain_) {
        *outOfDate = true;
        return {};
    }
    std::uint32_t index = 0;
    VkResult r = vkAcquireNextImageKHR(device_, swapchain_, UINT64_MAX, s.acquired, VK_NULL_HANDLE, &index);
    if (r == VK_ERROR_OUT_OF_DATE_KHR) {
        *outOfDate = true;
        return {};
    }
    if (r != VK_SUCCESS && r != VK_SUBOPTIMAL_KHR)
        return vk::error("vkAcquireNextImageKHR", r);
    const bool shot = what.screenshot && canRead_;
    if (what.screenshot && !canRead_)
        return fail(ErrorCode::unsupported, "the window's swapchain images cannot be read back for a screenshot");
    if (shot)
        if (auto b = screenshotBuffer(VkDeviceSize(extent_.width) * extent_.height * 4); !b)
            return b.failure();

    VkCommandBuffer cmd = s.cmd;
    if (VkResult e = vkResetCommandBuffer(cmd, 0); e != VK_SUCCESS)
        return vk::error("vkResetCommandBuffer", e);
    VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    if (VkResult e = vkBeginCommandBuffer(cmd, &bi); e != VK_SUCCESS)
        return vk::error("vkBeginCommandBuffer", e);
    if (what.render || !s.rendered) {
        // The renderer's contract: the image in GENERAL, earlier accesses (the last blit's reads)
        // ordered before compute.
        barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                imageBarrier(s.image, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_GENERAL, 0,
                             VK_ACCESS_SHADER_WRITE_BIT));
        if (auto rr = renderer_->recordRender(cmd, s.frame); !rr) {
            vkEndCommandBuffer(cmd);
            return rr.failure();
        }
        barrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                imageBarrier(s.image, VK_IMAGE_LAYOUT_GENERAL, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                             VK_ACCESS_SHADER_WRITE_BIT, VK_ACCESS_TRANSFER_READ_BIT));
        s.rendered = true;
    }
    VkImage target = images_[index];
    barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
            imageBarrier(target, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 0,
                         VK_ACCESS_TRANSFER_WRITE_BIT));
    // Same size: a copy of every texel (NEAREST, format conversion only, exact for UNORM8); a
    // reduced render is scaled up with linear filtering.
    VkImageBlit blit{};
    blit.srcSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    blit.srcOffsets[1] = {s.width, s.height, 1};
    blit.dstSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    blit.dstOffsets[1] = {int(extent_.width), int(extent_.height), 1};
    const bool same = s.width == int(extent_.width) && s.height == int(extent_.height);
    vkCmdBlitImage(cmd, s.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, target, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1,
                   &blit, same ? VK_FILTER_NEAREST : VK_FILTER_LINEAR);
    VkImageLayout layout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
    VkPipelineStageFlags lastStage = VK_PIPELINE_STAGE_TRANSFER_BIT;
    VkAccessFlags lastAccess = VK_ACCESS_TRANSFER_WRITE_BIT;
    if (what.panel) {
        what.panel(cmd, framebuffers_[index], extent_); // leaves PRESENT_SRC (the pass's final layout)
        layout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
        lastStage = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
        lastAccess = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
    }
    if (shot) {
        barrier(cmd, lastStage, VK_PIPELINE_STAGE_TRANSFER_BIT,
                imageBarrier(target, layout, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, lastAccess, VK_ACCESS_TRANSFER_READ_BIT));
        VkBufferImageCopy copy{};
        copy.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
        copy.imageExtent = {extent_.width, extent_.height, 1};
        vkCmdCopyImageToBuffer(cmd, target, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, shotBuffer_, 1, &copy);
        VkBufferMemoryBarrier hb{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER};
        hb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
        hb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
        hb.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
        hb.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
        hb.buffer = shotBuffer_;
        hb.size = VK_WHOLE_SIZE;
        vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 0, nullptr, 1, &hb, 0,
                             nullptr);
        layout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
        lastStage = VK_PIPELINE_STAGE_TRANSFER_BIT;
        lastAccess = 0; // reads only
    }
    if (layout != VK_IMAGE_LAYOUT_PRESENT_SRC_KHR)
        barrier(cmd, lastStage, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT,
                imageBarrier(target, layout, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR, lastAccess, 0));
    if (VkResult e = vkEndCommandBuffer(cmd); e != VK_SUCCESS)
        return vk::error("vkEndCommandBuffer", e);

    if (VkResult e = vkResetFences(device_, 1, &s.fence); e != VK_SUCCESS)
        return vk::error("vkResetFences", e);
    const VkPipelineStageFlags waitStage = VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
    VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    si.waitSemaphoreCount = 1;
    si.pWaitSemaphores = &s.acquired;
    si.pWaitDstStageMask = &waitStage;
    si.commandBufferCount = 1;
    si.pCommandBuffers = &cmd;
    si.signalSemaphoreCount = 1;
    si.pSignalSemaphores = &done_[index];
    if (VkResult e = vkQueueSubmit(ctx_->queue(), 1, &si, s.fence); e != VK_SUCCESS)
        return vk::error("vkQueueSubmit", e);
    if (shot) {
        shotPending_ = true;
        shotBgra_ = format_ == VK_FORMAT_B8G8R8A8_UNORM;
        shotExtent_ = extent_;
        shotSlotFence_ = s.fence;
    }

    VkPresentInfoKHR pi{VK_STRUCTURE_TYPE_PRESENT_INFO_KHR};
    pi.waitSemaphoreCount = 1;
    pi.pWaitSemaphores = &done_[index];
    pi.swapchainCount = 1;
    pi.pSwapchains = &swapchain_;
    pi.pImageIndices = &index;
    r = vkQueuePresentKHR(ctx_->queue(), &pi);
    if (r == VK_ERROR_OUT_OF_DATE_KHR || r == VK_SUBOPTIMAL_KHR)
        *outOfDate = true;
    else if (r != VK_SUCCESS)
        return vk::error("vkQueuePresentKHR", r);
    return {};
}

Result<Screenshot> Presenter::screenshot()
{
    if (!shotPending_)
        return fail(ErrorCode::invalid_argument, "no screenshot was asked for");
    if (VkResult r = vkWaitForFences(device_, 1, &shotSlotFence_, VK_TRUE, UINT64_MAX); r != VK_SUCCESS)
        return vk::error("vkWaitForFences", r);
    shotPending_ = false;
    Screenshot shot;
    shot.width = int(shotExtent_.width);
    shot.height = int(shotExtent_.height);
    const std::size_t n = std::size_t(shot.width) * std::size_t(shot.height);
    shot.rgba.resize(n * 4);
    const auto* src = static_cast<const std::uint8_t*>(shotMapped_);
    const bool bgra = shotBgra_;
    for (std::size_t i = 0; i < n; ++i) {
        shot.rgba[4 * i + 0] = src[4 * i + (bgra ? 2 : 0)];
        shot.rgba[4 * i + 1] = src[4 * i + 1];
        shot.rgba[4 * i + 2] = src[4 * i + (bgra ? 0 : 2)];
        shot.rgba[4 * i + 3] = 255; // the window is opaque
    }
    return shot;
}

} // namespace bccray::view
