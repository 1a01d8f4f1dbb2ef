// vulkan_backend.hpp - one whole render on the Vulkan backend through the submit layer: upload,
// warm-up dispatch (the driver compiles the pipeline there), timed render, readback.
#pragma once

#include <vector>

#include "context.hpp"
#include "cpu_raycaster.hpp"
#include "renderer.hpp"
#include "submit.hpp"

namespace bccray {

struct VulkanSession
{
    std::unique_ptr<Context> context;
    std::unique_ptr<Renderer> renderer;
    std::unique_ptr<Submitter> submitter;
    std::uint64_t maxBrickSamples = 0; // Renderer::createVolume's (tests force small bricks)
    bool packedNeighbours = false;     // VolumeUpload::packedNeighbours for the volumes it renders
    bool packedAuto = false;           // ... for volumes whose packed copies take at most 1 GiB,
                                       // rendered by a scheme that reads them
    bool hardwareFiltering = false;    // VolumeUpload::hardwareFiltering where the scheme has the path

    // Whether `vol` is uploaded with packed neighbours for a render with scheme s.
    bool packs(const Volume& vol, Scheme s) const
    {
        return packedNeighbours || (packedAuto && schemeReadsPackedNeighbours(s) &&
                                    packedNeighbourBytes(vol) <= (std::uint64_t(1) << 30));
    }

    static Result<VulkanSession> open(const ContextOptions& opts, const RendererOptions& rendererOptions = {});
    ~VulkanSession();
    VulkanSession() = default;
    VulkanSession(VulkanSession&&) = default;
};

struct VulkanRender
{
    RenderOutput output;
    double pipelineMs = 0.0; // creating the scheme's pipeline (0 when it existed)
    double uploadMs = 0.0; // volume, parameters and transfer function into device buffers
    // The timed dispatches (GPU timestamps where available, else wall clock): one per repeat,
    // after the warm-up.
    std::vector<double> renderMs;
    std::vector<double> wallMs; // the same renders, submit to fence, on the host clock
    bool timestamped = false;
    bool packed = false; // the volume was uploaded with packed neighbours
    bool filtered = false; // the frame rendered through the hardware-filtering images
};

// Evaluates `scheme` at world positions on the device, in batches of at most maxProbeBatch().
Result<std::vector<float>> probeVulkan(VulkanSession& s, const Volume& vol, const ProbeFrame& at,
                                       Scheme scheme, const std::vector<glm::vec3>& worldPoints);

// Renders `frame` with its scheme (Frame::scheme).
Result<VulkanRender> renderVulkan(VulkanSession& s, const Volume& vol, const Frame& frame, int repeats = 1);

} // namespace bccray
