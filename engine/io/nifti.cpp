#include "volume_io.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nifti/nifti2_io.h>
#include <zlib.h>

#include "common.hpp"
#include "compression.hpp"
#include "samples.hpp"

namespace bccray {

using namespace io_detail;

namespace {

std::mutex& niftiMutex() // nifti_set_debug_level is process-wide
{
    static std::mutex m;
    return m;
}

struct NiftiFreer
{
    void operator()(nifti_image* n) const { nifti_image_free(n); }
};
using NiftiPtr = std::unique_ptr<nifti_image, NiftiFreer>;

std::optional<FileType> fileTypeOfNifti(int dt)
{
    switch (dt) {
    case NIFTI_TYPE_INT8: return FileType::Int8;
    case NIFTI_TYPE_UINT8: return FileType::UInt8;
    case NIFTI_TYPE_INT16: return FileType::Int16;
    case NIFTI_TYPE_UINT16: return FileType::UInt16;
    case NIFTI_TYPE_INT32: return FileType::Int32;
    case NIFTI_TYPE_UINT32: return FileType::UInt32;
    case NIFTI_TYPE_FLOAT32: return FileType::Float32;
    case NIFTI_TYPE_FLOAT64: return FileType::Float64;
    default: return std::nullopt;
    }
}

// The header's own dimensions and pixdim: nifti_image_read quietly turns a dimension below 1 and a
// zero or non-finite pixdim into 1, which would hide a broken header.
struct NiftiClaims
{
    std::array<std::int64_t, 8> dim{}; // dim[0] = number of axes
    glm::dvec3 pixdim{1.0};
};

std::optional<NiftiClaims> niftiClaims(const std::string& path)
{
    int version = 0;
    std::unique_ptr<void, decltype(&std::free)> raw(nifti_read_header(path.c_str(), &version, 0), &std::free);
    if (!raw)
        return std::nullopt;
    NiftiClaims c;
    if (version == 2) {
        nifti_2_header h;
        std::memcpy(&h, raw.get(), sizeof h);
        if (h.sizeof_hdr != 540)
            nifti_swap_as_nifti2(&h);
        if (h.sizeof_hdr != 540)
            return std::nullopt;
        for (int i = 0; i < 8; ++i)
            c.dim[std::size_t(i)] = h.dim[i];
        c.pixdim = glm::dvec3(h.pixdim[1], h.pixdim[2], h.pixdim[3]);
    } else { // NIfTI-1 or ANALYZE 7.5, the same 348-byte layout for these fields
        nifti_1_header h;
        std::memcpy(&h, raw.get(), sizeof h);
        if (h.sizeof_hdr != 348)
            nifti_swap_as_nifti1(&h);
        if (h.sizeof_hdr != 348)
            return std::nullopt;
        for (int i = 0; i < 8; ++i)
            c.dim[std::size_t(i)] = h.dim[i];
        c.pixdim = glm::dvec3(h.pixdim[1], h.pixdim[2], h.pixdim[3]);
    }
    return c;
}

// nifticlib prints to stderr, whatever its debug level, about a header shorter than its version's
// size and about an unknown datatype (found by fuzz_nifti): both are checked here first, so that
// the error is bccray's one line. gzread reads gzip and plain files alike.
Result<void> checkNiftiHeader(const std::string& path)
{
    std::unique_ptr<char, decltype(&std::free)> hdrName(nifti_findhdrname(path.c_str()), &std::free);
    if (!hdrName)
        return fileError(path, "not a NIfTI file, or its header is corrupt or truncated");
    gzFile g = gzopen(hdrName.get(), "rb");
    if (!g)
        return fileError(hdrName.get(), std::string("cannot open: ") + std::strerror(errno));
    unsigned char h[540];
    const int n = gzread(g, h, sizeof h);
    gzclose(g);
    std::int32_t size = 0;
    if (n >= 4)
        std::memcpy(&size, h, 4);
    const bool swapped = size != 348 && size != 540;
    if (swapped)
        size = std::int32_t(__builtin_bswap32(std::uint32_t(size)));
    if ((size != 348 && size != 540) || n < size)
        return fileError(hdrName.get(), "not a NIfTI file, or its header is corrupt or truncated");
    std::uint16_t dt = 0;
    std::memcpy(&dt, h + (size == 348 ? 70 : 12), 2);
    if (swapped)
        dt = __builtin_bswap16(dt);
    if (!fileTypeOfNifti(std::int16_t(dt)))
        return fileError(path, std::string("unsupported voxel type ") + nifti_datatype_string(std::int16_t(dt)));
    // In a single-file NIfTI, nifticlib reads the extensions between the header and vox_offset,
    // allocating what each claims up to that bound before it reads it (found by fuzz_volume: a
    // claim of 956 MB in a file of 600 bytes): the file must reach vox_offset, where its data starts.
    const bool onefile = size == 348 ? std::memcmp(h + 344, "n+1", 4) == 0 : std::memcmp(h + 4, "n+2", 4) == 0;
    double voxOffset = 0.0;
    if (size == 348) {
        std::uint32_t bits = 0;
        std::memcpy(&bits, h + 108, 4);
        voxOffset = double(std::bit_cast<float>(swapped ? __builtin_bswap32(bits) : bits));
    } else {
        std::uint64_t bits = 0;
        std::memcpy(&bits, h + 168, 8);
        voxOffset = double(std::int64_t(swapped ? __builtin_bswap64(bits) : bits));
    }
    if (onefile && std::isfinite(voxOffset) && voxOffset > double(size) + 4.0) {
        const std::uint64_t want = voxOffset < 0x1p62 ? std::uint64_t(voxOffset) : std::uint64_t(1) << 62;
        g = gzopen(hdrName.get(), "rb");
        if (!g)
            return fileError(hdrName.get(), std::string("cannot open: ") + std::strerror(errno));
        std::vector<unsigned char> chunk(1 << 16);
        std::uint64_t have = 0;
        for (int got; have < want && (got = gzread(g, chunk.data(), unsigned(std::min<std::uint64_t>(chunk.size(), want - have)))) > 0;)
            have += std::uint64_t(got);
        gzclose(g);
        if (have < want)
            return fileError(hdrName.get(), "truncated file (its data starts at vox_offset " + std::to_string(want) +
                                                ", but it ends after " + std::to_string(have) + " bytes)");
    }
    return {};
}

// nifticlib parses the header; the data - one flat array at vox_offset - is read here, because
// nifti_image_load allocates before it knows the file holds the data, stops inflating before the
// gzip trailer (no CRC check) and reports failures only on stderr.
Result<Volume> readNiftiImpl(const std::string& path)
{
    auto fileSize = inputFileSize(path);
    if (!fileSize)
        return fail(fileSize.error());
    std::unique_lock lock(niftiMutex());
    nifti_set_debug_level(0); // its messages go to stderr; ours are the errors

    // The header's claims first, checked before nifticlib (which prints to stderr about some
    // broken headers whatever the debug level) makes anything of them.
    if (auto h = checkNiftiHeader(path); !h)
        return fail(h.error());
    const auto claims = niftiClaims(path);
    if (!claims)
        return fileError(path, "not a NIfTI file, or its header is corrupt or truncated");
    const std::int64_t ndim = claims->dim[0];
    if (ndim < 1 || ndim > 7)
        return fileError(path, "invalid dimension count " + std::to_string(ndim));
    if (ndim < 3)
        return fileError(path, std::to_string(ndim) + "-D image (a volume is 3-D)");
    for (std::int64_t a = 4; a <= ndim; ++a)
        if (claims->dim[std::size_t(a)] != 1)
            return fileError(path, std::to_string(ndim) + "-D data with " + std::to_string(claims->dim[std::size_t(a)]) +
                                       " samples along axis " + std::to_string(a) +
                                       " (a volume is 3-D; time series and vector data are not supported)");
    const std::array<std::int64_t, 3> d{claims->dim[1], claims->dim[2], claims->dim[3]};
    if (auto dims = checkDims(d, 1); !dims)
        return fileError(path, dims.error());
    auto spacing = checkSpacing(claims->pixdim, "voxel spacing (pixdim)");
    if (!spacing)
        return fileError(path, spacing.error());

    NiftiPtr nim(nifti_image_read(path.c_str(), 0)); // header (and extensions) only
    lock.unlock();
    if (!nim)
        return fileError(path, "not a NIfTI file, or its header is corrupt or truncated");
    if (nim->dim[1] != d[0] || nim->dim[2] != d[1] || nim->dim[3] != d[2])
        return fileError(path, "inconsistent dimensions in the header");
    const auto type = fileTypeOfNifti(nim->datatype);
    if (!type)
        return fileError(path, std::string("unsupported voxel type ") + nifti_datatype_string(nim->datatype));
    if (std::size_t(nim->nbyper) != fileTypeBytes(*type))
        return fileError(path, "inconsistent voxel size " + std::to_string(nim->nbyper));
    auto dims = checkDims(d, fileTypeBytes(*type));
    if (!dims)
        return fileError(path, dims.error());
    std::optional<Scaling> scale;
    if (nim->scl_slope != 0.0 && !(nim->scl_slope == 1.0 && nim->scl_inter == 0.0)) {
        if (!std::isfinite(nim->scl_slope) || !std::isfinite(nim->scl_inter))
            return fileError(path, "invalid scaling scl_slope " + numberText(nim->scl_slope) + ", scl_inter " +
                                       numberText(nim->scl_inter));
        scale = Scaling{nim->scl_slope, nim->scl_inter};
    }
    const std::size_t count = std::size_t(dims->x) * std::size_t(dims->y) * std::size_t(dims->z);
    const std::uint64_t bytes = count * fileTypeBytes(*type);
    if (!nim->iname || nim->iname_offset < 0)
        return fileError(path, "no image data location in the header");
    const std::string dataPath = nim->iname;
    const std::uint64_t offset = std::uint64_t(nim->iname_offset);
    const bool gz = endsWithNoCase(dataPath, ".gz");

    // Does the file hold the data? Checked before allocating it.
    auto dataSize = inputFileSize(dataPath);
    if (!dataSize)
        return fail(dataSize.error());
    if (!gz && (*dataSize < offset || *dataSize - offset < bytes))
        return fileError(dataPath, truncatedText(bytes, *dataSize > offset ? *dataSize - offset : 0));
    if (gz && *dataSize * kDeflateMaxRatio < offset + bytes)
        return fileError(dataPath, "truncated data (expected " + std::to_string(bytes) + " bytes; a gzip stream of " +
                                       std::to_string(*dataSize) + " bytes cannot hold them)");
    auto file = openInput(dataPath);
    if (!file)
        return fail(file.error());

    const bool swap = nim->byteorder != nifti_short_order();
    auto samples = readSamples(count, *type, swap, scale, [&](void* dst) -> std::optional<std::string> {
        if (gz)
            return gzipProblem(inflateGzip(file->get(), offset, dst, bytes), offset, bytes);
        if (fseeko(file->get(), off_t(offset), SEEK_SET) != 0 ||
            std::fread(dst, 1, std::size_t(bytes), file->get()) != bytes)
            return std::string("read error: ") + std::strerror(errno);
        return std::nullopt;
    });
    if (!samples)
        return fileError(dataPath, samples.error());
    Volume vol = ccVolume(*dims, *spacing, glm::dvec3(0.0));
    vol.samples = std::move(*samples);
    vol.updateRange();
    return vol;
}

} // namespace

Result<Volume> readNifti(const std::string& path)
{
    return guarded(path, [&] { return readNiftiImpl(path); });
}

} // namespace bccray
