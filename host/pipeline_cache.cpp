#include "pipeline_cache.hpp"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include <unistd.h>

#include "device.hpp"
#include "vk_util.hpp"

namespace bccray {

Result<VkPipelineCache> openPipelineCache(const Device& d, const std::string& dir, std::string& path)
{
    // The driver checks the header (vendor, device, cache UUID) and ignores data from another
    // driver or version, so a stale file costs nothing but a rebuild.
    std::vector<char> data;
    path.clear();
    if (!dir.empty()) {
        char file[64];
        std::snprintf(file, sizeof(file), "/pipelines-%04x-%04x.bin", d.props.vendorID, d.props.deviceID);
        path = dir + file;
        if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
            char buf[1 << 16];
            for (std::size_t n; (n = std::fread(buf, 1, sizeof(buf), f)) > 0;)
                data.insert(data.end(), buf, buf + n);
            std::fclose(f);
        }
    }
    VkPipelineCacheCreateInfo pci{VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO};
    // A header that does not match this device is dropped here rather than handed to the driver.
    if (data.size() >= 16 + VK_UUID_SIZE) {
        std::uint32_t head[4];
        std::memcpy(head, data.data(), sizeof(head));
        if (head[1] == VK_PIPELINE_CACHE_HEADER_VERSION_ONE && head[2] == d.props.vendorID &&
            head[3] == d.props.deviceID &&
            std::memcmp(data.data() + 16, d.props.pipelineCacheUUID, VK_UUID_SIZE) == 0) {
            pci.initialDataSize = data.size();
            pci.pInitialData = data.data();
        }
    }
    VkPipelineCache cache = VK_NULL_HANDLE;
    if (VkResult e = d.vk.CreatePipelineCache(d.device(), &pci, d.alloc, &cache); e != VK_SUCCESS)
        return vk::error("vkCreatePipelineCache", e);
    d.name(VK_OBJECT_TYPE_PIPELINE_CACHE, cache, "bccray.pipelineCache");
    return cache;
}

void savePipelineCache(const Device& d, VkPipelineCache cache, const std::string& path)
{
    if (path.empty() || !cache)
        return;
    std::size_t size = 0;
    if (d.vk.GetPipelineCacheData(d.device(), cache, &size, nullptr) != VK_SUCCESS || size == 0)
        return;
    std::vector<char> data(size);
    if (d.vk.GetPipelineCacheData(d.device(), cache, &size, data.data()) != VK_SUCCESS)
        return;
    // Written under a temporary name and renamed, so that a concurrent run never reads half a file.
    const std::string tmp = path + ".tmp" + std::to_string(::getpid()) + "-" +
                            std::to_string(reinterpret_cast<std::uintptr_t>(cache));
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f)
        return;
    const bool ok = std::fwrite(data.data(), 1, size, f) == size;
    if (std::fclose(f) != 0 || !ok || std::rename(tmp.c_str(), path.c_str()) != 0)
        std::remove(tmp.c_str());
}

} // namespace bccray
