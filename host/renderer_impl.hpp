// renderer_impl.hpp - what stands behind the Renderer's handles: the objects (volumes, frames,
// probes) by id, and the parts that make them (memory, registry, pipelines). Each group of
// operations lives in its own file: renderer.cpp (creation, the public calls), upload.cpp
// (volumes, staging), frame.cpp (frames, the render), target_pass.cpp, probe.cpp.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <unordered_map>

#include <bccray/renderer.hpp>

#include "device.hpp"
#include "memory.hpp"
#include "pipelines.hpp"
#include "registry.hpp"

namespace bccray {

// A volume resident on the device: the samples in their own voxel type, read through R8_UINT,
// R16_UINT or R32_UINT texel-buffer views (shaders/shared/voxel.h decodes them), split by linear
// index into bricks of 2^brickShift samples where one texel buffer cannot hold them all
// (shaders/bricks.glsl).
struct VolumeData
{
    std::uint64_t id = 0;
    std::array<GpuBuffer, BCC_MAX_BRICKS> bricks{};
    std::array<VkBufferView, BCC_MAX_BRICKS> views{};
    // Staging buffers of a recorded upload, released by finishUpload (or destroyVolume).
    std::array<GpuBuffer, BCC_MAX_BRICKS> staging{};
    int brickCount = 0;
    int brickShift = 30;
    // The lattice gradients (VolumeUpload::latticeGradients): R32_UINT texels, one per sample.
    GpuBuffer gradients, gradientStaging;
    VkBufferView gradientView = VK_NULL_HANDLE;
    // The packed neighbours (VolumeUpload::packedNeighbours): RGBA texels of the voxel width, one
    // copy on CC, one per stack axis on BCC (upload.cpp: packNeighbourQuads).
    GpuBuffer packed, packedStaging;
    VkBufferView packedView = VK_NULL_HANDLE;
    // Hardware filtering (VolumeUpload::hardwareFiltering): CC one image, BCC one per coset
    // (shaders/filtered.glsl), and the staging buffer they are copied from until finishUpload.
    std::array<GpuImage, BCC_FILTERED_IMAGES> filtered{};
    GpuBuffer filteredStaging;
    bool hasFilteredImages() const { return filtered[0].view != VK_NULL_HANDLE; }
    // The views of both bindings (CC: its one image at both, so that every module's declarations
    // are bound).
    std::array<VkImageView, BCC_FILTERED_IMAGES> filteredViews() const
    {
        return {filtered[0].view, filtered[1].view ? filtered[1].view : filtered[0].view};
    }
    Lattice lattice;
    VoxelType type = VoxelType::Float32;
};

// Per-render resources: parameters, transfer-function table, macrocells, output image and sample
// counts, and the target pass.
struct FrameData
{
    std::uint64_t id = 0;
    GpuBuffer params, tf, pixels, counts, cells;
    VkBufferView tfView = VK_NULL_HANDLE; // tf as RGBA32F texels (the shader's samplerBuffer)
    // Where volumes are staged: the host's copies of params, tf and cells, which recordRender
    // copies into them, and the bytes each holds.
    std::array<GpuBuffer, 3> staging{};
    std::array<VkDeviceSize, 3> inputBytes{};
    std::uint64_t volume = 0; // the volume (its id) that the descriptor set reads
    DescriptorSet set;
    VkQueryPool timestamps = VK_NULL_HANDLE;
    int width = 0, height = 0;
    Scheme scheme = Scheme::CCTrilinear;
    VkPipeline pipeline = VK_NULL_HANDLE;
    bool filtered = false; // the pipeline reads the volume's filtered images
    RenderTarget target; // setTarget's
    DescriptorSet targetSet; // the image pass's
    VkPipeline targetPipeline = VK_NULL_HANDLE;
};

// Points evaluated by one scheme on the device.
struct ProbeData
{
    std::uint64_t id = 0;
    GpuBuffer params, points, values;
    DescriptorSet set;
    std::size_t capacity = 0; // points per batch
    std::size_t count = 0;    // points in the current batch
    Scheme scheme = Scheme::CCTrilinear;
    VkPipeline pipeline = VK_NULL_HANDLE;
};

struct Renderer::Impl
{
    Device dev;
    Registry reg;
    DeviceMemory mem;
    Pipelines pipes;
    std::uint32_t timestampBits = 0; // timestampValidBits of the queue family
    std::unordered_map<std::uint64_t, VolumeData> volumes;
    std::unordered_map<std::uint64_t, FrameData> frames;
    std::unordered_map<std::uint64_t, ProbeData> probes;
    std::uint64_t nextId = 0;

    Result<void> init(const DeviceHandles& handles, const RendererOptions& options);
    ~Impl();

    // upload.cpp
    Result<std::uint64_t> createVolume(const Volume& vol, const VolumeUpload& upload);
    void finishUpload(VolumeData& v);
    void destroyVolume(VolumeData& v); // erases it
    // Records with `fill` into a one-time command buffer, submits it on `queue` and waits.
    Result<void> submitAndWait(VkQueue queue, const std::function<void(VkCommandBuffer)>& fill);

    // frame.cpp
    Result<std::uint64_t> createFrame(const VolumeData& vol, const Frame& frame, const FrameOptions& options);
    Result<void> writeFrame(FrameData& f, const VolumeData& vol, const Frame& frame);
    void destroyFrame(FrameData& f); // erases it
    void recordRender(VkCommandBuffer cmd, const FrameData& f, bool warmup) const;
    Result<RenderOutput> readback(const FrameData& f) const;
    Result<double> renderMilliseconds(const FrameData& f) const;

    // target_pass.cpp
    Result<void> bindTarget(FrameData& f, const RenderTarget& target);
    void recordTargetPass(VkCommandBuffer cmd, const FrameData& f) const;

    // probe.cpp
    std::size_t maxProbeBatch() const;
    Result<std::uint64_t> createProbe(const VolumeData& vol, const sh::RenderParams& params, Scheme scheme,
                                      std::size_t capacity);
    void destroyProbe(ProbeData& p); // erases it
    void setProbePoints(ProbeData& p, std::span<const glm::vec3> points) const;
    void recordProbe(VkCommandBuffer cmd, const ProbeData& p) const;

    VkDeviceSize bytesOf(const VolumeData& v) const;
    VkDeviceSize bytesOf(const FrameData& f) const;
};

// Compute-shader writes -> host reads: the exit barrier of every recorded dispatch.
void recordHostReadBarrier(const VulkanFunctions& vk, VkCommandBuffer cmd, VkPipelineStageFlags srcStages,
                           VkAccessFlags srcAccess);

// Why a scheme cannot render a volume of another grid: "scheme X is for the Y grid, the volume is Z".
std::string gridMismatch(Scheme scheme, Grid volumeGrid);

} // namespace bccray
