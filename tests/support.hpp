// support.hpp - shared test helpers: the validated Vulkan session, image comparison with a
// difference image, and per-test scratch paths in the build tree.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "cpu_raycaster.hpp"
#include "scratch.hpp"
#include "vulkan_backend.hpp"

namespace bccray::test {

// The process-wide Vulkan session, created once with the validation layer on, synchronisation
// validation included. nullptr (after a
// visible "SKIPPED" message) when no device exists; with BCCRAY_REQUIRE_VULKAN=1 in the
// environment (as in CI) a missing device fails the calling test instead.
VulkanSession* vulkan();

// Fails the current test with the validation layer's messages, if any arrived since the last call.
void checkValidationClean();

// Returns the messages that arrived since the last check and marks them seen (for a test that
// provokes one on purpose).
std::vector<std::string> takeValidationMessages();

struct ImageDiff
{
    int max8 = 0;            // largest 8-bit channel difference
    float maxFloat = 0.0f;   // largest float channel difference (rgb and opacity)
    std::size_t pixels8 = 0; // pixels whose 8-bit colour differs
    int firstX = -1, firstY = -1;
    bool samplesEqual = true;
};

ImageDiff compareImages(const RenderOutput& a, const RenderOutput& b);

// A ramp over the volume's range, translucent and opaque enough to show structure.
TransferFunction rampFor(const Volume& v);

// d/dp of marschnerLobb (<bccray/volume.hpp>), analytic.
glm::dvec3 mlGradient(glm::dvec3 p);

// Mean and 95th percentile of angles (degrees), e.g. between normals and ML's analytic ones.
struct AngleStats
{
    double mean = 0.0, p95 = 0.0;
};
AngleStats angleStats(std::vector<double> deg);

// A seeded linear congruential generator: the same points on every machine and run.
struct Lcg
{
    std::uint32_t state = 0;
    double uniform01(); // in [0, 1), 24 bits
};

// Writes a | b | 16*|a-b| side by side to the test output directory; returns the path.
std::string writeDiffImage(const std::string& name, const RenderOutput& a, const RenderOutput& b);

// VkAllocationCallbacks that count what is live through them (allocations and bytes) and what
// was ever allocated; reallocation keeps the counts right. callbacks() points at this object.
struct CountingAllocator
{
    std::atomic<long> live{0};
    std::atomic<long> total{0};
    std::atomic<long> bytes{0};
    VkAllocationCallbacks callbacks();
};

// Volumes, frames and probes the renderer holds (created, not yet destroyed).
inline int liveObjects(const Renderer& r)
{
    const RendererStats s = r.stats();
    return s.volumes + s.frames + s.probes;
}

} // namespace bccray::test
