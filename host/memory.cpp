#include "memory.hpp"

#include <string>

#include "device.hpp"
#include "registry.hpp"
#include "vk_util.hpp"

namespace bccray {

namespace {

constexpr VkMemoryPropertyFlags kHost = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;

} // namespace

Result<void> DeviceMemory::init(const Device& d, bool stageUploads)
{
    d_ = &d;
    d.vk.GetPhysicalDeviceMemoryProperties(d.h.physicalDevice, &mem_);
    const VkMemoryPropertyFlags local = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
    int largestHeap = -1;
    for (std::uint32_t i = 0; i < mem_.memoryHeapCount; ++i)
        if ((mem_.memoryHeaps[i].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) &&
            (largestHeap < 0 || mem_.memoryHeaps[i].size > mem_.memoryHeaps[largestHeap].size))
            largestHeap = int(i);
    int device = -1, upload = -1, readback = -1;
    auto flagsOf = [&](int t) { return mem_.memoryTypes[t].propertyFlags; };
    for (std::uint32_t i = 0; i < mem_.memoryTypeCount; ++i) {
        const VkMemoryPropertyFlags f = mem_.memoryTypes[i].propertyFlags;
        const int t = int(i);
        if ((f & local) && int(mem_.memoryTypes[i].heapIndex) == largestHeap &&
            (device < 0 || ((f & kHost) == kHost && (flagsOf(device) & kHost) != kHost)))
            device = t;
        if ((f & kHost) != kHost)
            continue;
        if (upload < 0 || (!(f & local) && (flagsOf(upload) & local)))
            upload = t;
        if (readback < 0 || ((f & VK_MEMORY_PROPERTY_HOST_CACHED_BIT) &&
                             !(flagsOf(readback) & VK_MEMORY_PROPERTY_HOST_CACHED_BIT)))
            readback = t;
    }
    if (upload < 0)
        return fail(ErrorCode::unsupported, "the device has no host-visible coherent memory type");
    uploadType_ = std::uint32_t(upload);
    readbackType_ = std::uint32_t(readback);
    deviceType_ = device < 0 ? uploadType_ : std::uint32_t(device);
    staged_ = stageUploads || (flagsOf(int(deviceType_)) & kHost) != kHost;
    return {};
}

std::uint32_t DeviceMemory::typeFor(std::uint32_t allowed, std::uint32_t preferred, VkMemoryPropertyFlags need) const
{
    if (allowed & (1u << preferred))
        return preferred;
    for (std::uint32_t i = 0; i < mem_.memoryTypeCount; ++i)
        if ((allowed & (1u << i)) && (mem_.memoryTypes[i].propertyFlags & need) == need)
            return i;
    return ~0u;
}

Result<VkDeviceMemory> DeviceMemory::allocate(Registry& reg, std::uint64_t owner, const VkMemoryRequirements& req,
                                              std::uint32_t type, const char* n)
{
    if (type == ~0u)
        return fail(ErrorCode::out_of_device_memory, std::string("no memory type on this device can hold ") + n);
    const Device& d = *d_;
    VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    mai.allocationSize = req.size;
    mai.memoryTypeIndex = type;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    if (VkResult e = d.vk.AllocateMemory(d.device(), &mai, d.alloc, &memory); e != VK_SUCCESS)
        return vk::error(std::string("allocating ") + std::to_string(req.size >> 20) + " MiB for " + n, e);
    reg.own(owner, VK_OBJECT_TYPE_DEVICE_MEMORY, memory);
    ++allocations_;
    bytes_ += req.size;
    return memory;
}

void DeviceMemory::release(Registry& reg, std::uint64_t owner, VkDeviceMemory memory, VkDeviceSize allocated)
{
    if (!reg.disown(owner, VK_OBJECT_TYPE_DEVICE_MEMORY, memory))
        return;
    d_->vk.FreeMemory(d_->device(), memory, d_->alloc);
    --allocations_;
    bytes_ -= allocated;
}

Result<GpuBuffer> DeviceMemory::createBuffer(Registry& reg, std::uint64_t owner, VkDeviceSize size, const char* n,
                                             VkBufferUsageFlags usage, Memory memory)
{
    const Device& d = *d_;
    GpuBuffer b;
    b.size = size < 16 ? 16 : size;
    VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bci.size = b.size;
    bci.usage = usage;
    bci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    if (VkResult e = d.vk.CreateBuffer(d.device(), &bci, d.alloc, &b.buffer); e != VK_SUCCESS)
        return vk::error("vkCreateBuffer", e);
    reg.own(owner, VK_OBJECT_TYPE_BUFFER, b.buffer);
    VkMemoryRequirements req;
    d.vk.GetBufferMemoryRequirements(d.device(), b.buffer, &req);
    // The chosen type, else any type the buffer allows with the same essential properties.
    std::uint32_t type = memory == Memory::Upload ? uploadType_ : memory == Memory::Readback ? readbackType_ : deviceType_;
    // What the buffer's use needs: the host writes device memory directly unless it is staged.
    const VkMemoryPropertyFlags need =
        memory != Memory::Device ? kHost : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | (staged_ ? 0 : kHost);
    type = typeFor(req.memoryTypeBits, type, need);
    auto mem = allocate(reg, owner, req, type, n);
    if (!mem) {
        destroyBuffer(reg, owner, b);
        return mem.failure();
    }
    b.memory = *mem;
    b.allocated = req.size;
    VkResult e = d.vk.BindBufferMemory(d.device(), b.buffer, b.memory, 0);
    if (e == VK_SUCCESS && (mem_.memoryTypes[type].propertyFlags & kHost) == kHost)
        e = d.vk.MapMemory(d.device(), b.memory, 0, VK_WHOLE_SIZE, 0, &b.mapped);
    if (e != VK_SUCCESS) {
        destroyBuffer(reg, owner, b);
        return vk::error("binding or mapping buffer memory", e);
    }
    d.name(VK_OBJECT_TYPE_BUFFER, b.buffer, n);
    d.name(VK_OBJECT_TYPE_DEVICE_MEMORY, b.memory, n);
    return b;
}

void DeviceMemory::destroyBuffer(Registry& reg, std::uint64_t owner, GpuBuffer& b)
{
    const Device& d = *d_;
    if (reg.disown(owner, VK_OBJECT_TYPE_BUFFER, b.buffer))
        d.vk.DestroyBuffer(d.device(), b.buffer, d.alloc);
    release(reg, owner, b.memory, b.allocated); // unmaps
    b = GpuBuffer{};
}

Result<GpuImage> DeviceMemory::createImage3D(Registry& reg, std::uint64_t owner, VkFormat format, VkExtent3D extent,
                                             const char* n)
{
    const Device& d = *d_;
    GpuImage im;
    VkImageCreateInfo ici{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
    ici.imageType = VK_IMAGE_TYPE_3D;
    ici.format = format;
    ici.extent = extent;
    ici.mipLevels = 1;
    ici.arrayLayers = 1;
    ici.samples = VK_SAMPLE_COUNT_1_BIT;
    ici.tiling = VK_IMAGE_TILING_OPTIMAL;
    ici.usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
    ici.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    ici.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    if (VkResult e = d.vk.CreateImage(d.device(), &ici, d.alloc, &im.image); e != VK_SUCCESS)
        return vk::error(std::string("vkCreateImage (") + n + ")", e);
    reg.own(owner, VK_OBJECT_TYPE_IMAGE, im.image);
    VkMemoryRequirements req;
    d.vk.GetImageMemoryRequirements(d.device(), im.image, &req);
    auto memory = allocate(reg, owner, req, typeFor(req.memoryTypeBits, deviceType_, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT), n);
    if (!memory) {
        destroyImage(reg, owner, im);
        return memory.failure();
    }
    im.memory = *memory;
    im.allocated = req.size;
    if (VkResult e = d.vk.BindImageMemory(d.device(), im.image, im.memory, 0); e != VK_SUCCESS) {
        destroyImage(reg, owner, im);
        return vk::error("binding image memory", e);
    }
    VkImageViewCreateInfo vci{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vci.image = im.image;
    vci.viewType = VK_IMAGE_VIEW_TYPE_3D;
    vci.format = format;
    vci.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    if (VkResult e = d.vk.CreateImageView(d.device(), &vci, d.alloc, &im.view); e != VK_SUCCESS) {
        im.view = VK_NULL_HANDLE;
        destroyImage(reg, owner, im);
        return vk::error("vkCreateImageView", e);
    }
    reg.own(owner, VK_OBJECT_TYPE_IMAGE_VIEW, im.view);
    d.name(VK_OBJECT_TYPE_IMAGE, im.image, n);
    d.name(VK_OBJECT_TYPE_IMAGE_VIEW, im.view, n);
    d.name(VK_OBJECT_TYPE_DEVICE_MEMORY, im.memory, n);
    return im;
}

void DeviceMemory::destroyImage(Registry& reg, std::uint64_t owner, GpuImage& im)
{
    const Device& d = *d_;
    if (reg.disown(owner, VK_OBJECT_TYPE_IMAGE_VIEW, im.view))
        d.vk.DestroyImageView(d.device(), im.view, d.alloc);
    if (reg.disown(owner, VK_OBJECT_TYPE_IMAGE, im.image))
        d.vk.DestroyImage(d.device(), im.image, d.alloc);
    release(reg, owner, im.memory, im.allocated);
    im = GpuImage{};
}

Result<void> DeviceMemory::ensureBuffer(Registry& reg, std::uint64_t owner, GpuBuffer& b, VkDeviceSize size,
                                        const char* n, VkBufferUsageFlags usage, Memory memory)
{
    if (b.buffer && b.size >= size)
        return {};
    auto made = createBuffer(reg, owner, size, n, usage, memory);
    if (!made)
        return made.failure();
    destroyBuffer(reg, owner, b);
    b = *made;
    return {};
}

} // namespace bccray
