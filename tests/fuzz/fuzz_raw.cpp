// fuzz_raw - readRaw. The first 8 bytes choose the layout and the whole input is the file, so
// the layout bytes are part of the skipped header or of the samples, as headerBytes says.
//   byte 0: voxel type (low 2 bits), big-endian (bit 7); bytes 1-3: dims (bit 7 set: the low 7
//   bits times 1024, to reach the bounds); byte 4: header bytes; bytes 5-7: spacing per axis,
//   from a table that holds the invalid ones too.
#include <cmath>
#include <limits>

#include "fuzz_support.hpp"
#include "io/volume_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace bccray;
    if (size < 8)
        return 0;
    static const double kSpacings[] = {
        1.0, 0.5, 3.0, 0.0, -1.0, 1e-300, std::numeric_limits<double>::infinity(), std::nan("")};
    RawLayout layout;
    layout.type = VoxelType(data[0] & 3);
    layout.bigEndian = (data[0] & 0x80) != 0;
    for (int a = 0; a < 3; ++a) {
        const int b = data[1 + a];
        layout.dims[a] = b & 0x80 ? (b & 0x7f) * 1024 : b;
        layout.spacing[a] = kSpacings[data[5 + a] % 8];
    }
    layout.headerBytes = data[4];
    const std::string path = fuzz::writeInput("input.raw", data, size);
    (void)readRaw(path, layout);
    return 0;
}
