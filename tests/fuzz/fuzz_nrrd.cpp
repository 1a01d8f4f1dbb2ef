// fuzz_nrrd - readNrrd, attached and detached. An input holding the line "#bccray-fuzz-data"
// (a NRRD comment) is a detached pair: the header before it is written to input.nhdr, and what
// follows it to input.data (a header names it with "data file: input.data"); any other input is an
// attached input.nrrd.
#include <algorithm>
#include <cstring>

#include "fuzz_support.hpp"
#include "io/volume_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace bccray;
    static const char kSplit[] = "\n#bccray-fuzz-data\n";
    const std::size_t splitLen = std::strlen(kSplit);
    fuzz::clearInputs();
    const std::uint8_t* end = data + size;
    const std::uint8_t* split = std::search(data, end, kSplit, kSplit + splitLen);
    std::string path;
    if (split == end) {
        path = fuzz::writeInput("input.nrrd", data, size);
    } else {
        path = fuzz::writeInput("input.nhdr", data, std::size_t(split - data) + 1);
        fuzz::writeInput("input.data", split + splitLen, std::size_t(end - split) - splitLen);
    }
    (void)readNrrd(path);
    return 0;
}
