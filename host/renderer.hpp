// renderer.hpp - the Vulkan backend: volumes as texel buffers, transfer functions as storage buffers, one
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
#include <map>
#include <memory>
#include <span>
#include <string>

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

// A volume resident on the device: the samples in their own voxel type, read through R8_UINT,
// R16_UINT or R32_UINT texel-buffer views (shaders/shared/voxel.h decodes them), split by linear
// index into bricks of 2^brickShift samples where one texel buffer cannot hold them all
// (shaders/bricks.glsl). Destroy with Renderer::destroyVolume.
struct GpuVolume
{
    std::array<GpuBuffer, BCC_MAX_BRICKS> bricks{};
    std::array<VkBufferView, BCC_MAX_BRICKS> views{};
    int brickCount = 0;
    int brickShift = 30;
    Lattice lattice;
    VoxelType type = VoxelType::Float32;
};

struct RendererOptions
{
    // Directory of the pipeline cache (pipelines-VENDOR-DEVICE.bin there), read at creation and
    // written back at destruction, so that a later run skips the driver's compilation (empty: none).
    std::string pipelineCacheDir;
};

// Per-render resources: parameters, transfer-function table, output image and sample counts.
// Destroy with Renderer::destroyFrame.
struct GpuFrame
{
    GpuBuffer params, tf, pixels, counts, cells;
    VkDescriptorPool pool = VK_NULL_HANDLE;
    VkDescriptorSet set = VK_NULL_HANDLE;
    VkQueryPool timestamps = VK_NULL_HANDLE;
    int width = 0, height = 0;
    Scheme scheme = Scheme::CCTrilinear;
    std::uint32_t variant = 0; // the pipeline variant (features the frame uses, Renderer::variantOf)
    VkPipeline pipeline = VK_NULL_HANDLE;
    bool live = false;         // created and not yet destroyed
};

// Points evaluated by one scheme on the device (`bccray probe`). Destroy with Renderer::destroyProbe.
struct GpuProbe
{
    GpuBuffer params, points, values;
    VkDescriptorPool pool = VK_NULL_HANDLE;
    VkDescriptorSet set = VK_NULL_HANDLE;
    std::size_t capacity = 0; // points per batch
    std::size_t count = 0;    // points in the current batch
    Scheme scheme = Scheme::CCTrilinear;
    VkPipeline pipeline = VK_NULL_HANDLE;
    bool live = false;
};

class Renderer
{
public:
    static Result<std::unique_ptr<Renderer>> create(const DeviceHandles& handles, const RendererOptions& options = {});
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    // Creates the render pipeline for the scheme, the volume's layout and the features `frame`
    // uses if it does not exist yet (createFrame does it otherwise).
    Result<VkPipeline> pipeline(const GpuVolume& vol, Scheme scheme, const Frame& frame);

    // Uploads the samples, in bricks of at most maxBrickSamples (0: as many as the device's
    // texel buffers hold; tests use small bricks). Fails if the volume needs more than
    // BCC_MAX_BRICKS bricks or the device memory is short.
    Result<GpuVolume> createVolume(const Volume& vol, std::uint64_t maxBrickSamples = 0);
    void destroyVolume(GpuVolume& v);

    // Allocates the frame's buffers and writes params and transfer function; timestamps adds a
    // query pool for render timing. The scheme's pipeline is created on its first frame.
    Result<GpuFrame> createFrame(const GpuVolume& vol, const Frame& frame, Scheme scheme, bool timestamps);
    void destroyFrame(GpuFrame& f);

    // Records the render. warmup dispatches a single workgroup, enough to make the driver compile
    // the pipeline, so that a following full render measures rendering alone.
    void recordRender(VkCommandBuffer cmd, const GpuFrame& f, bool warmup = false) const;

    RenderOutput readback(const GpuFrame& f) const;

    // Probing: `params` needs the lattice and shear fields only (probeParams()). A batch is
    // written with setProbePoints, recorded with recordProbe (same synchronisation as
    // recordRender), and read with probeValues once the submission has completed.
    Result<GpuProbe> createProbe(const GpuVolume& vol, const sh::RenderParams& params, Scheme scheme,
                                 std::size_t capacity);
    void destroyProbe(GpuProbe& p);
    // The most points one batch may hold on this device.
    std::size_t maxProbeBatch() const;
    void setProbePoints(GpuProbe& p, const glm::vec3* points, std::size_t count) const;
    void recordProbe(VkCommandBuffer cmd, const GpuProbe& p) const;
    const float* probeValues(const GpuProbe& p) const;
    // Milliseconds between the recorded timestamps (after the submission completed).
    Result<double> renderMilliseconds(const GpuFrame& f) const;

private:
    // A pipeline variant: the values of the specialisation constants (shaders/raycast.comp), one
    // field of bits each.
    struct Variant
    {
        bool adaptive = false;
        int stackAxis = 2;
        bool fetchBound = false;
        int voxelType = BCC_VOXEL_FLOAT32;
        int mode = BCC_MODE_DVR;
        bool shading = false;
        bool preclass = false;
        bool jitter = false;
        bool skip = false;
        int bricks = 1;
        int brickShift = 30;

        std::uint32_t key() const;
        int featureSet() const; // the compiled feature set (raycastSpirv), -1 if none has it
    };

    // One compute shader compiled per scheme, all with the same bindings (0..n-1: storage buffers,
    // the volume's first brick at 1; n..n+BCC_MAX_BRICKS-2: its other bricks), each specialised into
    // pipelines on first use.
    struct Kernel
    {
        const char* name = "";
        std::uint32_t bindings = 0; // n
        std::uint32_t totalBindings() const { return bindings + BCC_MAX_BRICKS - 1; }
        std::span<const std::uint32_t> (*spirv)(int scheme, int featureSet) = nullptr;
        VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
        VkPipelineLayout layout = VK_NULL_HANDLE;
        std::map<std::pair<int, std::uint32_t>, VkPipeline> pipelines; // (scheme, variant key)
    };
    static Variant variantOf(const GpuVolume& vol, const Frame& frame);

    Renderer() = default;
    Result<void> createKernel(Kernel& k);
    void destroyKernel(Kernel& k);
    Result<VkPipeline> kernelPipeline(Kernel& k, Scheme scheme, const Variant& variant);
    // Binding 1 and n.. are the volume's bricks; the other bindings below n are buffers[i].
    Result<void> allocateSet(const Kernel& k, const GpuBuffer* const* buffers, const GpuVolume& vol,
                             VkDescriptorPool* pool, VkDescriptorSet* set, const char* name);
    void savePipelineCache();
    Result<GpuBuffer> createBuffer(VkDeviceSize size, const char* name,
                                   VkBufferUsageFlags usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    void destroyBuffer(GpuBuffer& b);
    template <class T>
    void name(VkObjectType type, T handle, const char* n) const;

    DeviceHandles h_{};
    VkPhysicalDeviceProperties props_{};
    VkPhysicalDeviceMemoryProperties mem_{};
    std::uint32_t memoryType_ = 0;
    std::uint32_t timestampBits_ = 0; // timestampValidBits of the queue family
    Kernel raycast_, probe_;
    VkPipelineCache cache_ = VK_NULL_HANDLE;
    std::string cachePath_;
    int liveObjects_ = 0; // volumes, frames and probes not yet destroyed: must be 0 at destruction
};

} // namespace bccray
