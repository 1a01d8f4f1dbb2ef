// volume.hpp - a scalar volume on one lattice: samples of one voxel type in one flat array in the
// lattice's linear order, plus the world box that is rendered.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>
#include <variant>
#include <vector>

#include <bccray/lattice.hpp>
#include <bccray/error.hpp>

namespace bccray {

// Voxel types a volume keeps in memory and on the device; values are the stored numbers
// themselves (no normalisation), converted to float exactly at fetch.
enum class VoxelType
{
    UInt8,
    UInt16,
    Int16,
    Float32,
};

std::string_view voxelTypeName(VoxelType t); // "uint8", "uint16", "int16", "float32"
std::optional<VoxelType> voxelTypeFromName(std::string_view name);
std::size_t voxelBytes(VoxelType t);
inline constexpr VoxelType kVoxelTypes[] = {VoxelType::UInt8, VoxelType::UInt16, VoxelType::Int16,
                                            VoxelType::Float32};

// The samples of a volume in their own type; the alternative's index is not the VoxelType (float
// comes first so that a default Volume holds floats).
using VoxelArray =
    std::variant<std::vector<float>, std::vector<std::uint8_t>, std::vector<std::uint16_t>, std::vector<std::int16_t>>;

struct Volume
{
    Lattice lattice;
    VoxelArray samples;        // lattice.sampleCount() samples, index lattice.linearIndex()
    glm::dvec3 boxMin{0.0};    // rendered region (world); for synthetic volumes the function's domain
    glm::dvec3 boxMax{0.0};
    float minValue = 0.0f;     // range of data, set by updateRange()
    float maxValue = 0.0f;

    VoxelType type() const;
    std::size_t sampleCount() const;
    std::size_t byteSize() const;       // of the stored samples
    const void* bytes() const;          // the stored samples, byteSize() bytes
    double value(std::size_t i) const;  // sample i, converted
    // The float32 samples; throws std::bad_variant_access for another voxel type.
    std::vector<float>& floats() { return std::get<std::vector<float>>(samples); }
    const std::vector<float>& floats() const { return std::get<std::vector<float>>(samples); }
    // Replaces the samples by lattice.sampleCount() zeros of type t.
    void allocate(VoxelType t);

    void updateRange();
    // Stored samples inside the rendered box (for synthetic volumes: the samples that represent the
    // domain, without the padding).
    std::size_t samplesInBox() const;
    double boundingRadius() const; // half the diagonal of the rendered box
    glm::dvec3 boxCenter() const;
};

// What loading does with NaN or infinite samples of a float volume: refuse the volume (naming the
// first such sample), or replace each by 0.
enum class NonFinite
{
    Reject,
    Zero,
};

// Applies the policy to a float32 volume (others cannot hold non-finite values); returns how many
// samples were replaced, or why the volume is refused. Updates the range when it replaced any.
Result<std::size_t> treatNonFinite(Volume& vol, NonFinite policy);

// Marschner-Lobb test function (docs/reference.md#marschner-lobb): alpha = 0.25, f_M = 6, domain [-1,1]^3.
double marschnerLobb(glm::dvec3 p);

// Padding of synthetic lattices beyond [-1,1]^3, in equivalent CC voxels: wider than the support of
// every reconstruction kernel bccray has (the widest, BCC's quintic box spline, reaches 2a = 2.83 T,
// and its prefilter's neighbours a/2 further: 3.54 T), so reconstruction inside the domain never
// touches the lattice border.
inline constexpr double kSyntheticPadCC = 4.0;

// Most samples a volume may have: shared code indexes them with 32-bit ints, and 2^30 float samples
// are 4 GiB.
inline constexpr std::size_t kMaxSamples = std::size_t(1) << 30;

// Lattice for the synthetic resolution N over [-1,1]^3: CC spacing T = 2/N with samples at
// -1 + T*i; BCC cube side a = sqrt(2)*T with primary points at -1 + a*i. Padded by kSyntheticPadCC.
// bccScale multiplies a (1 gives the equivalent BCC; 2^(1/3)/sqrt(2) gives the CC sample density).
Result<Lattice> syntheticLattice(Grid grid, int N, double bccScale = 1.0);

// Samples the Marschner-Lobb function on the lattice; the rendered box is [-1,1]^3.
Result<Volume> synthMarschnerLobb(Grid grid, int N, double bccScale = 1.0);

} // namespace bccray
