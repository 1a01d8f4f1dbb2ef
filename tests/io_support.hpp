// io_support.hpp - what the volume-file tests share (test_io.cpp, test_io_malformed.cpp): byte and
// text files, the patterned volumes and their comparison, error checks, and NIfTI files written by
// nifticlib itself.
#pragma once
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <source_location>
#include <string>
#include <sys/stat.h>
#include <vector>

#include <doctest/doctest.h>

#include <bzlib.h>
#include <nifti/nifti2_io.h>

#include "io/volume_io.hpp"
#include "scratch.hpp"
#include "volume.hpp"

using namespace bccray;

namespace bccray::io_test {

using test::scratchDir;

inline std::vector<unsigned char> readBytes(const std::string& path)
{
    std::ifstream f(path, std::ios::binary);
    return std::vector<unsigned char>(std::istreambuf_iterator<char>(f), {});
}

inline void writeBytes(const std::string& path, const std::vector<unsigned char>& bytes)
{
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    REQUIRE(f.good());
}

inline void writeText(const std::string& path, const std::string& text, const std::vector<unsigned char>& payload = {})
{
    std::vector<unsigned char> bytes(text.begin(), text.end());
    bytes.insert(bytes.end(), payload.begin(), payload.end());
    writeBytes(path, bytes);
}

// The text header of an attached NRRD (up to the blank line).
inline std::string nrrdHeader(const std::string& path)
{
    const auto bytes = readBytes(path);
    const std::string all(bytes.begin(), bytes.end());
    return all.substr(0, all.find("\n\n"));
}

// The error must be one line and contain every part.
inline void checkError(const std::string& err, std::initializer_list<const char*> parts)
{
    CAPTURE(err);
    CHECK(!err.empty());
    CHECK(err.find('\n') == std::string::npos);
    for (const char* p : parts)
        CHECK(err.find(p) != std::string::npos);
}

template <class R>
void checkFails(const R& r, std::initializer_list<const char*> parts,
                std::source_location where = std::source_location::current())
{
    INFO("checked at line " << where.line());
    REQUIRE_FALSE(r.ok());
    checkError(r.error(), parts);
}

// ... and with this code.
template <class R>
void checkFails(const R& r, ErrorCode code, std::initializer_list<const char*> parts,
                std::source_location where = std::source_location::current())
{
    checkFails(r, parts, where);
    INFO("checked at line " << where.line() << ": " << r.error());
    CHECK_MESSAGE(r.code() == code, "code " << errorCodeName(r.code()) << ", expected " << errorCodeName(code));
}

// A volume of type t whose samples use the type's range (negative values, large ones, float
// specials), on lattice `lat`.
inline Volume patterned(const Lattice& lat, VoxelType t)
{
    Volume vol;
    vol.lattice = lat;
    vol.allocate(t);
    const std::size_t n = lat.sampleCount();
    std::visit(
        [n](auto& v) {
            using T = typename std::decay_t<decltype(v)>::value_type;
            for (std::size_t i = 0; i < n; ++i) {
                const std::uint32_t h = std::uint32_t(i) * 2654435761u;
                if constexpr (std::is_same_v<T, float>)
                    v[i] = float(std::sin(double(i)) * 1000.0) * (i % 7 == 3 ? 1e30f : 1.0f);
                else
                    v[i] = T(h >> 13);
            }
            if constexpr (std::is_same_v<T, float>) {
                if (n > 2) {
                    v[1] = -0.0f;
                    v[2] = 1e-42f; // subnormal
                }
            }
        },
        vol.samples);
    vol.boxMin = lat.boundsMin();
    vol.boxMax = lat.boundsMax();
    vol.updateRange();
    return vol;
}

inline Lattice ccLattice(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin)
{
    Lattice lat;
    lat.grid = Grid::CC;
    lat.dims = dims;
    lat.spacing = spacing;
    lat.origin = origin;
    return lat;
}

// Bit for bit: lattice, box, type and samples.
inline void checkSameVolume(const Volume& a, const Volume& b)
{
    CHECK(a.lattice.grid == b.lattice.grid);
    CHECK(a.lattice.dims == b.lattice.dims);
    CHECK(a.lattice.origin == b.lattice.origin);
    CHECK(a.lattice.spacing == b.lattice.spacing);
    CHECK(a.boxMin == b.boxMin);
    CHECK(a.boxMax == b.boxMax);
    REQUIRE(a.type() == b.type());
    REQUIRE(a.byteSize() == b.byteSize());
    CHECK(std::memcmp(a.bytes(), b.bytes(), a.byteSize()) == 0);
    CHECK(a.minValue == b.minValue);
    CHECK(a.maxValue == b.maxValue);
    for (std::size_t i = 0; i < a.lattice.sampleCount(); i += 7) {
        const glm::ivec3 idx = a.lattice.indexOf(i);
        CHECK(a.lattice.position(idx) == b.lattice.position(idx));
    }
}

template <class T>
inline std::vector<unsigned char> bytesOf(const std::vector<T>& v, bool bigEndian = false)
{
    std::vector<unsigned char> out(v.size() * sizeof(T));
    std::memcpy(out.data(), v.data(), out.size());
    if (bigEndian)
        for (std::size_t i = 0; i < v.size(); ++i)
            std::reverse(out.begin() + std::ptrdiff_t(i * sizeof(T)), out.begin() + std::ptrdiff_t((i + 1) * sizeof(T)));
    return out;
}

inline double seconds(const std::function<void()>& f)
{
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// --- NIfTI files written by nifticlib ---

struct NiftiSpec
{
    std::vector<std::int64_t> dims{3, 4, 3, 2};
    int datatype = NIFTI_TYPE_UINT8;
    glm::dvec3 pixdim{1.0};
    double slope = 0.0, inter = 0.0;
    int niftiType = NIFTI_FTYPE_NIFTI1_1;
};

// Writes `spec` with `data` (nbyper * nvox bytes, host order); returns the path written.
inline void writeNifti(const std::string& path, const NiftiSpec& spec, const std::vector<unsigned char>& data)
{
    nifti_set_debug_level(0);
    std::int64_t dims[8] = {1, 1, 1, 1, 1, 1, 1, 1};
    for (std::size_t i = 0; i < spec.dims.size(); ++i)
        dims[i] = spec.dims[i];
    nifti_image* nim = nifti_make_new_nim(dims, spec.datatype, 1);
    REQUIRE(nim != nullptr);
    REQUIRE(std::size_t(nim->nvox) * std::size_t(nim->nbyper) == data.size());
    std::memcpy(nim->data, data.data(), data.size());
    nim->pixdim[1] = nim->dx = spec.pixdim.x;
    nim->pixdim[2] = nim->dy = spec.pixdim.y;
    nim->pixdim[3] = nim->dz = spec.pixdim.z;
    nim->scl_slope = spec.slope;
    nim->scl_inter = spec.inter;
    if (spec.niftiType == NIFTI_FTYPE_NIFTI2_1) {
        // nifti_image_write of this nifticlib (3.0.1) writes a NIfTI-2 .nii without its header;
        // the header comes from nifticlib's own conversion, written through its znzlib.
        nim->nifti_type = NIFTI_FTYPE_NIFTI2_1;
        nifti_2_header hdr;
        REQUIRE(nifti_convert_nim2n2hdr(nim, &hdr) == 0);
        hdr.vox_offset = 544; // header + 4 bytes of (absent) extension flags
        const unsigned char ext[4] = {0, 0, 0, 0};
        znzFile z = znzopen(path.c_str(), "wb", path.size() > 3 && path.substr(path.size() - 3) == ".gz");
        REQUIRE(!znz_isnull(z));
        CHECK(znzwrite(&hdr, 1, sizeof hdr, z) == sizeof hdr);
        CHECK(znzwrite(ext, 1, 4, z) == 4);
        CHECK(znzwrite(nim->data, 1, data.size(), z) == data.size());
        znzclose(z);
    } else {
        REQUIRE(nifti_set_filenames(nim, path.c_str(), 0, 1) == 0);
        nifti_image_write(nim);
    }
    nifti_image_free(nim);
    struct stat st;
    REQUIRE(::stat(path.c_str(), &st) == 0);
}

} // namespace bccray::io_test
