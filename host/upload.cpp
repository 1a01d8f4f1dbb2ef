// Volumes: bricks in device memory, written directly or through staging copies that are recorded
// into the application's command buffer or submitted by the helper.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include <bccray/gradients.hpp>

#include "renderer_impl.hpp"
#include "submit_wait.hpp"
#include "vk_util.hpp"

namespace bccray {

Result<void> Renderer::Impl::submitAndWait(VkQueue queue, const std::function<void(VkCommandBuffer)>& fill)
{
    const VulkanFunctions& vk = dev.vk;
    VkCommandPool pool = VK_NULL_HANDLE;
    VkFence fence = VK_NULL_HANDLE;
    auto finish = [&](Result<void> status) {
        if (fence)
            vk.DestroyFence(dev.device(), fence, dev.alloc);
        if (pool)
            vk.DestroyCommandPool(dev.device(), pool, dev.alloc); // frees the command buffer
        return status;
    };
    VkCommandPoolCreateInfo cpi{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    cpi.flags = VK_COMMAND_POOL_CREATE_TRANSIENT_BIT;
    cpi.queueFamilyIndex = dev.h.queueFamily;
    if (VkResult e = vk.CreateCommandPool(dev.device(), &cpi, dev.alloc, &pool); e != VK_SUCCESS) {
        pool = VK_NULL_HANDLE;
        return finish(vk::error("vkCreateCommandPool", e));
    }
    dev.name(VK_OBJECT_TYPE_COMMAND_POOL, pool, "bccray.upload.pool");
    VkCommandBufferAllocateInfo cai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    cai.commandPool = pool;
    cai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    cai.commandBufferCount = 1;
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    if (VkResult e = vk.AllocateCommandBuffers(dev.device(), &cai, &cmd); e != VK_SUCCESS)
        return finish(vk::error("vkAllocateCommandBuffers", e));
    VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    if (VkResult e = vk.CreateFence(dev.device(), &fci, dev.alloc, &fence); e != VK_SUCCESS) {
        fence = VK_NULL_HANDLE;
        return finish(vk::error("vkCreateFence", e));
    }
    return finish(bccray::submitAndWait(vk, dev.device(), queue, cmd, fence, [&](VkCommandBuffer c) -> Result<void> {
        fill(c);
        return {};
    }));
}

std::uint64_t packedNeighbourBytes(const Volume& vol)
{
    const std::uint64_t width = vol.sampleCount() ? vol.byteSize() / vol.sampleCount() : 0;
    const glm::u64vec3 n(vol.lattice.dims);
    if (vol.lattice.grid == Grid::CC)
        return 4 * width * n.x * n.y * n.z;
    return 3 * 4 * width * n.x * n.y * (n.z + 1); // a copy per stack axis, each with a plane below
}

namespace {

// One copy of packNeighbourQuads, words of W bytes, planes z0..nz-1: per texel the words at the
// sample and one step b, one step c and both steps from it, each coordinate clamped to the samples.
// (Fixed-size copies: the compiler makes each a load and a store.)
template <std::size_t W>
unsigned char* packCopy(const unsigned char* src, unsigned char* out, glm::ivec3 n, int z0, glm::ivec3 b, glm::ivec3 c)
{
    auto row = [&](int y, int z) {
        return src + W * ((std::size_t(std::clamp(z, 0, n.z - 1)) * std::size_t(n.y) +
                           std::size_t(std::clamp(y, 0, n.y - 1))) * std::size_t(n.x));
    };
    for (int z = z0; z < n.z; ++z)
        for (int y = 0; y < n.y; ++y) {
            const unsigned char* r00 = row(y, z);
            const unsigned char* r10 = row(y + b.y, z + b.z);
            const unsigned char* r01 = row(y + c.y, z + c.z);
            const unsigned char* r11 = row(y + b.y + c.y, z + b.z + c.z);
            for (int x = 0; x < n.x; ++x) {
                std::memcpy(out, r00 + W * std::size_t(x), W);
                std::memcpy(out + W, r10 + W * std::size_t(std::min(x + b.x, n.x - 1)), W);
                std::memcpy(out + 2 * W, r01 + W * std::size_t(std::min(x + c.x, n.x - 1)), W);
                std::memcpy(out + 3 * W, r11 + W * std::size_t(std::min(x + b.x + c.x, n.x - 1)), W);
                out += 4 * W;
            }
        }
    return out;
}

template <std::size_t W>
void packCopies(const Volume& vol, unsigned char* out)
{
    // (b, c) per copy: CC's one, BCC's per stack axis 0, 1, 2.
    static const glm::ivec3 cc[1][2] = {{{1, 0, 0}, {0, 1, 0}}};
    static const glm::ivec3 bcc[3][2] = {{{0, 1, 0}, {0, 0, 2}}, {{0, 0, 2}, {1, 0, 0}}, {{1, 0, 0}, {0, 1, 0}}};
    const bool isCC = vol.lattice.grid == Grid::CC;
    const auto* src = static_cast<const unsigned char*>(vol.bytes());
    unsigned char* o = out;
    for (int i = 0; i < (isCC ? 1 : 3); ++i) {
        const glm::ivec3* st = isCC ? cc[i] : bcc[i];
        o = packCopy<W>(src, o, vol.lattice.dims, isCC ? 0 : -1, st[0], st[1]);
    }
}

// The packed neighbours (shaders/raycast.comp: fetchQuad): per stored sample (x, y, z), its word
// and those of the samples one step b, one step c and both steps from it, each coordinate clamped
// to the stored samples: four words of the sample's width. A CC volume has one copy, b = (1, 0, 0)
// and c = (0, 1, 0) (the 2x2 quad of plane z). A BCC volume has one per stack axis a, in the order
// 0, 1, 2, where b and c are the next points of the sample's coset along the two axes after a
// (shaders/shared/lattice.h: fetchQuadBCC): storage steps of one along x or y and of two planes
// along z. Each BCC copy begins with a plane z = -1, clamped like the others: the quads of the
// points just below the lattice, which read planes 0 and 1 where a step of two planes would read
// planes 0 and 2.
// Writes packedNeighbourBytes(vol) bytes to out.
void packNeighbourQuads(const Volume& vol, unsigned char* out)
{
    switch (vol.byteSize() / vol.sampleCount()) {
    case 1: packCopies<1>(vol, out); break;
    case 2: packCopies<2>(vol, out); break;
    default: packCopies<4>(vol, out); break;
    }
}

// Hardware filtering (shaders/filtered.glsl): the images' format for a voxel type (VK_FORMAT_UNDEFINED:
// none; int16's SNORM would map -32768 onto -32767).
VkFormat filteredFormat(VoxelType t)
{
    switch (t) {
    case VoxelType::UInt8: return VK_FORMAT_R8_UNORM;
    case VoxelType::UInt16: return VK_FORMAT_R16_UNORM;
    case VoxelType::Float32: return VK_FORMAT_R32_SFLOAT;
    default: return VK_FORMAT_UNDEFINED;
    }
}

// The copies into the filtered images, one region per plane (BCC) or one for the whole volume
// (CC), from a buffer holding the samples as stored: image i's regions are regions[i]. The layout
// of the BCC cosets' images: filtered.glsl.
// The staging buffer holds the stored planes one after the other, each starting at a multiple of
// 4 bytes (a queue family without graphics copies only from such offsets).
struct FilteredLayout
{
    std::array<VkExtent3D, BCC_FILTERED_IMAGES> extents{};
    std::array<std::vector<VkBufferImageCopy>, BCC_FILTERED_IMAGES> regions;
    int images = 0;
    VkDeviceSize planeBytes = 0, planeStride = 0, stagingBytes = 0;
};

FilteredLayout filteredLayout(const Lattice& l, std::uint64_t width)
{
    FilteredLayout f;
    const auto nx = std::uint32_t(l.dims.x), ny = std::uint32_t(l.dims.y), nz = std::uint32_t(l.dims.z);
    f.planeBytes = VkDeviceSize(nx) * ny * width;
    f.planeStride = (f.planeBytes + 3) / 4 * 4;
    f.stagingBytes = f.planeStride * nz;
    auto region = [&](std::uint32_t plane, std::uint32_t slice, std::uint32_t depth) {
        VkBufferImageCopy r{};
        r.bufferOffset = VkDeviceSize(plane) * f.planeStride;
        r.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
        r.imageOffset = {0, 0, std::int32_t(slice)};
        r.imageExtent = {nx, ny, depth};
        return r;
    };
    if (l.grid == Grid::CC) {
        // One region of the whole lattice, its planes packed.
        f.planeStride = f.planeBytes;
        f.stagingBytes = f.planeBytes * nz;
        f.images = 1;
        f.extents[0] = {nx, ny, nz};
        f.regions[0].push_back(region(0, 0, nz));
        return f;
    }
    f.images = 2;
    auto& primary = f.regions[0];
    auto& secondary = f.regions[1];
    secondary.push_back(region(0, 0, 1));
    for (std::uint32_t k = 0; k < nz; ++k) {
        if (k % 2 == 0)
            primary.push_back(region(k, k / 2, 1));
        else
            secondary.push_back(region(k, k / 2 + 1, 1));
    }
    if (nz % 2 == 0)
        primary.push_back(region(nz - 1, std::uint32_t(primary.size()), 1));
    else
        secondary.push_back(region(nz - 1, std::uint32_t(secondary.size()), 1));
    f.extents[0] = {nx, ny, std::uint32_t(primary.size())};
    f.extents[1] = {nx, ny, std::uint32_t(secondary.size())};
    return f;
}

// The filtered images: UNDEFINED -> TRANSFER_DST_OPTIMAL, the copies from the staging buffer,
// then -> SHADER_READ_ONLY_OPTIMAL for the compute shaders' reads.
void recordFilteredCopies(const Device& dev, VkCommandBuffer cmd, const VolumeData& v, const FilteredLayout& layout)
{
    VkImageMemoryBarrier bars[BCC_FILTERED_IMAGES]{};
    const auto count = std::uint32_t(layout.images);
    for (std::uint32_t i = 0; i < count; ++i) {
        bars[i] = {VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
        bars[i].srcAccessMask = 0;
        bars[i].dstAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
        bars[i].oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
        bars[i].newLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
        bars[i].srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
        bars[i].dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
        bars[i].image = v.filtered[i].image;
        bars[i].subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    }
    dev.vk.CmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, 0,
                              nullptr, count, bars);
    for (std::uint32_t i = 0; i < count; ++i)
        dev.vk.CmdCopyBufferToImage(cmd, v.filteredStaging.buffer, v.filtered[i].image,
                                    VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, std::uint32_t(layout.regions[i].size()),
                                    layout.regions[i].data());
    for (std::uint32_t i = 0; i < count; ++i) {
        bars[i].srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
        bars[i].dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
        bars[i].oldLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
        bars[i].newLayout = VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
    }
    dev.vk.CmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 0, nullptr,
                              0, nullptr, count, bars);
}

} // namespace

bool schemeHasHardwareFiltering(Scheme s)
{
    return BCC_SCHEME_FILTERED(int(s));
}

double hardwareFilteringErrorBound(Scheme s, int subTexelBits, int maxDimension, VoxelType type, double range,
                                   double magnitude)
{
    if (!schemeHasHardwareFiltering(s) || subTexelBits < 0 || maxDimension < 1 || !(range >= 0.0) ||
        !(magnitude >= 0.0))
        return 0.0;
    // docs/design.md#hardware-filtering: the three fractions of the weights rounded to 2^-b, the
    // three coordinates rounded in float, BCC's 2^-10 of a texel along the plane's axis; then the
    // filter's arithmetic: each of its three levels of linear interpolation may round to the
    // format's step (one sample unit of R8_UNORM and R16_UNORM), and float rounding.
    const double weights = 3.0 * std::ldexp(1.0, -subTexelBits);
    const double coordinates = 3.0 * 4.0 * (double(maxDimension) + 1.0) * std::ldexp(1.0, -24);
    const double plane = schemeGrid(s) == Grid::BCC ? std::ldexp(1.0, -10) : 0.0;
    const double step = type == VoxelType::UInt8 || type == VoxelType::UInt16 ? 1.0 : 0.0;
    return (weights + coordinates + plane) * range + 3.0 * step + std::ldexp(1.0, -11) * magnitude;
}

Result<std::uint64_t> Renderer::Impl::createVolume(const Volume& vol, const VolumeUpload& upload)
{
    const std::uint64_t count = vol.sampleCount();
    if (count == 0 || count != vol.lattice.sampleCount())
        return fail("volume data does not match its lattice");
    if (mem.staged() && !upload.commands && !upload.queue)
        return fail("this device's volume memory is not host-visible: createVolume needs a command buffer "
                    "or a queue to upload through (VolumeUpload)");
    const std::size_t bytes = vol.byteSize();
    const std::uint64_t width = bytes / count;
    const VkFormat format = width == 1 ? VK_FORMAT_R8_UINT : width == 2 ? VK_FORMAT_R16_UINT : VK_FORMAT_R32_UINT;
    VkFormatProperties fp{};
    dev.vk.GetPhysicalDeviceFormatProperties(dev.h.physicalDevice, format, &fp);
    if (!(fp.bufferFeatures & VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT))
        return fail(ErrorCode::unsupported, "the device cannot read " + std::string(voxelTypeName(vol.type())) +
                                                " samples from a uniform texel buffer");
    // Bricks of a power of two of samples (the shader splits an index with a shift), as large as
    // one texel buffer allows.
    std::uint64_t limit = dev.props.limits.maxTexelBufferElements;
    if (upload.maxBrickSamples > 0)
        limit = std::min<std::uint64_t>(limit, upload.maxBrickSamples);
    int shift = 0;
    while (shift < 30 && (std::uint64_t(1) << (shift + 1)) <= limit)
        ++shift;
    if (count <= limit)
        shift = 30; // one brick: the whole volume, whatever its size
    const std::uint64_t per = std::uint64_t(1) << shift;
    const std::uint64_t brickCount = (count + per - 1) / per;
    if (brickCount > BCC_MAX_BRICKS)
        return fail(ErrorCode::unsupported,
                    "volume has " + std::to_string(count) + " samples, more than " + std::to_string(BCC_MAX_BRICKS) +
                        " texel buffers of " + std::to_string(per) + " (this device's maxTexelBufferElements is " +
                        std::to_string(dev.props.limits.maxTexelBufferElements) + ") hold");
    const bool packNeighbours = upload.packedNeighbours;
    const std::uint64_t packedCount = packedNeighbourBytes(vol) / (4 * width); // texels
    const VkFormat packedFormat = width == 1 ? VK_FORMAT_R8G8B8A8_UINT
                                  : width == 2 ? VK_FORMAT_R16G16B16A16_UINT
                                               : VK_FORMAT_R32G32B32A32_UINT;
    // A second texel buffer of `texels` texels in `fmt` (packed neighbours, lattice gradients): one
    // buffer, so they must fit one, in a format the device reads.
    auto secondBuffer = [&](VkFormat fmt, const std::string& what, std::uint64_t texels) -> Result<void> {
        if (texels > dev.props.limits.maxTexelBufferElements)
            return fail(ErrorCode::unsupported, what + " of " + std::to_string(texels) +
                                                    " texels exceed one texel buffer (this device's maxTexelBufferElements is " +
                                                    std::to_string(dev.props.limits.maxTexelBufferElements) + ")");
        VkFormatProperties fp2{};
        dev.vk.GetPhysicalDeviceFormatProperties(dev.h.physicalDevice, fmt, &fp2);
        if (!(fp2.bufferFeatures & VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT))
            return fail(ErrorCode::unsupported, "the device cannot read the " + what + " (" +
                                                    std::string(voxelTypeName(vol.type())) + ") from a texel buffer");
        return {};
    };
    if (packNeighbours)
        if (auto e = secondBuffer(packedFormat, "packed neighbours", packedCount); !e)
            return e.failure();
    if (upload.latticeGradients)
        if (auto e = secondBuffer(VK_FORMAT_R32_UINT, "lattice gradients", count); !e)
            return e.failure();
    const VkFormat imageFormat = upload.hardwareFiltering ? filteredFormat(vol.type()) : VK_FORMAT_UNDEFINED;
    const FilteredLayout images = upload.hardwareFiltering ? filteredLayout(vol.lattice, width) : FilteredLayout{};
    if (upload.hardwareFiltering) {
        if (imageFormat == VK_FORMAT_UNDEFINED)
            return fail(ErrorCode::unsupported, std::string("hardware filtering takes uint8, uint16 or float32 samples, not ") +
                                                    std::string(voxelTypeName(vol.type())));
        if (!upload.commands && !upload.queue)
            return fail("hardware filtering copies the samples into images on the device: createVolume needs a "
                        "command buffer or a queue (VolumeUpload)");
        VkFormatProperties ip{};
        dev.vk.GetPhysicalDeviceFormatProperties(dev.h.physicalDevice, imageFormat, &ip);
        const VkFormatFeatureFlags need = VK_FORMAT_FEATURE_SAMPLED_IMAGE_BIT | VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT |
                                          VK_FORMAT_FEATURE_TRANSFER_DST_BIT;
        if ((ip.optimalTilingFeatures & need) != need)
            return fail(ErrorCode::unsupported, "the device cannot filter " + std::string(voxelTypeName(vol.type())) +
                                                    " samples linearly in a 3D image (hardware filtering)");
        const std::uint32_t most = dev.props.limits.maxImageDimension3D;
        for (int i = 0; i < images.images; ++i) {
            const VkExtent3D e = images.extents[std::size_t(i)];
            if (e.width > most || e.height > most || e.depth > most)
                return fail(ErrorCode::unsupported, "hardware filtering: an image of " + std::to_string(e.width) + "x" +
                                                        std::to_string(e.height) + "x" + std::to_string(e.depth) +
                                                        " texels exceeds this device's maxImageDimension3D (" +
                                                        std::to_string(most) + ")");
        }
    }
    // From here on destroyVolume() releases whatever was made.
    VolumeData& v = volumes[++nextId];
    v.id = nextId;
    v.lattice = vol.lattice;
    v.type = vol.type();
    v.brickShift = shift;
    v.brickCount = int(brickCount);
    auto fails = [&](const Error& why) -> Result<std::uint64_t> {
        destroyVolume(v);
        return why;
    };
    // One texel buffer of `size` bytes that fill writes (into the mapped buffer, or a staging copy
    // where volumes are staged: written once, in place), and its view.
    auto texels = [&](const std::string& label, const std::function<void(unsigned char*)>& fill, VkDeviceSize size,
                      VkFormat fmt, GpuBuffer& buffer, GpuBuffer& staging, VkBufferView& view) -> Result<void> {
        auto buf = mem.createBuffer(reg, v.id, size, label.c_str(),
                                    VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT |
                                        (mem.staged() ? VK_BUFFER_USAGE_TRANSFER_DST_BIT : 0),
                                    Memory::Device);
        if (!buf)
            return buf.failure();
        buffer = *buf;
        void* dst = buf->mapped;
        if (mem.staged()) {
            auto st = mem.createBuffer(reg, v.id, size, (label + ".staging").c_str(), VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                                       Memory::Upload);
            if (!st)
                return st.failure();
            staging = *st;
            dst = st->mapped;
        }
        fill(static_cast<unsigned char*>(dst));
        VkBufferViewCreateInfo vci{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
        vci.buffer = buf->buffer;
        vci.format = fmt;
        vci.offset = 0;
        vci.range = VK_WHOLE_SIZE;
        if (VkResult e = dev.vk.CreateBufferView(dev.device(), &vci, dev.alloc, &view); e != VK_SUCCESS) {
            view = VK_NULL_HANDLE;
            return vk::error("vkCreateBufferView", e);
        }
        reg.own(v.id, VK_OBJECT_TYPE_BUFFER_VIEW, view);
        dev.name(VK_OBJECT_TYPE_BUFFER_VIEW, view, (label + ".view").c_str());
        return {};
    };
    const auto* src = static_cast<const unsigned char*>(vol.bytes());
    for (std::uint64_t b = 0; b < brickCount; ++b) {
        const std::uint64_t first = b * per;
        const std::uint64_t n = std::min(per, count - first);
        auto copy = [&](unsigned char* dst) { std::memcpy(dst, src + first * width, n * width); };
        if (auto e = texels("bccray.volume.brick" + std::to_string(b), copy, n * width, format, v.bricks[b],
                            v.staging[b], v.views[b]);
            !e)
            return fails(e.failure());
    }
    if (packNeighbours) {
        auto pack = [&](unsigned char* dst) { packNeighbourQuads(vol, dst); };
        if (auto e = texels("bccray.volume.packed", pack, packedNeighbourBytes(vol), packedFormat, v.packed,
                            v.packedStaging, v.packedView);
            !e)
            return fails(e.failure());
    }
    if (upload.latticeGradients) {
        const LatticeGradients g = latticeGradients(vol);
        const std::size_t gradientBytes = g.words.size() * sizeof(std::uint32_t);
        auto copy = [&](unsigned char* dst) { std::memcpy(dst, g.words.data(), gradientBytes); };
        if (auto e = texels("bccray.volume.gradients", copy, gradientBytes, VK_FORMAT_R32_UINT, v.gradients,
                            v.gradientStaging, v.gradientView);
            !e)
            return fails(e.failure());
    }
    if (upload.hardwareFiltering) {
        for (int i = 0; i < images.images; ++i) {
            const std::string label = "bccray.volume.filtered" + std::to_string(i);
            auto im = mem.createImage3D(reg, v.id, imageFormat, images.extents[std::size_t(i)], label.c_str());
            if (!im)
                return fails(im.failure());
            v.filtered[std::size_t(i)] = *im;
        }
        auto st = mem.createBuffer(reg, v.id, images.stagingBytes, "bccray.volume.filtered.staging",
                                   VK_BUFFER_USAGE_TRANSFER_SRC_BIT, Memory::Upload);
        if (!st)
            return fails(st.failure());
        v.filteredStaging = *st;
        auto* dst = static_cast<unsigned char*>(st->mapped);
        if (images.planeStride == images.planeBytes)
            std::memcpy(dst, src, bytes);
        else
            for (int k = 0; k < vol.lattice.dims.z; ++k)
                std::memcpy(dst + VkDeviceSize(k) * images.planeStride, src + VkDeviceSize(k) * images.planeBytes,
                            images.planeBytes);
    }
    if (!mem.staged() && !upload.hardwareFiltering)
        return v.id;
    // Staging copies, then barriers: transfer writes -> the shaders' reads.
    auto record = [&](VkCommandBuffer cmd) {
        if (v.hasFilteredImages())
            recordFilteredCopies(dev, cmd, v, images);
        if (!mem.staged())
            return;
        for (int b = 0; b < v.brickCount; ++b) {
            const VkBufferCopy region{0, 0, v.staging[b].size};
            dev.vk.CmdCopyBuffer(cmd, v.staging[b].buffer, v.bricks[b].buffer, 1, &region);
        }
        if (v.packedStaging.buffer) {
            const VkBufferCopy region{0, 0, v.packedStaging.size};
            dev.vk.CmdCopyBuffer(cmd, v.packedStaging.buffer, v.packed.buffer, 1, &region);
        }
        if (v.gradientStaging.buffer) {
            const VkBufferCopy region{0, 0, v.gradientStaging.size};
            dev.vk.CmdCopyBuffer(cmd, v.gradientStaging.buffer, v.gradients.buffer, 1, &region);
        }
        VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
        mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
        mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
        dev.vk.CmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb,
                                  0, nullptr, 0, nullptr);
    };
    if (upload.commands) {
        record(upload.commands);
        return v.id;
    }
    if (auto e = submitAndWait(upload.queue, record); !e)
        return fails(fail(e.failure(), "uploading the volume"));
    finishUpload(v);
    return v.id;
}

void Renderer::Impl::finishUpload(VolumeData& v)
{
    for (auto& b : v.staging)
        mem.destroyBuffer(reg, v.id, b);
    mem.destroyBuffer(reg, v.id, v.gradientStaging);
    mem.destroyBuffer(reg, v.id, v.packedStaging);
    mem.destroyBuffer(reg, v.id, v.filteredStaging);
}

void Renderer::Impl::destroyVolume(VolumeData& v)
{
    for (int b = 0; b < v.brickCount; ++b) {
        if (reg.disown(v.id, VK_OBJECT_TYPE_BUFFER_VIEW, v.views[b]))
            dev.vk.DestroyBufferView(dev.device(), v.views[b], dev.alloc);
        mem.destroyBuffer(reg, v.id, v.bricks[b]);
        mem.destroyBuffer(reg, v.id, v.staging[b]);
    }
    if (reg.disown(v.id, VK_OBJECT_TYPE_BUFFER_VIEW, v.gradientView))
        dev.vk.DestroyBufferView(dev.device(), v.gradientView, dev.alloc);
    mem.destroyBuffer(reg, v.id, v.gradients);
    mem.destroyBuffer(reg, v.id, v.gradientStaging);
    if (reg.disown(v.id, VK_OBJECT_TYPE_BUFFER_VIEW, v.packedView))
        dev.vk.DestroyBufferView(dev.device(), v.packedView, dev.alloc);
    mem.destroyBuffer(reg, v.id, v.packed);
    mem.destroyBuffer(reg, v.id, v.packedStaging);
    for (auto& im : v.filtered)
        mem.destroyImage(reg, v.id, im);
    mem.destroyBuffer(reg, v.id, v.filteredStaging);
    volumes.erase(v.id); // v is gone
}

VkDeviceSize Renderer::Impl::bytesOf(const VolumeData& v) const
{
    VkDeviceSize n = 0;
    for (int b = 0; b < v.brickCount; ++b)
        n += v.bricks[b].allocated + v.staging[b].allocated;
    n += v.gradients.allocated + v.gradientStaging.allocated + v.packed.allocated + v.packedStaging.allocated;
    for (const auto& im : v.filtered)
        n += im.allocated;
    n += v.filteredStaging.allocated;
    return n;
}

} // namespace bccray
