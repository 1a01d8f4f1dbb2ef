// submit.hpp - the thin submit-and-wait layer used by the `bccray` command and the tests (never
// by Renderer itself): record into a one-time command buffer, submit, wait on a fence (through
// the library's one helper, host/submit_wait.hpp).
#pragma once

#include <functional>
#include <memory>
#include <type_traits>

#include <vulkan/vulkan.h>

#include "context.hpp"
#include "result.hpp"
#include "vk_functions.hpp"

namespace bccray {

class Submitter
{
public:
    static Result<std::unique_ptr<Submitter>> create(const Context& ctx);
    ~Submitter();
    Submitter(const Submitter&) = delete;
    Submitter& operator=(const Submitter&) = delete;

    // Records with `fill`, submits on the context's queue and waits for completion. A fill that
    // returns an error (Renderer::recordRender's) submits nothing and returns it.
    Result<void> run(const std::function<Result<void>(VkCommandBuffer)>& fill);
    template <class F>
        requires std::is_void_v<std::invoke_result_t<F&, VkCommandBuffer>>
    Result<void> run(F&& fill)
    {
        return run(std::function<Result<void>(VkCommandBuffer)>([&](VkCommandBuffer cmd) -> Result<void> {
            fill(cmd);
            return {};
        }));
    }

private:
    Submitter() = default;
    const Context* ctx_ = nullptr;
    VulkanFunctions vk_{};
    VkCommandPool pool_ = VK_NULL_HANDLE;
    VkCommandBuffer cmd_ = VK_NULL_HANDLE;
    VkFence fence_ = VK_NULL_HANDLE;
};

} // namespace bccray
