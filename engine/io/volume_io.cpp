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
    return fileError(path, "unknown volume file extension (accepted: .nrrd, .nhdr, .nii, .nii.gz, .hdr with .img; or a raw layout)");
}

} // namespace bccray
