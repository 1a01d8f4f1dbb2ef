#include "frame_access.hpp"
#include "cpu_raycaster.hpp"

#include <bccray/gradients.hpp>
#include "shared/voxel.h"

#include <algorithm>
#include <thread>

namespace bccray::sh {

// The shared headers are included into this class body: `P` and the functions of
// shared/raymarch_interface.h (declared there, defined after the class) are what the GLSL side gets
// from its buffer bindings and specialisation constants (inline, as if defined in the class: the
// shared code calls them per sample).
class CpuKernel
{
public:
    RenderParams P{};
    const void* voxels = nullptr;
    int voxelType = BCC_VOXEL_FLOAT32;
    const vec4* tfTable = nullptr;
    const float* cellTable = nullptr; // the frame's macrocell table (skipping)
    int scheme = 0;
    double (*analytic)(glm::dvec3) = nullptr; // ground truth instead of the scheme (free-step only)
    int channel = -1; // pre-classification and lattice gradients: see selectChannel()
    int channelLevel = 0;
    const std::uint32_t* gradients = nullptr; // the lattice gradients (<bccray/gradients.hpp>), a word per sample

    float rawVoxel(int index) const
    {
        switch (voxelType) {
        case BCC_VOXEL_UINT8: return float(static_cast<const std::uint8_t*>(voxels)[index]);
        case BCC_VOXEL_UINT16: return float(static_cast<const std::uint16_t*>(voxels)[index]);
        case BCC_VOXEL_INT16: return float(static_cast<const std::int16_t*>(voxels)[index]);
        default: return static_cast<const float*>(voxels)[index];
        }
    }
    // Counting transparent classifications (countTransparentSamples): classify() reads the two
    // table entries it interpolates one after the other.
    TransparencyCount* counts = nullptr;
    bool secondEntry = false;
    float firstOpacity = 0.0f;

    float reconstruct(vec3 q) { return reconstructScheme(scheme, q); }
    float sampleVolume(vec3 p) { return reconstruct(worldToLattice(p)); }

#include "shared/raymarch_interface.h"
#include "shared/raymarch.h"
};

inline vec4 CpuKernel::fetchTF(int entry)
{
    const vec4 v = tfTable[entry];
    if (counts) {
        if (secondEntry) {
            ++counts->classified;
            counts->transparent += !(firstOpacity > 0.0f) && !(v.w > 0.0f) ? 1 : 0;
        }
        firstOpacity = v.w;
        secondEntry = !secondEntry;
    }
    return v;
}

inline float CpuKernel::cellInfo(int index)
{
    return cellTable[index];
}

inline void CpuKernel::selectChannel(int c, int level)
{
    channel = c;
    channelLevel = level;
}

inline float CpuKernel::fetchVoxel(int index)
{
    if (channel >= BCC_CHANNEL_GRADIENT)
        return decodeGradient(gradients[std::size_t(index)], channel - BCC_CHANNEL_GRADIENT);
    const float v = rawVoxel(index);
    return channel >= 0 ? classifiedChannel(v, channel, channelLevel) : v;
}

inline vec4 CpuKernel::fetchQuad(int index, int db, int dc)
{
    return vec4(fetchVoxel(index), fetchVoxel(index + db), fetchVoxel(index + dc), fetchVoxel(index + db + dc));
}

inline int CpuKernel::activeScheme() { return scheme; }
inline bool CpuKernel::adaptiveEnabled() { return P.sampling.x > 0.0f; }
inline int CpuKernel::stackAxis() { return P.shear.x; }
inline bool CpuKernel::storedBlock() { return true; } // the general indexing: for a whole lattice the same
inline int CpuKernel::renderMode() { return P.features.x; }
inline bool CpuKernel::shadingEnabled() { return P.features.y != 0; }
inline bool CpuKernel::preclassEnabled() { return P.features.z != 0; }
inline bool CpuKernel::jitterEnabled() { return P.jitter.x != 0; }
inline bool CpuKernel::skippingEnabled() { return P.macro.w > 0; }
inline bool CpuKernel::latticeGradientsEnabled() { return P.features.y == BCC_SHADING_LATTICE; }

// The ground truth (analytic) shades with central differences of the function itself, six calls.
inline bool CpuKernel::schemeGradientEnabled()
{
    return !analytic && schemeHasGradient(scheme);
}

inline bool CpuKernel::schemeDifferencesEnabled()
{
    return !analytic && schemeHasDifferences(scheme);
}

inline float CpuKernel::sampleWorld(vec3 p)
{
    return analytic ? float(analytic(glm::dvec3(p))) : sampleVolume(p);
}

// Gradients of the ground truth use the same central differences, of the function itself.
inline float CpuKernel::reconstructAt(vec3 q)
{
    if (!analytic)
        return reconstruct(q);
    const glm::dvec3 p = glm::dvec3(P.latticeOrigin) + glm::dvec3(q) / glm::dvec3(P.latticeScale);
    return float(analytic(p));
}

} // namespace bccray::sh

namespace bccray {

namespace {

sh::CpuKernel makeKernel(const Volume& vol, const Frame& frame, Scheme scheme,
                         const LatticeGradients* gradients = nullptr)
{
    sh::CpuKernel k;
    k.gradients = gradients ? gradients->words.data() : nullptr;
    k.P = detail::paramsOf(frame);
    k.voxels = vol.bytes();
    k.voxelType = voxelCode(vol.type());
    k.tfTable = frame.tf.entries.data();
    k.cellTable = frame.cells.data();
    k.scheme = int(scheme);
    return k;
}

RenderOutput renderCpuImpl(const Volume& vol, const Frame& frame, Scheme scheme, int threads,
                           double (*analytic)(glm::dvec3));

} // namespace

std::uint64_t RenderOutput::totalSamples() const
{
    std::uint64_t n = 0;
    for (auto s : samples)
        n += s;
    return n;
}

std::uint64_t RenderOutput::totalLeapt() const
{
    std::uint64_t n = 0;
    for (auto s : leapt)
        n += s;
    return n;
}

RenderOutput renderCpu(const Volume& vol, const Frame& frame, int threads)
{
    return renderCpuImpl(vol, frame, frame.scheme(), threads, nullptr);
}

RenderOutput renderAnalytic(const Volume& vol, const Frame& frame, double (*f)(glm::dvec3), int threads)
{
    return renderCpuImpl(vol, frame, Scheme::CCTrilinear, threads, f);
}

namespace {

RenderOutput renderCpuImpl(const Volume& vol, const Frame& frame, Scheme scheme, int threads,
                           double (*analytic)(glm::dvec3))
{
    RenderOutput out;
    out.width = frame.width();
    out.height = frame.height();
    out.pixels.resize(std::size_t(out.width) * std::size_t(out.height));
    out.samples.resize(out.pixels.size());
    out.leapt.resize(out.pixels.size());
    // A thread per core, each with at least kRaysPerThread rays: a small image (the tests render
    // thousands of them, some of one pixel) is cast on the calling thread, without starting any.
    // Each ray's result depends on that ray alone, so the image does not depend on the thread count.
    constexpr std::size_t kRaysPerThread = 1024;
    const int cores = threads > 0 ? threads : int(std::max(1u, std::thread::hardware_concurrency()));
    const int nt = int(std::min<std::size_t>(std::size_t(cores),
                                             std::max<std::size_t>(1, out.pixels.size() / kRaysPerThread)));
    // Shading from the lattice gradients: built here, once per render (the Vulkan backend keeps
    // them with the volume); the ground truth shades with differences of the function itself.
    const bool lattice = !analytic && frame.latticeGradients();
    const LatticeGradients gradients = lattice ? latticeGradients(vol, threads) : LatticeGradients{};
    // Interleaved rows balance the load: the volume's projection is rarely uniform.
    auto castRows = [&](int t) {
        sh::CpuKernel k = makeKernel(vol, frame, scheme, lattice ? &gradients : nullptr);
        k.analytic = analytic;
        if (analytic) {
            if (k.P.features.y == BCC_SHADING_LATTICE)
                k.P.features.y = BCC_SHADING_RECONSTRUCTION;
            k.P.features.z = 0; // the function has no lattice samples to pre-classify
            k.P.macro.w = 0;    // nor macrocells: the volume's emptiness says nothing about it
        }
        for (int y = t; y < out.height; y += nt)
            for (int x = 0; x < out.width; ++x) {
                const sh::CpuKernel::RayResult r = k.castRay(x, y);
                const std::size_t i = std::size_t(y) * std::size_t(out.width) + std::size_t(x);
                out.pixels[i] = r.color;
                out.samples[i] = r.samples;
                out.leapt[i] = r.leapt;
            }
    };
    if (nt == 1) {
        castRows(0);
        return out;
    }
    std::vector<std::thread> pool;
    for (int t = 0; t < nt; ++t)
        pool.emplace_back(castRows, t);
    for (auto& th : pool)
        th.join();
    return out;
}

} // namespace

glm::vec4 classifyCpu(const Frame& frame, float value)
{
    glm::vec4 c;
    classifyCpu(frame, std::span<const float>(&value, 1), std::span<glm::vec4>(&c, 1));
    return c;
}

void classifyCpu(const Frame& frame, std::span<const float> values, std::span<glm::vec4> out)
{
    sh::CpuKernel k; // one copy of the parameter block for the whole batch
    k.P = detail::paramsOf(frame);
    k.tfTable = frame.tf.entries.data();
    for (std::size_t i = 0; i < values.size() && i < out.size(); ++i)
        out[i] = k.classify(values[i], 0);
}

std::vector<float> probeCpu(const Volume& vol, const ProbeFrame& at, Scheme scheme,
                            const std::vector<glm::vec3>& worldPoints, int threads)
{
    std::vector<float> values(worldPoints.size());
    const std::size_t n = worldPoints.size();
    const std::size_t nt = std::min<std::size_t>(
        std::max<std::size_t>(1, n / 4096), threads > 0 ? std::size_t(threads) : std::max(1u, std::thread::hardware_concurrency()));
    auto probeChunk = [&](std::size_t t) {
        sh::CpuKernel k;
        k.P = detail::paramsOf(at);
        k.voxels = vol.bytes();
        k.voxelType = voxelCode(vol.type());
        k.scheme = int(scheme);
        for (std::size_t i = t * n / nt; i < (t + 1) * n / nt; ++i)
            values[i] = k.sampleVolume(worldPoints[i]);
    };
    if (nt == 1) {
        probeChunk(0); // on the calling thread
        return values;
    }
    std::vector<std::thread> pool;
    for (std::size_t t = 0; t < nt; ++t)
        pool.emplace_back(probeChunk, t);
    for (auto& th : pool)
        th.join();
    return values;
}

std::vector<float> probeCpu(const Volume& vol, const Frame& frame, const std::vector<glm::vec3>& worldPoints)
{
    ProbeFrame at;
    detail::paramsOf(at) = detail::paramsOf(frame);
    return probeCpu(vol, at, frame.scheme(), worldPoints);
}

TransparencyCount countTransparentSamples(const Volume& vol, const Frame& frame)
{
    TransparencyCount total;
    if (frame.mode() != RenderMode::DVR || detail::paramsOf(frame).features.z != 0)
        return total;
    sh::CpuKernel k = makeKernel(vol, frame, frame.scheme());
    k.P.macro.w = 0; // every sample, as without skipping
    k.P.features.y = BCC_SHADING_NONE; // shading classifies nothing
    k.counts = &total;
    for (int y = 0; y < frame.height(); ++y)
        for (int x = 0; x < frame.width(); ++x)
            k.castRay(x, y);
    return total;
}

float reconstructAtLattice(const Volume& vol, Scheme scheme, glm::vec3 q, ShearFrame shear)
{
    sh::CpuKernel k;
    k.P.lattice = glm::ivec4(vol.lattice.dims, vol.lattice.grid == Grid::CC ? BCC_GRID_CC : BCC_GRID_BCC);
    k.P.storage = glm::ivec4(vol.lattice.dims, 0);
    k.P.shear = glm::ivec4(shear.axis, shear.signB, shear.signC, 0);
    k.voxels = vol.bytes();
    k.voxelType = voxelCode(vol.type());
    k.scheme = int(scheme);
    return k.reconstruct(q);
}

glm::vec3 gradientCpu(const Volume& vol, Scheme scheme, glm::vec3 worldPoint, ShearFrame shear,
                      const LatticeGradients* lattice)
{
    sh::CpuKernel k;
    const ProbeFrame at = probeFrame(vol, shear);
    k.P = detail::paramsOf(at);
    k.voxels = vol.bytes();
    k.voxelType = voxelCode(vol.type());
    k.scheme = int(scheme);
    if (lattice) {
        k.P.features.y = BCC_SHADING_LATTICE;
        k.gradients = lattice->words.data();
        return k.gradientAt(k.worldToLattice(worldPoint)) * float(lattice->scale);
    }
    return k.gradientAt(k.worldToLattice(worldPoint));
}

} // namespace bccray
