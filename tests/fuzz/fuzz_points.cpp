// fuzz_points - the points parser of `bccray probe`, on the input as a stream.
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "points.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    // fmemopen refuses a zero-length buffer.
    if (size == 0)
        return 0;
    std::FILE* f = ::fmemopen(const_cast<std::uint8_t*>(data), size, "rb");
    if (!f)
        return 0;
    (void)bccray::cli::readPoints(f, "fuzz");
    std::fclose(f);
    return 0;
}
