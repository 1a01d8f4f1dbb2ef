// panel.hpp - the viewer's panel (Dear ImGui, with its GLFW and Vulkan backends from Debian's
// libimgui-dev): the scene's settings, the transfer-function editor over the volume's histogram,
// saving the scene and a screenshot, and what the last frames cost.
#pragma once

#include <memory>
#include <string>

#include <vulkan/vulkan.h>

#include "context.hpp"
#include "result.hpp"
#include "view_model.hpp"

struct GLFWwindow;

namespace bccray::view {

// What the panel shows about the frames.
struct PanelInfo
{
    double fps = 0.0;        // presented frames per second, over the last second
    double renderMs = 0.0;   // the last full-quality frame's time, record to completion (reduced: estimated)
    int reduction = 1;       // 1: full quality; n: rendered at 1/n of the size
    std::string volume;      // what is loaded: dims, grid, type
};

class Panel
{
public:
    // Installs ImGui's GLFW callbacks (chained to those already set on `window`).
    static Result<std::unique_ptr<Panel>> create(const Context& ctx, GLFWwindow* window, VkRenderPass pass,
                                                 std::uint32_t imageCount);
    ~Panel();
    Panel(const Panel&) = delete;
    Panel& operator=(const Panel&) = delete;

    // Builds this frame's panel; edits go to `model` (changed() / reload() on it).
    void build(ViewModel& model, const PanelInfo& info);
    // Records the panel into `pass` on `framebuffer` (the blitted image is loaded, not cleared).
    void record(VkCommandBuffer cmd, VkFramebuffer framebuffer, VkExtent2D extent);
    void setImageCount(std::uint32_t n);

    bool wantsMouse() const;
    bool wantsKeyboard() const;

private:
    Panel() = default;
    bool editTransferFunction(ViewModel& model); // true when the function changed
    bool editClipping(ViewModel& model);         // true when the clip box or plane changed
    VkDevice device_ = VK_NULL_HANDLE;
    VkDescriptorPool pool_ = VK_NULL_HANDLE;
    VkRenderPass pass_ = VK_NULL_HANDLE;
    bool glfw_ = false, vulkan_ = false, context_ = false;
    // Editor state.
    int selected_ = -1;
    bool dragging_ = false;
    std::string volumePath_, scenePath_ = "scene.json", shotPath_ = "bccray-view.png";
};

} // namespace bccray::view
