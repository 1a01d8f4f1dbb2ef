// fuzz_volume - readVolume's dispatch by file name: the first byte picks the name (the known
// extensions in either case, and names it must refuse), the rest is the file.
#include "fuzz_support.hpp"
#include "io/volume_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace bccray;
    static const char* const kNames[] = {"input.nrrd",   "input.NRRD",   "input.nhdr", "input.nii",
                                         "input.nii.gz", "input.NII.GZ", "input.hdr",  "input.img",
                                         "input.gz",     "input",        "input.raw",  ".nrrd"};
    constexpr std::size_t kCount = sizeof kNames / sizeof kNames[0];
    if (size < 1)
        return 0;
    fuzz::clearInputs();
    const std::string path = fuzz::writeInput(kNames[data[0] % kCount], data + 1, size - 1);
    (void)readVolume(path);
    return 0;
}
