#include "samples.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <variant>

#include "common.hpp"

namespace bccray::io_detail {

namespace {

template <class T>
T loadAs(const unsigned char* p)
{
    T v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

// n values of file type t (host byte order) at src, as doubles.
template <class F>
void forEachValue(const void* src, std::size_t n, FileType t, F&& f)
{
    const auto* p = static_cast<const unsigned char*>(src);
    const std::size_t b = fileTypeBytes(t);
    for (std::size_t i = 0; i < n; ++i, p += b) {
        switch (t) {
        case FileType::Int8: f(i, double(loadAs<std::int8_t>(p))); break;
        case FileType::UInt8: f(i, double(*p)); break;
        case FileType::Int16: f(i, double(loadAs<std::int16_t>(p))); break;
        case FileType::UInt16: f(i, double(loadAs<std::uint16_t>(p))); break;
        case FileType::Int32: f(i, double(loadAs<std::int32_t>(p))); break;
        case FileType::UInt32: f(i, double(loadAs<std::uint32_t>(p))); break;
        case FileType::Float32: f(i, double(loadAs<float>(p))); break;
        case FileType::Float64: f(i, loadAs<double>(p)); break;
        }
    }
}

} // namespace

std::size_t fileTypeBytes(FileType t)
{
    switch (t) {
    case FileType::Int8:
    case FileType::UInt8: return 1;
    case FileType::Int16:
    case FileType::UInt16: return 2;
    case FileType::Int32:
    case FileType::UInt32:
    case FileType::Float32: return 4;
    case FileType::Float64: return 8;
    }
    return 0;
}

VoxelType storedType(FileType t)
{
    switch (t) {
    case FileType::UInt8: return VoxelType::UInt8;
    case FileType::UInt16: return VoxelType::UInt16;
    case FileType::Int8:
    case FileType::Int16: return VoxelType::Int16;
    default: return VoxelType::Float32;
    }
}

FileType fileTypeOf(VoxelType t)
{
    switch (t) {
    case VoxelType::UInt8: return FileType::UInt8;
    case VoxelType::UInt16: return FileType::UInt16;
    case VoxelType::Int16: return FileType::Int16;
    case VoxelType::Float32: return FileType::Float32;
    }
    return FileType::Float32;
}

void* mutableBytes(VoxelArray& a)
{
    return std::visit([](auto& v) { return static_cast<void*>(v.data()); }, a);
}

VoxelArray makeSamples(VoxelType t, std::size_t n)
{
    switch (t) {
    case VoxelType::UInt8: return std::vector<std::uint8_t>(n);
    case VoxelType::UInt16: return std::vector<std::uint16_t>(n);
    case VoxelType::Int16: return std::vector<std::int16_t>(n);
    case VoxelType::Float32: break;
    }
    return std::vector<float>(n);
}

Result<VoxelArray> toSamples(const void* src, std::size_t n, FileType t, const std::optional<Scaling>& scale)
{
    const VoxelType out = scale ? VoxelType::Float32 : storedType(t);
    VoxelArray samples = makeSamples(out, n);
    if (!scale && fileTypeOf(out) == t) {
        if (n)
            std::memcpy(mutableBytes(samples), src, n * fileTypeBytes(t));
        return samples;
    }
    if (out == VoxelType::Int16) { // from int8
        auto& v = std::get<std::vector<std::int16_t>>(samples);
        forEachValue(src, n, t, [&](std::size_t i, double x) { v[i] = std::int16_t(x); });
        return samples;
    }
    auto& v = std::get<std::vector<float>>(samples);
    const double fmax = double(std::numeric_limits<float>::max());
    bool outOfRange = false;
    double bad = 0.0;
    forEachValue(src, n, t, [&](std::size_t i, double x) {
        const double y = scale ? scale->slope * x + scale->inter : x;
        if (std::isfinite(y) && std::fabs(y) > fmax) {
            if (!outOfRange)
                bad = y;
            outOfRange = true;
            return; // converting it would be undefined behaviour; the whole read fails below
        }
        v[i] = float(y);
    });
    if (outOfRange)
        return fail("value " + numberText(bad) + " is outside float32's range");
    return samples;
}

void swapBytes(void* data, std::size_t n, std::size_t width)
{
    auto* p = static_cast<unsigned char*>(data);
    if (width < 2)
        return;
    for (std::size_t i = 0; i < n; ++i, p += width)
        std::reverse(p, p + width);
}

} // namespace bccray::io_detail
