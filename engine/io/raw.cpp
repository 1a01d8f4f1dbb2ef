#include "volume_io.hpp"

#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <utility>

#include "common.hpp"
#include "samples.hpp"

namespace bccray {

using namespace io_detail;

namespace {

// The layout checked against the file: its geometry (no samples), or what is wrong.
Result<Volume> rawGeometry(const std::string& path, const RawLayout& layout)
{
    auto fileSize = inputFileSize(path);
    if (!fileSize)
        return fileSize.failure();
    // The layout is the caller's: what is wrong with it is an invalid_argument. A file that does
    // not match it (shorter or longer) is an io_error.
    const FileType type = fileTypeOf(layout.type);
    auto dims = checkDims({layout.dims.x, layout.dims.y, layout.dims.z}, fileTypeBytes(type));
    if (!dims)
        return fileError(path, dims.failure());
    auto spacing = checkSpacing(layout.spacing, "spacing");
    if (!spacing)
        return fileError(path, spacing.failure());
    if (glm::any(glm::lessThan(layout.spacing, glm::dvec3(0.0))))
        return fileError(path, "spacing must be positive", ErrorCode::invalid_argument);
    const std::size_t count = std::size_t(dims->x) * std::size_t(dims->y) * std::size_t(dims->z);
    const std::uint64_t bytes = count * fileTypeBytes(type);
    const std::uint64_t avail = *fileSize > layout.headerBytes ? *fileSize - layout.headerBytes : 0;
    if (avail < bytes)
        return fileError(path, truncatedText(bytes, avail));
    if (avail > bytes)
        return fileError(path, "file holds " + std::to_string(avail) + " bytes of data, the layout " +
                                   dimsText({dims->x, dims->y, dims->z}) + " " + std::string(voxelTypeName(layout.type)) +
                                   " needs " + std::to_string(bytes) + ": wrong dimensions or type?");
    return ccVolume(*dims, *spacing, glm::dvec3(0.0));
}

// The samples [lo, hi) of the file (the whole: lo 0, hi dims), read row by row where a block.
Result<Volume> readRawImpl(const std::string& path, const RawLayout& layout, std::optional<std::pair<glm::ivec3, glm::ivec3>> part)
{
    auto whole = rawGeometry(path, layout);
    if (!whole)
        return whole.failure();
    const glm::ivec3 lo = part ? part->first : glm::ivec3(0), hi = part ? part->second : whole->lattice.dims;
    auto vol = blockOf(*whole, lo, hi);
    if (!vol)
        return fileError(path, vol.failure());
    auto file = openInput(path);
    if (!file)
        return file.failure();
    vol->allocate(layout.type);
    auto* dst = static_cast<unsigned char*>(mutableBytes(vol->samples));
    const std::size_t width = voxelBytes(layout.type);
    const glm::ivec3 n = vol->lattice.dims;
    // Whole planes are one read; a block's rows one read each.
    const bool planes = n.x == whole->lattice.dims.x && n.y == whole->lattice.dims.y;
    const int rows = planes ? 1 : n.y * n.z;
    const std::size_t run = planes ? vol->sampleCount() * width : std::size_t(n.x) * width;
    for (int r = 0; r < rows; ++r) {
        const glm::ivec3 at(0, r % n.y, r / n.y);
        const std::uint64_t from = layout.headerBytes + whole->lattice.linearIndex(lo + at) * width;
        if (fseeko(file->get(), off_t(from), SEEK_SET) != 0 ||
            std::fread(dst + vol->lattice.linearIndex(at) * width, 1, run, file->get()) != run)
            return fileError(path, std::string("read error: ") + std::strerror(errno));
    }
    if (layout.bigEndian != (std::endian::native == std::endian::big))
        swapBytes(dst, vol->sampleCount(), width);
    vol->updateRange();
    return vol;
}

} // namespace

Result<Volume> readRaw(const std::string& path, const RawLayout& layout)
{
    return guarded(path, [&] { return readRawImpl(path, layout, std::nullopt); });
}

Result<Volume> readRawHeader(const std::string& path, const RawLayout& layout)
{
    return guarded(path, [&] { return rawGeometry(path, layout); });
}

Result<Volume> readRawBlock(const std::string& path, const RawLayout& layout, glm::ivec3 lo, glm::ivec3 hi)
{
    return guarded(path, [&] { return readRawImpl(path, layout, std::pair(lo, hi)); });
}

} // namespace bccray
