// pipelines.hpp - the compute kernels (raycast, probe, target pass): descriptor-set and pipeline
// layouts, pipeline variants specialised on first use, the pipeline cache, and the descriptor
// sets of the objects that bind them.
#pragma once

#include <cstdint>
#include <map>
#include <span>
#include <string>

#include <vulkan/vulkan.h>

#include <bccray/error.hpp>
#include <bccray/render_setup.hpp>

namespace bccray {

struct Device;
class Registry;

// The shaders' interface as the host sees it: binding numbers, workgroup sizes and
// specialisation-constant ids, from the header the shaders include (shaders/shared/interface.h,
// through params.h).
namespace iface {
// params, volume brick 0, transfer function, pixels, counts, macrocells (then bricks 1..)
constexpr std::uint32_t kRaycastBindings = BCC_RAYCAST_BINDING_BRICKS;
constexpr std::uint32_t kRaycastParams = BCC_BINDING_PARAMS, kRaycastTransfer = BCC_RAYCAST_BINDING_TF,
                        kRaycastPixels = BCC_RAYCAST_BINDING_PIXELS, kRaycastCounts = BCC_RAYCAST_BINDING_COUNTS,
                        kRaycastCells = BCC_RAYCAST_BINDING_CELLS, kRaycastGradients = BCC_RAYCAST_BINDING_GRADIENTS,
                        kRaycastPacked = BCC_RAYCAST_BINDING_PACKED;
// params, volume brick 0, points, values (then bricks 1..)
constexpr std::uint32_t kProbeBindings = BCC_PROBE_BINDING_BRICKS;
constexpr std::uint32_t kProbeParams = BCC_BINDING_PARAMS, kProbePoints = BCC_PROBE_BINDING_POINTS,
                        kProbeValues = BCC_PROBE_BINDING_VALUES;
constexpr std::uint32_t kMaxBindings = kRaycastBindings + BCC_MAX_BRICKS - 1;
// The hardware-filtering images follow the bricks in both kernels (Kernel::filteredBinding).
static_assert(BCC_RAYCAST_BINDING_FILTERED == kRaycastBindings + BCC_MAX_BRICKS - 1 &&
                  BCC_PROBE_BINDING_FILTERED == kProbeBindings + BCC_MAX_BRICKS - 1,
              "shaders/shared/interface.h: the filtered bindings follow the bricks");
// The volume is uniform texel buffers (R8/R16/R32_UINT) in both kernels: texelFetch is faster than
// a storage-buffer load on lavapipe, and maxTexelBufferElements (2^27 there) exceeds
// maxStorageBufferRange (128 MiB).
constexpr std::uint32_t kVolumeBinding = BCC_BINDING_VOLUME;
constexpr std::uint32_t kTargetPixels = BCC_TARGET_BINDING_PIXELS, kTargetImage = BCC_TARGET_BINDING_IMAGE;
constexpr std::uint32_t kGroupSize = BCC_RAYCAST_GROUP_SIZE;     // local_size_x/y of raycast.comp and target.comp
constexpr std::uint32_t kProbeGroupSize = BCC_PROBE_GROUP_SIZE;  // local_size_x of probe.comp
// constant_id i is the i-th of these (ids 4..6 are compile-time feature sets now; ignored).
enum Constant : std::uint32_t
{
    kAdaptive = BCC_CONSTANT_ADAPTIVE,
    kStackAxis = BCC_CONSTANT_STACK_AXIS,
    kFetchBound = BCC_CONSTANT_FETCH_ONLY,
    kVoxelType = BCC_CONSTANT_VOXEL_TYPE,
    kMode, // 4..6: retired ids, still filled
    kShading,
    kPreclass,
    kJitter = BCC_CONSTANT_JITTER,
    kSkip = BCC_CONSTANT_SKIP,
    kBricks = BCC_CONSTANT_BRICKS,
    kBrickShift = BCC_CONSTANT_BRICK_SHIFT,
    kLatticeGradients = BCC_CONSTANT_LATTICE_GRADIENTS,
    kPacked = BCC_CONSTANT_PACKED,
    kBlock = BCC_CONSTANT_BLOCK,
    kConstantCount = BCC_CONSTANT_COUNT
};
static_assert(kMode == 4 && kPreclass == 6 && kJitter == 7 && kBrickShift + 1 == kLatticeGradients &&
                  kLatticeGradients + 1 == kPacked && kPacked + 1 == kBlock && kBlock + 1 == kConstantCount,
              "the constant ids are dense: the specialisation data is indexed by id");
} // namespace iface

// A pipeline variant: the values of the specialisation constants, one field of bits each.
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
    bool latticeGradients = false; // shading from the lattice gradients
    bool packed = false;           // the scheme reads the volume's packed neighbours (fetchQuad)
    bool block = false;            // a block of the lattice (distributed rendering)
    bool filtered = false;         // hardware filtering: the scheme's filtered module (a module, not a constant)

    std::uint32_t key() const;
    int featureSet() const; // the compiled feature set (raycastSpirv), -1 if none has it
    // The variant that renders `frame` from a volume of `bricks` bricks of 2^brickShift samples.
    // A volume with hardware-filtering images renders the schemes that have a filtered path with
    // it, except pre-classified and block frames (they read the samples).
    static Variant of(const Frame& frame, int bricks, int brickShift, bool packedNeighbours = false,
                      bool filteredImages = false);
};

// One compute shader compiled per scheme, all with the same bindings (0..n-1: storage buffers,
// the volume's first brick at 1; n..n+BCC_MAX_BRICKS-2: its other bricks), each specialised into
// pipelines on first use.
struct Kernel
{
    const char* name = "";
    std::uint32_t bindings = 0; // n
    // Bindings below n that are uniform texel buffers (bit i: binding i; raycast: the transfer
    // function, so that a lookup is a texel fetch: lavapipe reads a storage buffer at a per-lane
    // index lane by lane, bounds-checked, docs/design.md#speed); the others are storage buffers.
    std::uint32_t texelBindings = 0;
    // Bindings below n that are uniform buffers (raycast: the parameter block, which lavapipe then
    // reads once per SIMD row instead of lane by lane).
    std::uint32_t uniformBindings = 0;
    bool isTexel(std::uint32_t i) const { return i < bindings && ((texelBindings >> i) & 1u) != 0; }
    bool isUniform(std::uint32_t i) const { return i < bindings && ((uniformBindings >> i) & 1u) != 0; }
    VkDescriptorType typeOf(std::uint32_t i) const;
    std::uint32_t totalBindings() const { return bindings + BCC_MAX_BRICKS - 1; }
    // The hardware-filtering images (combined image samplers with the renderer's immutable
    // sampler) follow: totalBindings() .. totalBindings() + BCC_FILTERED_IMAGES - 1.
    std::uint32_t filteredBinding() const { return totalBindings(); }
    std::span<const std::uint32_t> (*spirv)(int scheme, int featureSet, bool filtered) = nullptr;
    VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
    VkPipelineLayout layout = VK_NULL_HANDLE;
    std::map<std::pair<int, std::uint32_t>, VkPipeline> pipelines; // (scheme, variant key)
};

// A pool of one set and the set (destroying the pool frees the set).
struct DescriptorSet
{
    VkDescriptorPool pool = VK_NULL_HANDLE;
    VkDescriptorSet set = VK_NULL_HANDLE;
};

class Pipelines
{
public:
    Result<void> init(const Device& d, const std::string& cacheDir);
    // Saves the cache and destroys every pipeline and layout.
    void destroy();

    Kernel raycast, probe;
    // The target pass (shaders/target.comp): pixels buffer in, storage image out; the extent as a
    // push constant.
    VkDescriptorSetLayout targetSetLayout = VK_NULL_HANDLE;
    VkPipelineLayout targetLayout = VK_NULL_HANDLE;

    Result<VkPipeline> kernelPipeline(Kernel& k, Scheme scheme, const Variant& variant);
    Result<VkPipeline> targetPipeline(VkFormat format);
    std::size_t count() const;

    // Sets owned by `owner` (Registry).
    Result<DescriptorSet> allocateSet(Registry& reg, std::uint64_t owner, VkDescriptorSetLayout layout,
                                      std::span<const VkDescriptorPoolSize> sizes, const char* name) const;
    Result<DescriptorSet> allocateKernelSet(Registry& reg, std::uint64_t owner, const Kernel& k, const char* name) const;
    // Binding 1 and n.. are the volume's bricks (views; bricks it does not have repeat brick 0);
    // the other bindings below n are views[i] where k.isTexel(i), else buffers[i].
    // filtered: the volume's hardware-filtering image views (none: those bindings stay unwritten;
    // only the filtered modules read them).
    void writeKernelSet(const Kernel& k, VkDescriptorSet set, const VkBuffer* buffers, const VkBufferView* views,
                        std::span<const VkBufferView> bricks, std::span<const VkImageView> filtered = {}) const;
    // Linear filtering, clamp to edge, normalised coordinates, one level: the immutable sampler of
    // the hardware-filtering bindings.
    VkSampler filteredSampler = VK_NULL_HANDLE;

private:
    Result<void> createKernel(Kernel& k);
    void destroyKernel(Kernel& k);
    Result<VkPipeline> createComputePipeline(std::span<const std::uint32_t> code, VkPipelineLayout layout,
                                             const VkSpecializationInfo* spec);

    const Device* d_ = nullptr;
    std::map<VkFormat, VkPipeline> targetPipelines_;
    VkPipelineCache cache_ = VK_NULL_HANDLE;
    std::string cachePath_;
};

// -DBCC_TARGET_FORMAT of shaders/target.comp for a storage-image format, -1 if none.
int targetFormatIndex(VkFormat f);

} // namespace bccray
