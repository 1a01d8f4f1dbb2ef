// samples.hpp - the voxel types of volume files and their conversion to the stored types (internal
// to bccray_io; volume_io.hpp says which become which): the samples read straight into the volume
// where the type is kept, else through a buffer and converted.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "result.hpp"
#include "volume.hpp"

namespace bccray::io_detail {

enum class FileType
{
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Float32,
    Float64,
};

std::size_t fileTypeBytes(FileType t);
VoxelType storedType(FileType t);
FileType fileTypeOf(VoxelType t);
void* mutableBytes(VoxelArray& a);
VoxelArray makeSamples(VoxelType t, std::size_t n);

struct Scaling
{
    double slope = 1.0, inter = 0.0;
};

// Samples of the stored type from n file values; with `scale`, float32 of slope*v + inter (in
// double, rounded once). Types that are kept are copied byte for byte.
Result<VoxelArray> toSamples(const void* src, std::size_t n, FileType t, const std::optional<Scaling>& scale);

void swapBytes(void* data, std::size_t n, std::size_t width);

// `count` file values of type t, delivered by fill(dst) (which returns a problem, or nothing), as
// samples: straight into them when the type is kept, else through a buffer and converted; byte
// swapped first when the file's order is not the host's.
template <class Fill>
Result<VoxelArray> readSamples(std::size_t count, FileType t, bool swap, const std::optional<Scaling>& scale,
                               Fill&& fill)
{
    const bool direct = !scale && fileTypeOf(storedType(t)) == t;
    VoxelArray samples;
    std::vector<unsigned char> buffer;
    void* dst;
    if (direct) {
        samples = makeSamples(storedType(t), count);
        dst = mutableBytes(samples);
    } else {
        buffer.resize(count * fileTypeBytes(t));
        dst = buffer.data();
    }
    if (std::optional<std::string> why = fill(dst))
        return fail(*why);
    if (swap)
        swapBytes(dst, count, fileTypeBytes(t));
    if (direct)
        return samples;
    return toSamples(dst, count, t, scale);
}

} // namespace bccray::io_detail
