// fuzz_nifti - readNifti: NIfTI-1 and -2, single files (.nii, or .nii.gz when the input starts
// with gzip's magic bytes) and .hdr/.img pairs (the magic "ni1" or "ni2" of a pair: the header's
// 348 or 540 bytes go to input.hdr, the rest to input.img).
#include <cstring>

#include "fuzz_support.hpp"
#include "io/volume_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace bccray;
    fuzz::clearInputs();
    std::string path;
    if (size >= 348 && std::memcmp(data + 344, "ni1", 4) == 0) {
        path = fuzz::writeInput("input.hdr", data, 348);
        fuzz::writeInput("input.img", data + 348, size - 348);
    } else if (size >= 540 && std::memcmp(data + 4, "ni2", 4) == 0) {
        path = fuzz::writeInput("input.hdr", data, 540);
        fuzz::writeInput("input.img", data + 540, size - 540);
    } else if (size >= 2 && data[0] == 0x1f && data[1] == 0x8b) {
        path = fuzz::writeInput("input.nii.gz", data, size);
    } else {
        path = fuzz::writeInput("input.nii", data, size);
    }
    (void)readNifti(path);
    return 0;
}
