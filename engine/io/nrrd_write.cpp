#include "volume_io.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>

#include <teem/nrrd.h>

#include "common.hpp"
#include "image.hpp"
#include "teem.hpp"

namespace bccray {

using namespace io_detail;

namespace {

int nrrdTypeOf(VoxelType t)
{
    switch (t) {
    case VoxelType::UInt8: return nrrdTypeUChar;
    case VoxelType::UInt16: return nrrdTypeUShort;
    case VoxelType::Int16: return nrrdTypeShort;
    case VoxelType::Float32: break;
    }
    return nrrdTypeFloat;
}

Result<void> writeNrrdImpl(const Volume& vol, const std::string& path, bool gzip)
{
    if (!endsWithNoCase(path, ".nrrd"))
        return fileError(path, "a NRRD file written by bccray needs the extension .nrrd");
    const Lattice& lat = vol.lattice;
    const std::array<std::int64_t, 3> d{lat.dims.x, lat.dims.y, lat.dims.z};
    if (auto dims = checkDims(d, voxelBytes(vol.type())); !dims)
        return fileError(path, "cannot write: " + dims.error());
    if (vol.sampleCount() != lat.sampleCount())
        return fileError(path, "cannot write: the volume has " + std::to_string(vol.sampleCount()) +
                                   " samples, its lattice " + std::to_string(lat.sampleCount()));
    if (!finite3(lat.origin) || !finite3(lat.spacing) || glm::any(glm::lessThanEqual(lat.spacing, glm::dvec3(0.0))))
        return fileError(path, "cannot write: lattice origin or spacing is not finite and positive");
    if (!finite3(vol.boxMin) || !finite3(vol.boxMax) || glm::any(glm::greaterThan(vol.boxMin, vol.boxMax)))
        return fileError(path, "cannot write: invalid rendered box");
    if (gzip && !nrrdEncodingGzip->available())
        return fileError(path, "cannot write: this Teem has no gzip support");

    std::lock_guard lock(teemMutex());
    TeemQuiet quiet;
    NrrdWrapPtr n(nrrdNew());
    NioPtr nio(nrrdIoStateNew());
    if (!n || !nio)
        return fileError(path, "out of memory");
    const std::size_t sizes[3] = {std::size_t(lat.dims.x), std::size_t(lat.dims.y), std::size_t(lat.dims.z)};
    // Teem only reads the samples when writing; the wrapper is nixed, never nuked.
    if (nrrdWrap_nva(n.get(), const_cast<void*>(vol.bytes()), nrrdTypeOf(vol.type()), 3, sizes))
        return fileError(path, biffMessage());
    const bool bcc = lat.grid == Grid::BCC;
    // Spacing between stored planes: a/2 in z for BCC.
    const glm::dvec3 step = bcc ? lat.spacing * glm::dvec3(1.0, 1.0, 0.5) : lat.spacing;
    double dirs[NRRD_DIM_MAX][NRRD_SPACE_DIM_MAX] = {};
    for (int a = 0; a < 3; ++a)
        dirs[a][a] = step[a];
    const double origin[3] = {lat.origin.x, lat.origin.y, lat.origin.z};
    int kinds[NRRD_DIM_MAX] = {nrrdKindSpace, nrrdKindSpace, nrrdKindSpace};
    bool bad = nrrdSpaceDimensionSet(n.get(), 3) || nrrdSpaceOriginSet(n.get(), origin);
    if (!bad) {
        nrrdAxisInfoSet_nva(n.get(), nrrdAxisInfoSpaceDirection, dirs);
        nrrdAxisInfoSet_nva(n.get(), nrrdAxisInfoKind, kinds);
    }
    bad = bad || nrrdKeyValueAdd(n.get(), kNrrdKeyLattice, std::string(gridName(lat.grid)).c_str());
    if (bcc) {
        bad = bad || nrrdCommentAdd(n.get(), "bccray BCC lattice: odd z planes are offset by half a cube side in x "
                                             "and y; keys bccray_* (docs/bcc-nrrd.md)") ||
              nrrdKeyValueAdd(n.get(), kNrrdKeyLayout, kNrrdBccLayout) ||
              nrrdKeyValueAdd(n.get(), kNrrdKeyCubeSide, vecText(lat.spacing).c_str()) ||
              nrrdKeyValueAdd(n.get(), kNrrdKeyOrigin, vecText(lat.origin).c_str());
    }
    bad = bad || nrrdKeyValueAdd(n.get(), kNrrdKeyBoxMin, vecText(vol.boxMin).c_str()) ||
          nrrdKeyValueAdd(n.get(), kNrrdKeyBoxMax, vecText(vol.boxMax).c_str());
    if (bad)
        return fileError(path, biffMessage());
    nrrdIoStateEncodingSet(nio.get(), gzip ? nrrdEncodingGzip : nrrdEncodingRaw);
    nrrdIoStateFormatSet(nio.get(), nrrdFormatNRRD);

    auto out = AtomicFile::open(path);
    if (!out)
        return fail(out.error());
    if (nrrdWrite(out->handle(), n.get(), nio.get()))
        return fileError(path, biffMessage());
    return out->commit();
}

} // namespace

Result<void> writeNrrd(const Volume& vol, const std::string& path, bool gzip)
{
    return guarded(path, [&] { return writeNrrdImpl(vol, path, gzip); });
}

} // namespace bccray
