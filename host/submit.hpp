// submit.hpp - the thin submit-and-wait layer used by the `bccray` command and the tests (never
// by Renderer itself): record into a one-time command buffer, submit, wait on a fence.
#pragma once

#include <functional>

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

    // Records with `fill`, submits on the context's queue and waits for completion.
    Result<void> run(const std::function<void(VkCommandBuffer)>& fill);

private:
    Submitter() = default;
    const Context* ctx_ = nullptr;
    VulkanFunctions vk_{};
    VkCommandPool pool_ = VK_NULL_HANDLE;
    VkCommandBuffer cmd_ = VK_NULL_HANDLE;
    VkFence fence_ = VK_NULL_HANDLE;
};

} // namespace bccray
