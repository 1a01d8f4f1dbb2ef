// pipeline_cache.hpp - the pipeline cache on disk (RendererOptions::pipelineCacheDir): read at
// creation, written back at destruction, so that a later run skips the driver's compilation.
#pragma once

#include <string>

#include <vulkan/vulkan.h>

#include <bccray/error.hpp>

namespace bccray {

struct Device;

// The cache, seeded from DIR/pipelines-VENDOR-DEVICE.bin where that file matches this device
// (empty dir: an empty cache). `path` receives the file's name ("" without a directory).
Result<VkPipelineCache> openPipelineCache(const Device& d, const std::string& dir, std::string& path);
// Writes the cache's data to `path` (nothing for an empty path). A cache is an optimisation:
// failing to write it is not an error.
void savePipelineCache(const Device& d, VkPipelineCache cache, const std::string& path);

} // namespace bccray
