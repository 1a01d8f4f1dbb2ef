// volume_io.hpp - volumes from files: raw, NRRD (Teem) and NIfTI-1/-2 (nifticlib) readers, and a
// NRRD writer for CC and BCC volumes: the library bccray_io of the command and the tests (not part of
// the installed package). One source file per format here in engine/io/ - raw.cpp, nrrd_header.cpp
// and nrrd_read.cpp, nrrd_write.cpp, nifti.cpp - on what they share: common, samples (voxel types),
// compression (gzip, bzip2) and teem, whose headers are internal (namespace bccray::io_detail).
//
// Reading (every reader): the header is read and checked before any data is allocated - three
// dimensions (NIfTI may add axes of size 1), each 1..kMaxVolumeDim samples, at most kMaxSamples
// samples and kMaxVolumeFileBytes bytes of data, a known voxel type, finite non-zero spacing - and
// for uncompressed data the file must hold the bytes the header promises (for gzip: a stream that
// could expand to them, as deflate cannot expand more than 1032:1; bzip2 has no such bound). gzip
// data is inflated by zlib to its end (CRC-32 and length checked), so a corrupt stream is an error,
// never silently wrong samples. Errors are one line, "<path>: <what is wrong>"; nothing throws.
// Their codes: io_error for a file that cannot be opened, read, written or renamed, is truncated,
// or is malformed or beyond the limits above; unsupported for a well-formed file of what bccray
// does not read ("unsupported voxel type", "... not supported"; and a Teem without gzip for
// writeNrrd); invalid_argument for what the caller gave (an empty path, an unknown extension, a
// raw layout, a writeNrrd path without .nrrd or a volume it cannot write); out_of_host_memory for a
// failed allocation.
//
// Voxel types: uint8, uint16, int16 and float32 are kept as they are. int8 becomes int16 (exact).
// uint32, int32 and float64 become float32, rounded to nearest: exact for integers up to 2^24 in
// magnitude, and the renderer works in float32 anyway; finite float64 values beyond float32's range
// are an error. Other types (64-bit integers, complex, RGB, vectors, ...) are an error naming the type.
// NIfTI scl_slope/scl_inter: a slope that is non-zero and not (1, 0) with the intercept is applied
// and the volume stored as float32; otherwise the stored type is kept.
//
// Geometry: data is x-fastest (the lattice's linear index). CC volumes get origin and spacing from
// the file and their rendered box is their sample bounds, unless a bccray NRRD names another box.
//   NRRD: spacing per axis from `spacings` or the lengths of `space directions` (absent: 1; zero or
//   non-finite: error); the directions' rotation and signs are not applied. Origin: `space origin`
//   if present, else 0.
//   NIfTI: spacing |pixdim[1..3]| (zero or non-finite: error); origin 0 - the qform/sform rotation
//   and offset are not applied (a render needs only the box).
//
// BCC (and CC) volumes in NRRD - the format writeNrrd writes, readNrrd rebuilds exactly (positions,
// dims and data bit for bit); docs/bcc-nrrd.md has the same for users:
//   An ordinary attached 3-D NRRD: sizes nx ny nz in the lattice's own index order (x fastest; for
//   BCC, z counts the planes of both cosets), the samples in their own type, `space dimension: 3`,
//   `space directions` diag(spacing) for CC or diag(a, a, a/2) for BCC, `space origin` the lattice
//   origin, and `kinds: space space space`, so generic NRRD tools read the array with roughly right
//   proportions. Key/value pairs (values are numbers in shortest round-trip decimal, space separated):
//     bccray_lattice:=cc | bcc                         (written always; other values: error)
//     bccray_layout:=z-stacked-planes odd-planes-offset-half-xy   (BCC, required)
//         plane k is at z = origin.z + a.z*k/2; even planes hold the primary points
//         origin + a*(i, j, k/2), odd planes the secondary points origin + a*(i+1/2, j+1/2, k/2)
//     bccray_cube_side:=ax ay az                       (BCC, required: Lattice::spacing)
//     bccray_origin:=ox oy oz                          (BCC, required: Lattice::origin)
//     bccray_box_min:=x y z, bccray_box_max:=x y z     (both lattices, optional: the rendered box,
//         e.g. the CC domain a BCC volume was resampled from; absent: the sample bounds)
//   The BCC keys must agree with `space directions`/`space origin` where those are present (to one
//   part in 10^6), which catches a file that another tool resampled or cropped but kept the keys of.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <glm/glm.hpp>

#include "result.hpp"
#include "volume.hpp"

namespace bccray {

// Sanity bounds on what a file header may claim, checked before anything is allocated: per axis,
// and bytes of data in the file's own type (4 GiB: kMaxSamples float32 samples). kMaxSamples bounds
// the sample count.
inline constexpr std::int64_t kMaxVolumeDim = std::int64_t(1) << 16;
inline constexpr std::uint64_t kMaxVolumeFileBytes = std::uint64_t(1) << 32;

// A headerless file of samples: dims x-fastest, one voxel type, either byte order; `headerBytes`
// are skipped at the start. The file must be exactly headerBytes + samples * voxel size long.
struct RawLayout
{
    glm::ivec3 dims{0};
    VoxelType type = VoxelType::UInt8;
    bool bigEndian = false;
    glm::dvec3 spacing{1.0};
    std::uint64_t headerBytes = 0;
};

// The NRRD key/value names and the layout string above.
inline constexpr const char* kNrrdKeyLattice = "bccray_lattice";
inline constexpr const char* kNrrdKeyLayout = "bccray_layout";
inline constexpr const char* kNrrdKeyCubeSide = "bccray_cube_side";
inline constexpr const char* kNrrdKeyOrigin = "bccray_origin";
inline constexpr const char* kNrrdKeyBoxMin = "bccray_box_min";
inline constexpr const char* kNrrdKeyBoxMax = "bccray_box_max";
inline constexpr const char* kNrrdBccLayout = "z-stacked-planes odd-planes-offset-half-xy";

Result<Volume> readRaw(const std::string& path, const RawLayout& layout);
// .nrrd (attached) or .nhdr (detached data file(s)), any encoding Teem reads (raw, gzip, bzip2,
// ascii, hex); CC, or CC/BCC with the bccray keys above. Teem parses the header and finds the data;
// raw, gzip and bzip2 data in one data file are read here (straight into the samples; gzip through
// zlib to the CRC, which Teem's reader stops short of; bzip2 through libbz2 to the end of its
// stream), everything else is decoded by Teem. Data split over several detached files (or
// compressed with a negative byte skip) is Teem's alone: no size check before its allocation and
// no CRC check.
Result<Volume> readNrrd(const std::string& path);
// .nii, .nii.gz (NIfTI-1 or NIfTI-2; also a .hdr/.img pair).
Result<Volume> readNifti(const std::string& path);
// `raw` given: readRaw. Otherwise by extension (case-insensitive): .nrrd .nhdr .nii .nii.gz.
Result<Volume> readVolume(const std::string& path, const std::optional<RawLayout>& raw = std::nullopt);

// Parts of a volume file, for distributed rendering (<bccray/distributed.hpp>: no process holds
// the whole volume). The header: the volume's lattice and rendered box, its samples not read (and
// its range unknown), after every check the whole read makes before reading data. A block: the
// stored samples [lo, hi) as a volume on that part of the lattice (origin at lo's position, the
// file's rendered box), nothing more of the file held in memory: raw files, and NRRD files of raw
// or gzip encoding in one data file (gzip is inflated through to its end, its CRC-32 and length
// checked, keeping the block's rows; other NRRD encodings and NIfTI: unsupported). Errors: the
// whole read's, and a block outside the lattice (BCC: one starting on an odd plane).
Result<Volume> readRawHeader(const std::string& path, const RawLayout& layout);
Result<Volume> readRawBlock(const std::string& path, const RawLayout& layout, glm::ivec3 lo, glm::ivec3 hi);
Result<Volume> readNrrdHeader(const std::string& path);
Result<Volume> readNrrdBlock(const std::string& path, glm::ivec3 lo, glm::ivec3 hi);
// By `raw` and the extension, as readVolume.
Result<Volume> readVolumeHeader(const std::string& path, const std::optional<RawLayout>& raw = std::nullopt);
Result<Volume> readVolumeBlock(const std::string& path, const std::optional<RawLayout>& raw, glm::ivec3 lo,
                               glm::ivec3 hi);

// Writes an attached NRRD (the path must end in .nrrd), gzip or raw encoding, CC or BCC, in the
// format above; atomically (temporary file renamed into place).
Result<void> writeNrrd(const Volume& vol, const std::string& path, bool gzip = true);

} // namespace bccray
