// renderer.hpp - the Vulkan backend: volumes and transfer functions as storage buffers, one
// compute pipeline per reconstruction scheme, renders recorded into a caller's command buffer.
//
// The renderer never creates, submits to or owns the instance, device or queue it is given; they
// must outlive it. Synchronisation of recordRender():
//   on entry   the frame's buffers were written by the host (mapped, coherent) before the submit
//              that executes the command buffer, which makes them visible; nothing else to wait on.
//   recorded   timestamp query reset and writes (if the frame has a query pool), the dispatch.
//   on exit    a barrier from compute-shader writes to host reads of the output buffers, so
//              readback() is valid once the submission's fence has signalled.
#pragma once

#include <array>
#include <cstdint>
#include <memory>

#include <vulkan/vulkan.h>

#include "cpu_raycaster.hpp"
#include "render_setup.hpp"
#include "result.hpp"

namespace bccray {

struct DeviceHandles
{
    VkInstance instance = VK_NULL_HANDLE;
    VkPhysicalDevice physicalDevice = VK_NULL_HANDLE;
    VkDevice device = VK_NULL_HANDLE;
    std::uint32_t queueFamily = 0;
    PFN_vkSetDebugUtilsObjectNameEXT setObjectName = nullptr; // optional
};

struct GpuBuffer
{
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkDeviceSize size = 0;
    void* mapped = nullptr;
};

// A volume resident on the device. Destroy with Renderer::destroyVolume.
struct GpuVolume
{
    GpuBuffer samples;
    Lattice lattice;
};

// Per-render resources: parameters, transfer-function table, output image and sample counts.
// Destroy with Renderer::destroyFrame.
struct GpuFrame
{
    GpuBuffer params, tf, pixels, counts;
    VkDescriptorPool pool = VK_NULL_HANDLE;
    VkDescriptorSet set = VK_NULL_HANDLE;
    VkQueryPool timestamps = VK_NULL_HANDLE;
    int width = 0, height = 0;
    Scheme scheme = Scheme::CCTrilinear;
    bool live = false; // created and not yet destroyed
};

class Renderer
{
public:
    static Result<std::unique_ptr<Renderer>> create(const DeviceHandles& handles);
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    // Creates the scheme's pipeline if it does not exist yet (createFrame does it otherwise).
    Result<VkPipeline> pipeline(Scheme scheme);

    // Uploads the samples. Fails with the limit's name if the volume exceeds one storage binding.
    Result<GpuVolume> createVolume(const Volume& vol);
    void destroyVolume(GpuVolume& v);

    // Allocates the frame's buffers and writes params and transfer function; timestamps adds a
    // query pool for render timing. The scheme's pipeline is created on its first frame.
    Result<GpuFrame> createFrame(const GpuVolume& vol, const Frame& frame, Scheme scheme, bool timestamps);
    void destroyFrame(GpuFrame& f);

    // Records the render. warmup dispatches a single workgroup, enough to make the driver compile
    // the pipeline, so that a following full render measures rendering alone.
    void recordRender(VkCommandBuffer cmd, const GpuFrame& f, bool warmup = false) const;

    RenderOutput readback(const GpuFrame& f) const;
    // Milliseconds between the recorded timestamps (after the submission completed).
    Result<double> renderMilliseconds(const GpuFrame& f) const;

private:
    Renderer() = default;
    Result<GpuBuffer> createBuffer(VkDeviceSize size, const char* name);
    void destroyBuffer(GpuBuffer& b);
    template <class T>
    void name(VkObjectType type, T handle, const char* n) const;

    DeviceHandles h_{};
    VkPhysicalDeviceProperties props_{};
    VkPhysicalDeviceMemoryProperties mem_{};
    std::uint32_t memoryType_ = 0;
    VkDescriptorSetLayout setLayout_ = VK_NULL_HANDLE;
    VkPipelineLayout pipelineLayout_ = VK_NULL_HANDLE;
    std::array<VkPipeline, kSchemeCount> pipelines_{};
    int liveObjects_ = 0; // volumes and frames not yet destroyed: must be 0 at destruction
};

} // namespace bccray
