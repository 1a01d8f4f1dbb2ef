#include "volume_io.hpp"

#include "common.hpp"

namespace bccray {

using namespace io_detail;

Result<Volume> readVolume(const std::string& path, const std::optional<RawLayout>& raw)
{
    if (raw)
        return readRaw(path, *raw);
    if (endsWithNoCase(path, ".nrrd") || endsWithNoCase(path, ".nhdr"))
        return readNrrd(path);
    if (endsWithNoCase(path, ".nii") || endsWithNoCase(path, ".nii.gz") || endsWithNoCase(path, ".hdr"))
        return readNifti(path);
    // The name the caller gave is none a reader takes (the file is not opened): invalid_argument.
    return fileError(path, "unknown volume file extension (accepted: .nrrd, .nhdr, .nii, .nii.gz, .hdr with .img; or a raw layout)",
                     ErrorCode::invalid_argument);
}

Result<Volume> readVolumeHeader(const std::string& path, const std::optional<RawLayout>& raw)
{
    if (raw)
        return readRawHeader(path, *raw);
    if (endsWithNoCase(path, ".nrrd") || endsWithNoCase(path, ".nhdr"))
        return readNrrdHeader(path);
    return fileError(path, "reading a volume in parts needs a raw layout or a .nrrd/.nhdr file",
                     ErrorCode::unsupported);
}

Result<Volume> readVolumeBlock(const std::string& path, const std::optional<RawLayout>& raw, glm::ivec3 lo,
                               glm::ivec3 hi)
{
    if (raw)
        return readRawBlock(path, *raw, lo, hi);
    if (endsWithNoCase(path, ".nrrd") || endsWithNoCase(path, ".nhdr"))
        return readNrrdBlock(path, lo, hi);
    return fileError(path, "reading a volume in parts needs a raw layout or a .nrrd/.nhdr file",
                     ErrorCode::unsupported);
}

} // namespace bccray
