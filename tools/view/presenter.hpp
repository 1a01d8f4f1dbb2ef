// presenter.hpp - the viewer's way to the screen, on the library's public API only: a swapchain
// for the window's surface, frames in flight (a command buffer, fence and semaphores each), and per
// frame a storage image that Renderer::recordRender writes (RenderTarget, R8G8B8A8_UNORM: the bytes
// of `bccray render`'s PNG), blitted to the swapchain image, with the panel drawn over it by a
// render pass the panel records into. A screenshot reads back the swapchain image that was
// presented, so that it shows exactly what the window got.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include <vulkan/vulkan.h>

#include "context.hpp"
#include "renderer.hpp"
#include "result.hpp"

namespace bccray::view {

// One frame in flight.
struct FrameSlot
{
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    VkFence fence = VK_NULL_HANDLE;
    VkSemaphore acquired = VK_NULL_HANDLE;
    VkImage image = VK_NULL_HANDLE; // what the renderer writes
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkImageView view = VK_NULL_HANDLE;
    int width = 0, height = 0;
    bool rendered = false; // image holds a render (layout TRANSFER_SRC_OPTIMAL), else undefined
    GpuFrame frame;        // the renderer's frame whose target is `image`
    std::uint64_t version = 0; // the scene version `image` shows (0: none)
};

// A presented image read back (rgba8, rows from the top, alpha opaque).
struct Screenshot
{
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgba;
};

class Presenter
{
public:
    static constexpr int kFramesInFlight = 2;

    static Result<std::unique_ptr<Presenter>> create(const Context& ctx, Renderer& renderer, int width, int height);
    ~Presenter(); // waits for the device, then releases everything it made (frames included)
    Presenter(const Presenter&) = delete;
    Presenter& operator=(const Presenter&) = delete;

    // The swapchain for a window of this framebuffer size (after a resize, or when presentation
    // reported it out of date). A zero size (minimised) keeps the old one.
    Result<void> recreate(int width, int height);
    VkExtent2D extent() const { return extent_; }
    VkFormat format() const { return format_; }
    std::uint32_t imageCount() const { return std::uint32_t(images_.size()); }
    // The render pass the panel draws with (load the blitted image, leave it for presentation).
    VkRenderPass panelPass() const { return panelPass_; }

    // The slot of the next frame, once its previous submission has completed.
    Result<FrameSlot*> nextSlot();
    // Gives `slot` an image and a renderer frame of this size for `frame` (recreated when the size
    // changed, else updateFrame).
    Result<void> prepare(FrameSlot& slot, GpuVolume volume, const Frame& frame, std::uint64_t version);
    // Forgets every slot's renderer frame (before the volume they render is destroyed).
    Result<void> dropFrames();

    // Acquires a swapchain image, records (render when `render`, blit, `panel` into panelPass(),
    // a copy for the screenshot when `screenshot`), submits and presents. `outOfDate` is set when
    // the swapchain must be recreated (nothing was presented then).
    struct Present
    {
        bool render = true;
        bool screenshot = false;
        std::function<void(VkCommandBuffer, VkFramebuffer, VkExtent2D)> panel; // null: no panel
    };
    Result<void> present(FrameSlot& slot, const Present& what, bool* outOfDate);
    // The screenshot of the last present() that asked for one, once its frame completed.
    Result<Screenshot> screenshot();

    // Waits until the last submission of `slot` has completed.
    Result<void> wait(const FrameSlot& slot);

private:
    Presenter() = default;
    Result<void> createSwapchain(int width, int height);
    void destroySwapchain(VkSwapchainKHR keep = VK_NULL_HANDLE);
    Result<void> createImage(FrameSlot& slot, int width, int height);
    void destroyImage(FrameSlot& slot);
    Result<std::uint32_t> memoryType(std::uint32_t bits, VkMemoryPropertyFlags want) const;
    Result<void> screenshotBuffer(VkDeviceSize bytes); // a mapped host buffer of at least `bytes`

    const Context* ctx_ = nullptr;
    Renderer* renderer_ = nullptr;
    VkDevice device_ = VK_NULL_HANDLE;
    VkCommandPool pool_ = VK_NULL_HANDLE;
    FrameSlot slots_[kFramesInFlight];
    int next_ = 0;

    VkSwapchainKHR swapchain_ = VK_NULL_HANDLE;
    VkFormat format_ = VK_FORMAT_UNDEFINED;
    VkExtent2D extent_{0, 0};
    bool canRead_ = false; // the swapchain images allow TRANSFER_SRC (screenshots)
    std::vector<VkImage> images_;
    std::vector<VkImageView> views_;
    std::vector<VkFramebuffer> framebuffers_;
    std::vector<VkSemaphore> done_; // per swapchain image: its frame's commands completed
    VkRenderPass panelPass_ = VK_NULL_HANDLE;

    // The screenshot's host buffer and the fence of the frame that fills it.
    VkBuffer shotBuffer_ = VK_NULL_HANDLE;
    VkDeviceMemory shotMemory_ = VK_NULL_HANDLE;
    VkDeviceSize shotBytes_ = 0;
    void* shotMapped_ = nullptr;
    VkFence shotSlotFence_ = VK_NULL_HANDLE; // the slot's fence (not owned)
    VkExtent2D shotExtent_{0, 0};
    bool shotBgra_ = false;
    bool shotPending_ = false;
};

} // namespace bccray::view
