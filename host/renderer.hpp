// renderer.hpp - the Vulkan renderer that an application embeds (through <bccray/bccray.hpp>) and
// that the `bccray` command and the tests use through a thin submit-and-wait layer (submit.hpp):
// volumes as texel buffers, per-frame data in host-visible buffers, one compute pipeline per
// reconstruction scheme, renders recorded into the caller's command buffer.
//
// Ownership. The renderer never creates, submits to or owns the instance, device or queue it is
// given; they must outlive it. Everything it creates it releases: destroyVolume, destroyFrame,
// destroyProbe release one object, and destroying the renderer releases whatever is left.
//
// Threads. No global state: several renderers may share a device. One renderer is used by one
// thread at a time (thread-compatible); GpuVolume, GpuFrame and GpuProbe belong to the renderer
// that made them.
//
// Errors. Every call that can fail returns Result (a value or a one-line message); no exception
// leaves the API (an allocation failure inside becomes an error) and nothing aborts.
//
// Synchronisation (bccray never submits, except in the upload helper that is handed a VkQueue).
// The barriers it records order work within one queue: submit uploads and renders to the same
// queue of the family given at creation, or order them with the application's semaphores.
//   createVolume   with a command buffer: records copies from staging buffers, then a barrier
//                  from transfer writes to compute-shader reads. Submit it before, or in, the
//                  command buffer that renders; call finishUpload() once it has completed.
//   createFrame,   write the frame's parameters, transfer-function table and macrocells into
//   updateFrame    host-coherent memory: the submit that follows makes them visible. Where volumes
//                  are staged, that memory is a staging copy, and recordRender records its copy
//                  into device-local buffers (below). Not while a submitted command buffer that
//                  renders the frame is pending. updateFrame rewrites the frame's descriptor set
//                  only when a buffer had to grow or the volume changed (which invalidates command
//                  buffers already recorded with the frame); setTarget always rewrites the target's.
//   recordRender   records nothing for a destroyed or foreign frame.
//                  On entry: a target image is in VK_IMAGE_LAYOUT_GENERAL, and earlier accesses to
//                  the target (image or buffer) are ordered before VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT
//                  (image) or VK_PIPELINE_STAGE_TRANSFER_BIT (buffer) by the application's barrier.
//                  Recorded: a barrier from earlier compute-shader and transfer writes to this
//                  render's compute-shader and transfer accesses (the frame's own buffers: renders
//                  of one frame may follow each other); where volumes are staged, the copies of
//                  the frame's inputs and a barrier from their transfer writes to compute-shader
//                  reads; timestamp resets and writes (frames with timestamps); the ray dispatch;
//                  a barrier from its shader writes to the target pass's reads, the target pass
//                  (a compute dispatch writing the image, or a copy into the buffer), and a barrier
//                  from all of these writes to host reads (readback()).
//                  On exit: the image is still in VK_IMAGE_LAYOUT_GENERAL, written by
//                  VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT with VK_ACCESS_SHADER_WRITE_BIT; a buffer
//                  target was written by VK_PIPELINE_STAGE_TRANSFER_BIT with VK_ACCESS_TRANSFER_WRITE_BIT.
//                  The application's barrier makes these writes available to its next use.
//   recordProbe    the dispatch and the barrier to host reads (probeValues()).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <span>
#include <string>

#include <vulkan/vulkan.h>

#include "cpu_raycaster.hpp"
#include "render_setup.hpp"
#include "result.hpp"
#include "vk_functions.hpp"

namespace bccray {

// The application's Vulkan objects. Instance and device are Vulkan 1.2 or later (the instance
// created with VkApplicationInfo::apiVersion >= VK_API_VERSION_1_2: the shaders are SPIR-V 1.5);
// no device feature or extension is needed. The device has a queue of the family below.
struct DeviceHandles
{
    VkInstance instance = VK_NULL_HANDLE;
    VkPhysicalDevice physicalDevice = VK_NULL_HANDLE;
    VkDevice device = VK_NULL_HANDLE;
    std::uint32_t queueFamily = 0; // a family with VK_QUEUE_COMPUTE_BIT
    // Where every Vulkan function comes from (volk and other loaders, interposers): null is the
    // loader's vkGetInstanceProcAddr. Device functions are resolved with the vkGetDeviceProcAddr
    // it returns.
    PFN_vkGetInstanceProcAddr getInstanceProcAddr = nullptr;
    // Passed to every vkCreate*, vkAllocate* and vkDestroy*/vkFree* call (null: the driver's).
    // Must stay valid for the renderer's lifetime.
    const VkAllocationCallbacks* allocator = nullptr;
    PFN_vkSetDebugUtilsObjectNameEXT setObjectName = nullptr; // optional: names bccray's objects
};

struct GpuBuffer
{
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkDeviceSize size = 0;
    void* mapped = nullptr; // null for device-local memory that the host cannot map
};

// A volume resident on the device: the samples in their own voxel type, read through R8_UINT,
// R16_UINT or R32_UINT texel-buffer views (shaders/shared/voxel.h decodes them), split by linear
// index into bricks of 2^brickShift samples where one texel buffer cannot hold them all
// (shaders/bricks.glsl). Destroy with Renderer::destroyVolume.
struct GpuVolume
{
    std::array<GpuBuffer, BCC_MAX_BRICKS> bricks{};
    std::array<VkBufferView, BCC_MAX_BRICKS> views{};
    // Staging buffers of a recorded upload, released by Renderer::finishUpload (or destroyVolume).
    std::array<GpuBuffer, BCC_MAX_BRICKS> staging{};
    int brickCount = 0;
    int brickShift = 30;
    Lattice lattice;
    VoxelType type = VoxelType::Float32;
    std::uint64_t id = 0;        // the renderer's name for it (0: none)
    const void* owner = nullptr; // the renderer that made it
};

struct RendererOptions
{
    // Directory of the pipeline cache (pipelines-VENDOR-DEVICE.bin there), read at creation and
    // written back at destruction, so that a later run skips the driver's compilation (empty: none).
    std::string pipelineCacheDir;
    // Volumes go to device-local memory through staging copies even where the device-local
    // memory is host-visible too (where it is not, they always do). Tests use it to run the
    // discrete-GPU path on lavapipe.
    bool stageUploads = false;
};

// How createVolume gets the samples to device-local memory that the host cannot write. Where the
// volume memory is host-visible (lavapipe, integrated GPUs, resizable BAR) the samples are written
// directly and neither is used, unless RendererOptions::stageUploads is set.
struct VolumeUpload
{
    // Record the copies here; the application submits it (on the renderer's queue family) and
    // calls Renderer::finishUpload once it has completed.
    VkCommandBuffer commands = VK_NULL_HANDLE;
    // Or: bccray records, submits on this queue of the renderer's family and waits (the helper).
    VkQueue queue = VK_NULL_HANDLE;
    // Bricks of at most this many samples (0: as many as one texel buffer holds; tests use small).
    std::uint64_t maxBrickSamples = 0;
};

// Where recordRender leaves the image, besides the frame's own rgba32f buffer that readback()
// reads. An image: a 2D storage image view of the frame's size in one of the three formats,
// pixel (x, y) the ray of image column x and row y from the top. R8G8B8A8_UNORM holds the bytes
// `bccray render` writes to its PNG (round(clamp(c, 0, 1) * 255), alpha opaque);
// R16G16B16A16_SFLOAT and R32G32B32A32_SFLOAT hold the colour composited over the background and
// the accumulated opacity. A buffer: width * height rgba32f pixels at `offset`, rows from the top.
struct RenderTarget
{
    enum class Kind
    {
        None,
        Image,
        Buffer
    };
    Kind kind = Kind::None;
    VkImageView imageView = VK_NULL_HANDLE;
    VkFormat format = VK_FORMAT_UNDEFINED;
    int width = 0, height = 0; // the image's extent: must equal the frame's
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceSize offset = 0;  // a multiple of 4
    VkDeviceSize bufferSize = VK_WHOLE_SIZE; // the buffer's size, if the application knows it (checked)

    static RenderTarget image(VkImageView view, VkFormat format, int width, int height)
    {
        RenderTarget t;
        t.kind = Kind::Image;
        t.imageView = view;
        t.format = format;
        t.width = width;
        t.height = height;
        return t;
    }
    static RenderTarget storageBuffer(VkBuffer buffer, VkDeviceSize offset = 0, VkDeviceSize size = VK_WHOLE_SIZE)
    {
        RenderTarget t;
        t.kind = Kind::Buffer;
        t.buffer = buffer;
        t.offset = offset;
        t.bufferSize = size;
        return t;
    }
};

// Per-render resources: parameters, transfer-function table, macrocells, output image and sample
// counts, and the target pass. Destroy with Renderer::destroyFrame.
struct GpuFrame
{
    GpuBuffer params, tf, pixels, counts, cells;
    // Where volumes are staged: the host's copies of params, tf and cells, which recordRender
    // copies into them, and the bytes each holds.
    std::array<GpuBuffer, 3> staging{};
    std::array<VkDeviceSize, 3> inputBytes{};
    std::uint64_t volume = 0;  // the volume (its id) that the descriptor set reads
    VkDescriptorPool pool = VK_NULL_HANDLE;
    VkDescriptorSet set = VK_NULL_HANDLE;
    VkQueryPool timestamps = VK_NULL_HANDLE;
    int width = 0, height = 0;
    Scheme scheme = Scheme::CCTrilinear;
    std::uint32_t variant = 0; // the pipeline variant (features the frame uses, Renderer::variantOf)
    VkPipeline pipeline = VK_NULL_HANDLE;
    RenderTarget target;       // setTarget's
    VkDescriptorPool targetPool = VK_NULL_HANDLE;
    VkDescriptorSet targetSet = VK_NULL_HANDLE; // the image pass's
    VkPipeline targetPipeline = VK_NULL_HANDLE;
    std::uint64_t id = 0;      // the renderer's name for it (0: none)
    const void* owner = nullptr; // the renderer that made it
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
    std::uint64_t id = 0;
    const void* owner = nullptr;
};

class Renderer
{
public:
    static Result<std::unique_ptr<Renderer>> create(const DeviceHandles& handles, const RendererOptions& options = {});
    // Releases every pipeline and every volume, frame and probe not yet destroyed. The device
    // must be idle as far as the renderer's work is concerned.
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    // Creates the render pipeline for the scheme, the volume's layout and the features `frame`
    // uses if it does not exist yet (createFrame does it otherwise).
    Result<VkPipeline> pipeline(const GpuVolume& vol, Scheme scheme, const Frame& frame);

    // Uploads the samples (VolumeUpload says how). Fails if the volume needs more than
    // BCC_MAX_BRICKS bricks or the device memory is short; nothing is left allocated then.
    Result<GpuVolume> createVolume(const Volume& vol, const VolumeUpload& upload = {});
    // Releases the staging buffers of a recorded upload, once its command buffer has completed.
    void finishUpload(GpuVolume& v);
    void destroyVolume(GpuVolume& v);

    // Allocates the frame's buffers and writes params and transfer function; timestamps adds a
    // query pool for render timing where the queue family has timestamps (renderMilliseconds
    // says when it has none). The scheme's pipeline is created on its first frame.
    Result<GpuFrame> createFrame(const GpuVolume& vol, const Frame& frame, Scheme scheme, bool timestamps);
    // A new frame (camera, settings, transfer function) of the same volume, scheme and image size
    // into an existing GpuFrame, growing its buffers where needed; keeps the target.
    Result<void> updateFrame(GpuFrame& f, const GpuVolume& vol, const Frame& frame);
    // Where recordRender writes (RenderTarget); Kind::None: only the frame's own buffer. Not
    // while a submitted command buffer that renders the frame is pending.
    Result<void> setTarget(GpuFrame& f, const RenderTarget& target);
    void destroyFrame(GpuFrame& f);

    // Records the render (synchronisation above). warmup dispatches a single workgroup and no
    // target pass, enough to make the driver compile the pipelines, so that a following full
    // render measures rendering alone.
    void recordRender(VkCommandBuffer cmd, const GpuFrame& f, bool warmup = false) const;

    // The frame's image and sample counts, after the submission has completed.
    Result<RenderOutput> readback(const GpuFrame& f) const;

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
    const float* probeValues(const GpuProbe& p) const; // null for a destroyed or foreign probe
    // Milliseconds between the recorded timestamps, once a timed (not warm-up) render of the
    // frame has completed; an error before.
    Result<double> renderMilliseconds(const GpuFrame& f) const;

    // The functions the renderer calls (DeviceHandles::getInstanceProcAddr's).
    const VulkanFunctions& functions() const { return vk_; }
    // Volumes, frames and probes created and not yet destroyed, and the Vulkan objects made for
    // them (buffers, memory, views, pools): tests check that failures leave none behind.
    int liveObjects() const { return int(live_.size()); }
    std::size_t ownedHandles() const { return owned_.size(); }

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

    // Where a buffer lives (init() chooses the types): Device, volumes and the frames' inputs
    // (host-writable unless staged); Upload, staging buffers; Readback, what the host reads.
    enum class Memory
    {
        Device,
        Upload,
        Readback
    };

    Renderer() = default;
    Result<void> init(const DeviceHandles& handles, const RendererOptions& options);
    Result<void> createKernel(Kernel& k);
    void destroyKernel(Kernel& k);
    Result<VkPipeline> kernelPipeline(Kernel& k, Scheme scheme, const Variant& variant);
    Result<VkPipeline> createComputePipeline(std::span<const std::uint32_t> code, VkPipelineLayout layout,
                                             const VkSpecializationInfo* spec);
    Result<VkPipeline> targetPipeline(VkFormat format);
    // A pool of one set and the set (owned: destroying the pool frees the set).
    Result<void> allocateSet(std::uint64_t owner, VkDescriptorSetLayout layout,
                             std::span<const VkDescriptorPoolSize> sizes, VkDescriptorPool* pool, VkDescriptorSet* set,
                             const char* name);
    Result<void> allocateKernelSet(std::uint64_t owner, const Kernel& k, VkDescriptorPool* pool, VkDescriptorSet* set,
                                   const char* name);
    // Binding 1 and n.. are the volume's bricks; the other bindings below n are buffers[i].
    void writeSet(const Kernel& k, VkDescriptorSet set, const GpuBuffer* const* buffers, const GpuVolume& vol) const;
    Result<GpuVolume> uploadVolume(const Volume& vol, const VolumeUpload& upload);
    Result<void> writeFrame(GpuFrame& f, const GpuVolume& vol, const Frame& frame);
    Result<void> bindTarget(GpuFrame& f, const RenderTarget& target);
    // b holds at least `size` bytes afterwards (a new buffer where it was smaller).
    Result<void> ensureBuffer(std::uint64_t owner, GpuBuffer& b, VkDeviceSize size, const char* name,
                              VkBufferUsageFlags usage, Memory memory);
    // Records with `fill` into a one-time command buffer, submits it on `queue` and waits.
    Result<void> submitAndWait(VkQueue queue, const std::function<void(VkCommandBuffer)>& fill);
    void recordTargetPass(VkCommandBuffer cmd, const GpuFrame& f) const;
    void savePipelineCache();
    // Buffers, memory, views, pools and query pools belong to the object (its id) made with them.
    Result<GpuBuffer> createBuffer(std::uint64_t owner, VkDeviceSize size, const char* name,
                                   VkBufferUsageFlags usage, Memory memory);
    void destroyBuffer(std::uint64_t owner, GpuBuffer& b);
    template <class T>
    void name(VkObjectType type, T handle, const char* n) const;
    // Every buffer, memory, view, pool and query pool made for a volume, frame or probe, until it
    // is destroyed: destroying twice is harmless, and the destructor releases what is left.
    template <class T>
    void own(std::uint64_t owner, VkObjectType type, T handle);
    template <class T>
    bool disown(std::uint64_t owner, VkObjectType type, T handle); // false: not (or no longer) the owner's
    void releaseOwned();
    // Made by this renderer and not yet destroyed.
    template <class T>
    bool mine(const T& object) const
    {
        return object.owner == this && live_.count(object.id) == 1;
    }
    // Starts an object's life: destroying it releases whatever was made for it from here on.
    template <class T>
    void adopt(T& object)
    {
        object.id = ++nextId_;
        object.owner = this;
        live_.insert(object.id);
    }

    DeviceHandles h_{};
    VulkanFunctions vk_{};
    const VkAllocationCallbacks* alloc_ = nullptr;
    RendererOptions options_;
    VkPhysicalDeviceProperties props_{};
    VkPhysicalDeviceMemoryProperties mem_{};
    std::uint32_t deviceType_ = 0, uploadType_ = 0, readbackType_ = 0; // Memory's types
    bool stageVolumes_ = false;    // volumes go through staging copies
    std::uint32_t timestampBits_ = 0; // timestampValidBits of the queue family
    Kernel raycast_, probe_;
    // The target pass (shaders/target.comp): pixels buffer in, storage image out, one pipeline per
    // image format.
    VkDescriptorSetLayout targetSetLayout_ = VK_NULL_HANDLE;
    VkPipelineLayout targetLayout_ = VK_NULL_HANDLE;
    std::map<VkFormat, VkPipeline> targetPipelines_;
    VkPipelineCache cache_ = VK_NULL_HANDLE;
    std::string cachePath_;
    std::map<std::pair<VkObjectType, std::uint64_t>, std::uint64_t> owned_; // (type, handle) -> owner id
    std::set<std::uint64_t> live_; // ids of the volumes, frames and probes not yet destroyed
    std::uint64_t nextId_ = 0;
};

} // namespace bccray
