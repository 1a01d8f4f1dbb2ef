// <bccray/renderer.hpp> - the Vulkan renderer that an application embeds (through <bccray/bccray.hpp>)
// and that the `bccray` command and the tests use through a thin submit-and-wait layer (tools/vulkan/):
// volumes as texel buffers, per-frame data in host-visible buffers, one compute pipeline per
// reconstruction scheme, renders recorded into the caller's command buffer.
//
// Ownership. The renderer never creates, submits to or owns the instance, device or queue it is
// given; they must outlive it. Everything it creates it releases: destroyVolume, destroyFrame,
// destroyProbe release one object, and destroying the renderer releases whatever is left.
// GpuVolume, GpuFrame and GpuProbe are opaque handles (an id): copies name the same object, a
// destroyed object's handles are refused with ErrorCode::invalid_argument, and destroying twice
// is harmless. A frame renders the volume it was created (or last updated) with: destroying that
// volume makes its frames refuse to record until updateFrame gives them another.
//
// Threads. No global state: several renderers may share a device. One renderer is used by one
// thread at a time (thread-compatible); GpuVolume, GpuFrame and GpuProbe belong to the renderer
// that made them.
//
// Errors. Every call that can fail returns Result (a value, or an Error: ErrorCode, the VkResult
// where a Vulkan call failed, a one-line message; <bccray/error.hpp>); no exception leaves the API
// (an allocation failure inside becomes out_of_host_memory) and nothing aborts.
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
//   recordRender   records nothing, and returns invalid_argument, for a destroyed or foreign frame
//                  or one whose volume was destroyed.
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

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include <vulkan/vulkan.h>

#include <bccray/cpu_raycaster.hpp>
#include <bccray/error.hpp>
#include <bccray/render_setup.hpp>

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

class Renderer;

// Opaque handles: an object's id within the renderer that made it. Copies name the same object;
// a default-constructed handle names none. Renderer::volumeInfo and friends answer queries.
template <class Tag>
class Handle
{
public:
    Handle() = default;
    std::uint64_t id() const { return id_; } // 0: none
    friend bool operator==(const Handle&, const Handle&) = default;

private:
    friend class Renderer;
    Handle(std::uint64_t id, const void* owner) : id_(id), owner_(owner) {}
    std::uint64_t id_ = 0;
    const void* owner_ = nullptr;
};

using GpuVolume = Handle<struct VolumeTag>; // samples on the device
using GpuFrame = Handle<struct FrameTag>;   // one render's resources
using GpuProbe = Handle<struct ProbeTag>;   // points evaluated on the device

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
    // Also build the lattice gradients (<bccray/gradients.hpp>, on the CPU) and keep them with the
    // volume (4 bytes per sample, one texel buffer): frames that shade with Gradients::Lattice need
    // them.
    bool latticeGradients = false;
    // Also keep each sample's neighbours in its plane in one texel, so that an interpolation reads
    // a 2x2 quad of a plane in one fetch (the same values: images are unchanged). CC: the 2x2 quad
    // in its z plane (4x the samples' memory), read by trilinear: 2 texels instead of 8. BCC: the
    // quad of the next points of its coset in the planes of each stack axis (12x the samples'
    // memory, packedNeighbourBytes), read by sheared trilinear (2 texels instead of 8) and the
    // plane schemes. All in one texel buffer, which must hold them (maxTexelBufferElements).
    bool packedNeighbours = false;
    // Also copy the samples into 3D images that the device filters (hardware filtering): frames
    // and probes of CC trilinear and BCC sheared then reconstruct the value with linearly filtered
    // fetches (CC: one; BCC: one from each coset's image, and a linear interpolation between them)
    // instead of eight texel reads and the interpolation arithmetic. Not the CPU's values bit for
    // bit: the device's filter weights are fixed point (subTexelPrecisionBits); the difference is
    // bounded by hardwareFilteringErrorBound (docs/design.md#hardware-filtering). Other schemes,
    // pre-classified frames and blocks of a lattice render exactly from the texel buffers, and so
    // do the lattice gradients' channels. Samples of uint8, uint16 (R8_UNORM, R16_UNORM) or
    // float32 (R32_SFLOAT, where the device filters it linearly), each image within
    // maxImageDimension3D; the copy needs `commands` or `queue` whatever the memory (images are
    // written by the device). Adds the samples' memory once more (BCC: and up to three planes).
    bool hardwareFiltering = false;
};

// Whether frames and probes of scheme s use a volume's hardware-filtering images (CC trilinear
// and BCC sheared).
bool schemeHasHardwareFiltering(Scheme s);

// The most a hardware-filtered value may differ from the exact path's at the same point, for a
// device whose filter weights have `subTexelBits` fractional bits
// (VkPhysicalDeviceLimits::subTexelPrecisionBits), a volume of samples of `type` whose largest
// dimension is `maxDimension`, where the samples that the scheme reads there span `range`
// (largest less smallest) and are at most `magnitude` in absolute value. Derived in
// docs/design.md#hardware-filtering; tests/test_filtered.cpp checks it.
double hardwareFilteringErrorBound(Scheme s, int subTexelBits, int maxDimension, VoxelType type, double range,
                                   double magnitude);

// The device memory that VolumeUpload::packedNeighbours adds for `vol`, in bytes: 4 times the
// samples' bytes on CC; on BCC 12 times, and a plane more per copy. What an application weighs
// before asking for them.
std::uint64_t packedNeighbourBytes(const Volume& vol);
// Whether frames of scheme s read the packed neighbours where the volume has them: CC trilinear,
// BCC sheared, bilinear and bilinear-mid (the others read one texel per sample).
bool schemeReadsPackedNeighbours(Scheme s);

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

struct FrameOptions
{
    // A query pool for render timing (renderMilliseconds), where the queue family has timestamps
    // (FrameInfo::timestamps says whether the frame got one).
    bool timestamps = false;
};

struct RenderOptions
{
    // One workgroup and no target pass: enough to make the driver compile the pipelines, so that
    // a following full render measures rendering alone.
    bool warmup = false;
};

struct VolumeInfo
{
    Lattice lattice;             // grid, dimensions, origin and spacing
    VoxelType type = VoxelType::Float32;
    std::uint64_t samples = 0;
    int bricks = 0;              // texel buffers the samples are split into
    VkDeviceSize bytes = 0;      // the samples' bytes on the device (the bricks' sizes)
    bool uploadPending = false;  // staging buffers of a recorded upload not yet released (finishUpload)
    bool hardwareFiltering = false; // it has the images of VolumeUpload::hardwareFiltering
    VkDeviceSize deviceBytes = 0; // device memory allocated for it (staging included)
};

struct FrameInfo
{
    int width = 0, height = 0;
    Scheme scheme = Scheme::CCTrilinear;
    GpuVolume volume;             // the volume it renders
    bool volumeAlive = false;     // false once that volume was destroyed (recordRender refuses)
    bool timestamps = false;      // it has a query pool (renderMilliseconds)
    bool hardwareFiltering = false; // it renders through the volume's filtered images
    RenderTarget::Kind target = RenderTarget::Kind::None;
    VkDeviceSize deviceBytes = 0; // device memory allocated for it
};

struct ProbeInfo
{
    Scheme scheme = Scheme::CCTrilinear;
    std::size_t capacity = 0; // points per batch
    std::size_t count = 0;    // points in the current batch
    VkDeviceSize deviceBytes = 0;
};

// What the renderer holds: tests check that failures leave nothing behind and that long runs stay
// flat.
struct RendererStats
{
    int volumes = 0, frames = 0, probes = 0;  // created and not yet destroyed
    std::size_t ownedHandles = 0;            // Vulkan objects made for them (buffers, memory, views, pools)
    std::size_t pipelines = 0;               // compute pipelines made so far (kept until destruction)
    std::size_t allocations = 0;             // live vkAllocateMemory allocations
    VkDeviceSize deviceBytes = 0;            // bytes of those allocations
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

    // Uploads the samples (VolumeUpload says how). Fails if the volume needs more than
    // BCC_MAX_BRICKS bricks or the device memory is short; nothing is left allocated then.
    Result<GpuVolume> createVolume(const Volume& vol, const VolumeUpload& upload = {});
    // Releases the staging buffers of a recorded upload, once its command buffer has completed.
    Result<void> finishUpload(GpuVolume v);
    void destroyVolume(GpuVolume v); // harmless for a destroyed, foreign or empty handle
    Result<VolumeInfo> volumeInfo(GpuVolume v) const;

    // Creates the render pipeline for the frame's scheme, the volume's layout and the features
    // the frame uses if it does not exist yet (createFrame and updateFrame do it otherwise), so
    // that its compilation can be timed or done ahead.
    Result<void> preparePipeline(GpuVolume vol, const Frame& frame);

    // Allocates the frame's buffers and writes parameters and transfer function. The frame renders
    // `vol` with frame.scheme (prepareFrame's): the scheme is given once, by the Frame.
    Result<GpuFrame> createFrame(GpuVolume vol, const Frame& frame, const FrameOptions& options = {});
    // A new frame (camera, settings, transfer function, scheme of the same grid) of the same image
    // size into an existing GpuFrame, growing its buffers where needed; keeps the target. On
    // failure the frame is unchanged.
    Result<void> updateFrame(GpuFrame f, const Frame& frame);
    // The same, rendering another volume from now on.
    Result<void> updateFrame(GpuFrame f, GpuVolume vol, const Frame& frame);
    // Where recordRender writes (RenderTarget); Kind::None: only the frame's own buffer. Not
    // while a submitted command buffer that renders the frame is pending.
    Result<void> setTarget(GpuFrame f, const RenderTarget& target);
    void destroyFrame(GpuFrame f);
    Result<FrameInfo> frameInfo(GpuFrame f) const;

    // Records the render (synchronisation above). A destroyed or foreign frame, one whose volume
    // was destroyed, or a null command buffer: invalid_argument, nothing recorded.
    Result<void> recordRender(VkCommandBuffer cmd, GpuFrame f, const RenderOptions& options = {}) const;

    // The frame's image and sample counts, after the submission has completed.
    Result<RenderOutput> readback(GpuFrame f) const;
    // Milliseconds between the recorded timestamps, once a timed (not warm-up) render of the
    // frame has completed; not_ready before, invalid_argument for a frame without timestamps.
    Result<double> renderMilliseconds(GpuFrame f) const;

    // Probing `vol` in the lattice and shear frame `at` (probeFrame()). A batch is
    // written with setProbePoints, recorded with recordProbe (same synchronisation as
    // recordRender), and read with probeValues once the submission has completed.
    Result<GpuProbe> createProbe(GpuVolume vol, const ProbeFrame& at, Scheme scheme, std::size_t capacity);
    void destroyProbe(GpuProbe p);
    // The most points one batch may hold on this device.
    std::size_t maxProbeBatch() const;
    // At most the probe's capacity; more is refused.
    Result<void> setProbePoints(GpuProbe p, std::span<const glm::vec3> points);
    Result<void> recordProbe(VkCommandBuffer cmd, GpuProbe p) const;
    Result<std::span<const float>> probeValues(GpuProbe p) const; // the current batch's values
    Result<ProbeInfo> probeInfo(GpuProbe p) const;

    RendererStats stats() const;

private:
    Renderer();
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace bccray
