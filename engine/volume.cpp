#include "volume.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <thread>

namespace bccray {

std::string_view voxelTypeName(VoxelType t)
{
    switch (t) {
    case VoxelType::UInt8: return "uint8";
    case VoxelType::UInt16: return "uint16";
    case VoxelType::Int16: return "int16";
    case VoxelType::Float32: return "float32";
    }
    return "?";
}

std::optional<VoxelType> voxelTypeFromName(std::string_view name)
{
    for (VoxelType t : kVoxelTypes)
        if (voxelTypeName(t) == name)
            return t;
    return std::nullopt;
}

std::size_t voxelBytes(VoxelType t)
{
    switch (t) {
    case VoxelType::UInt8: return 1;
    case VoxelType::UInt16:
    case VoxelType::Int16: return 2;
    case VoxelType::Float32: return 4;
    }
    return 0;
}

VoxelType Volume::type() const
{
    switch (samples.index()) {
    case 1: return VoxelType::UInt8;
    case 2: return VoxelType::UInt16;
    case 3: return VoxelType::Int16;
    default: return VoxelType::Float32;
    }
}

std::size_t Volume::sampleCount() const
{
    return std::visit([](const auto& v) { return v.size(); }, samples);
}

std::size_t Volume::byteSize() const
{
    return sampleCount() * voxelBytes(type());
}

const void* Volume::bytes() const
{
    return std::visit([](const auto& v) { return static_cast<const void*>(v.data()); }, samples);
}

double Volume::value(std::size_t i) const
{
    return std::visit([i](const auto& v) { return double(v[i]); }, samples);
}

void Volume::allocate(VoxelType t)
{
    const std::size_t n = lattice.sampleCount();
    switch (t) {
    case VoxelType::UInt8: samples = std::vector<std::uint8_t>(n); break;
    case VoxelType::UInt16: samples = std::vector<std::uint16_t>(n); break;
    case VoxelType::Int16: samples = std::vector<std::int16_t>(n); break;
    case VoxelType::Float32: samples = std::vector<float>(n); break;
    }
}

void Volume::updateRange()
{
    std::visit(
        [this](const auto& v) {
            if (v.empty()) {
                minValue = maxValue = 0.0f;
                return;
            }
            auto [lo, hi] = std::minmax_element(v.begin(), v.end());
            minValue = float(*lo);
            maxValue = float(*hi);
        },
        samples);
}

std::size_t Volume::samplesInBox() const
{
    std::size_t n = 0;
    const double eps = 1e-9 * glm::length(boxMax - boxMin);
    for (std::size_t i = 0; i < lattice.sampleCount(); ++i) {
        const glm::dvec3 p = lattice.position(lattice.indexOf(i));
        if (glm::all(glm::greaterThanEqual(p, boxMin - eps)) && glm::all(glm::lessThanEqual(p, boxMax + eps)))
            ++n;
    }
    return n;
}

double Volume::boundingRadius() const
{
    return 0.5 * glm::length(boxMax - boxMin);
}

glm::dvec3 Volume::boxCenter() const
{
    return 0.5 * (boxMin + boxMax);
}

Result<std::size_t> treatNonFinite(Volume& vol, NonFinite policy)
{
    auto* f = std::get_if<std::vector<float>>(&vol.samples);
    if (!f)
        return std::size_t(0);
    std::size_t replaced = 0;
    for (std::size_t i = 0; i < f->size(); ++i) {
        const float v = (*f)[i];
        if (std::isfinite(v))
            continue;
        if (policy == NonFinite::Reject) {
            const glm::ivec3 idx = i < vol.lattice.sampleCount() ? vol.lattice.indexOf(i) : glm::ivec3(-1);
            return fail("sample " + std::to_string(i) + " (index " + std::to_string(idx.x) + "," + std::to_string(idx.y) +
                        "," + std::to_string(idx.z) + ") is " + (std::isnan(v) ? "NaN" : (v > 0 ? "+Inf" : "-Inf")) +
                        " (--non-finite zero replaces such samples by 0)");
        }
        (*f)[i] = 0.0f;
        ++replaced;
    }
    if (replaced)
        vol.updateRange();
    return replaced;
}

double marschnerLobb(glm::dvec3 p)
{
    constexpr double alpha = 0.25, fM = 6.0, pi = std::numbers::pi;
    const double r = std::sqrt(p.x * p.x + p.y * p.y);
    const double rho = std::cos(2.0 * pi * fM * std::cos(pi * r / 2.0));
    return (1.0 - std::sin(pi * p.z / 2.0) + alpha * (1.0 + rho)) / (2.0 * (1.0 + alpha));
}

namespace {

// Shared code indexes samples with 32-bit ints; memory is bounded too.
Result<void> checkSize(const Lattice& lat)
{
    const std::size_t n = lat.sampleCount();
    if (n > kMaxSamples)
        return fail("a lattice of " + std::to_string(lat.dims.x) + "x" + std::to_string(lat.dims.y) + "x" +
                    std::to_string(lat.dims.z) + " samples exceeds the limit of " + std::to_string(kMaxSamples) +
                    " samples");
    return {};
}

} // namespace

Result<Lattice> syntheticLattice(Grid grid, int N, double bccScale)
{
    if (N < 2 || N > 2048)
        return fail("resolution " + std::to_string(N) + " is out of range (2..2048)");
    if (!(bccScale > 0.0))
        return fail("BCC scale must be positive");
    const double T = 2.0 / N;
    const double pad = kSyntheticPadCC * T;
    Lattice lat;
    lat.grid = grid;
    if (grid == Grid::CC) {
        const int p = int(kSyntheticPadCC);
        lat.spacing = glm::dvec3(T);
        lat.origin = glm::dvec3(-1.0 - p * T);
        lat.dims = glm::ivec3(N + 1 + 2 * p);
        if (auto e = checkSize(lat); !e)
            return fail(e.error());
        return lat;
    }
    const double a = std::sqrt(2.0) * T * bccScale;
    // Whole cubes of padding keep -1 on the primary lattice; cubes to cover [-1, 1] plus padding.
    const int p = int(std::ceil(pad / a - 1e-9));
    const int cubes = int(std::ceil(2.0 / a - 1e-9)) + 2 * p;
    lat.spacing = glm::dvec3(a);
    lat.origin = glm::dvec3(-1.0 - p * a);
    lat.dims = glm::ivec3(cubes + 1, cubes + 1, 2 * cubes + 1);
    if (auto e = checkSize(lat); !e)
        return fail(e.error());
    return lat;
}

Result<Volume> synthMarschnerLobb(Grid grid, int N, double bccScale)
{
    auto lat = syntheticLattice(grid, N, bccScale);
    if (!lat)
        return fail(lat.error());
    Volume vol;
    vol.lattice = *lat;
    vol.boxMin = glm::dvec3(-1.0);
    vol.boxMax = glm::dvec3(1.0);
    auto& data = vol.samples.emplace<std::vector<float>>(vol.lattice.sampleCount());
    const int nz = vol.lattice.dims.z;
    const unsigned nt = std::max(1u, std::min(std::thread::hardware_concurrency(), 8u));
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < nt; ++t) {
        pool.emplace_back([&, t] {
            for (int k = int(t); k < nz; k += int(nt))
                for (int j = 0; j < vol.lattice.dims.y; ++j)
                    for (int i = 0; i < vol.lattice.dims.x; ++i) {
                        const glm::ivec3 idx(i, j, k);
                        data[vol.lattice.linearIndex(idx)] =
                            float(marschnerLobb(vol.lattice.position(idx)));
                    }
        });
    }
    for (auto& th : pool)
        th.join();
    vol.updateRange();
    return vol;
}

} // namespace bccray
