// memory.hpp - device memory: the choice of memory types and the allocator (one allocation per
// buffer or image, owned through the Registry), with the accounting RendererStats reports.
#pragma once

#include <cstdint>

#include <vulkan/vulkan.h>

#include <bccray/error.hpp>

namespace bccray {

struct Device;
class Registry;

struct GpuBuffer
{
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkDeviceSize size = 0;      // what the buffer holds
    VkDeviceSize allocated = 0; // the memory allocated for it
    void* mapped = nullptr;     // null for device-local memory that the host cannot map
};

// A 3D image in device-local memory, and its view (hardware filtering: host/upload.cpp).
struct GpuImage
{
    VkImage image = VK_NULL_HANDLE;
    VkImageView view = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkDeviceSize allocated = 0;
};

// Where a buffer lives: Device, volumes and the frames' inputs (host-writable unless staged);
// Upload, staging buffers; Readback, what the host reads.
enum class Memory
{
    Device,
    Upload,
    Readback
};

class DeviceMemory
{
public:
    // Device: the largest device-local heap (not a small BAR window), host-visible too where it
    // can be, else volumes are staged. Upload: host-visible coherent, preferably not device-local.
    // Readback: host-visible coherent, preferably cached.
    Result<void> init(const Device& d, bool stageUploads);
    // Whether volumes and the frames' inputs go through staging copies.
    bool staged() const { return staged_; }

    // Buffers and their memory belong to `owner` (Registry) until destroyBuffer.
    Result<GpuBuffer> createBuffer(Registry& reg, std::uint64_t owner, VkDeviceSize size, const char* name,
                                   VkBufferUsageFlags usage, Memory memory);
    void destroyBuffer(Registry& reg, std::uint64_t owner, GpuBuffer& b);
    // b holds at least `size` bytes afterwards (a new buffer where it was smaller).
    Result<void> ensureBuffer(Registry& reg, std::uint64_t owner, GpuBuffer& b, VkDeviceSize size, const char* name,
                              VkBufferUsageFlags usage, Memory memory);

    // A sampled 3D image of one level that transfers write (optimal tiling, device-local memory)
    // and its view, owned by `owner` until destroyImage.
    Result<GpuImage> createImage3D(Registry& reg, std::uint64_t owner, VkFormat format, VkExtent3D extent,
                                   const char* name);
    void destroyImage(Registry& reg, std::uint64_t owner, GpuImage& image);

    std::size_t allocations() const { return allocations_; }
    VkDeviceSize bytes() const { return bytes_; }

private:
    // Memory of `type` for `req` (~0u: none fits), owned by `owner` and counted.
    Result<VkDeviceMemory> allocate(Registry& reg, std::uint64_t owner, const VkMemoryRequirements& req,
                                    std::uint32_t type, const char* name);
    // Frees memory that allocate() made for `owner` and takes it off the counts (nothing if it is not the owner's).
    void release(Registry& reg, std::uint64_t owner, VkDeviceMemory memory, VkDeviceSize allocated);
    // `preferred` where the resource allows it, else the first allowed type with `need` (~0u: none).
    std::uint32_t typeFor(std::uint32_t allowed, std::uint32_t preferred, VkMemoryPropertyFlags need) const;

    const Device* d_ = nullptr;
    VkPhysicalDeviceMemoryProperties mem_{};
    std::uint32_t deviceType_ = 0, uploadType_ = 0, readbackType_ = 0;
    bool staged_ = false;
    std::size_t allocations_ = 0;
    VkDeviceSize bytes_ = 0;
};

} // namespace bccray
