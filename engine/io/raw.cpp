#include "volume_io.hpp"

#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "common.hpp"
#include "samples.hpp"

namespace bccray {

using namespace io_detail;

namespace {

Result<Volume> readRawImpl(const std::string& path, const RawLayout& layout)
{
    auto fileSize = inputFileSize(path);
    if (!fileSize)
        return fail(fileSize.error());
    const FileType type = fileTypeOf(layout.type);
    auto dims = checkDims({layout.dims.x, layout.dims.y, layout.dims.z}, fileTypeBytes(type));
    if (!dims)
        return fileError(path, dims.error());
    auto spacing = checkSpacing(layout.spacing, "spacing");
    if (!spacing)
        return fileError(path, spacing.error());
    if (glm::any(glm::lessThan(layout.spacing, glm::dvec3(0.0))))
        return fileError(path, "spacing must be positive");
    const std::size_t count = std::size_t(dims->x) * std::size_t(dims->y) * std::size_t(dims->z);
    const std::uint64_t bytes = count * fileTypeBytes(type);
    const std::uint64_t avail = *fileSize > layout.headerBytes ? *fileSize - layout.headerBytes : 0;
    if (avail < bytes)
        return fileError(path, truncatedText(bytes, avail));
    if (avail > bytes)
        return fileError(path, "file holds " + std::to_string(avail) + " bytes of data, the layout " +
                                   dimsText({dims->x, dims->y, dims->z}) + " " + std::string(voxelTypeName(layout.type)) +
                                   " needs " + std::to_string(bytes) + ": wrong dimensions or type?");
    auto file = openInput(path);
    if (!file)
        return fail(file.error());
    Volume vol = ccVolume(*dims, *spacing, glm::dvec3(0.0));
    vol.allocate(layout.type);
    void* dst = mutableBytes(vol.samples);
    if (fseeko(file->get(), off_t(layout.headerBytes), SEEK_SET) != 0 ||
        std::fread(dst, 1, std::size_t(bytes), file->get()) != bytes)
        return fileError(path, std::string("read error: ") + std::strerror(errno));
    if (layout.bigEndian != (std::endian::native == std::endian::big))
        swapBytes(dst, count, fileTypeBytes(type));
    vol.updateRange();
    return vol;
}

} // namespace

Result<Volume> readRaw(const std::string& path, const RawLayout& layout)
{
    return guarded(path, [&] { return readRawImpl(path, layout); });
}

} // namespace bccray
