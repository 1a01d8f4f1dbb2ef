// test_io.cpp - volume files (engine/io/volume_io.hpp): round trips through every reader and the NRRD
// writer for each voxel type, CC and BCC; geometry (spacing, origin, box); and malformed input, each
// of which must give a one-line error naming the problem, quickly and without a large allocation.
// NIfTI test files are written with nifticlib itself.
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

namespace {

using test::scratchDir;

std::vector<unsigned char> readBytes(const std::string& path)
{
    std::ifstream f(path, std::ios::binary);
    return std::vector<unsigned char>(std::istreambuf_iterator<char>(f), {});
}

void writeBytes(const std::string& path, const std::vector<unsigned char>& bytes)
{
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    REQUIRE(f.good());
}

void writeText(const std::string& path, const std::string& text, const std::vector<unsigned char>& payload = {})
{
    std::vector<unsigned char> bytes(text.begin(), text.end());
    bytes.insert(bytes.end(), payload.begin(), payload.end());
    writeBytes(path, bytes);
}

// The text header of an attached NRRD (up to the blank line).
std::string nrrdHeader(const std::string& path)
{
    const auto bytes = readBytes(path);
    const std::string all(bytes.begin(), bytes.end());
    return all.substr(0, all.find("\n\n"));
}

// The error must be one line and contain every part.
void checkError(const std::string& err, std::initializer_list<const char*> parts)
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

// A volume of type t whose samples use the type's range (negative values, large ones, float
// specials), on lattice `lat`.
Volume patterned(const Lattice& lat, VoxelType t)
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

Lattice ccLattice(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin)
{
    Lattice lat;
    lat.grid = Grid::CC;
    lat.dims = dims;
    lat.spacing = spacing;
    lat.origin = origin;
    return lat;
}

// Bit for bit: lattice, box, type and samples.
void checkSameVolume(const Volume& a, const Volume& b)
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
std::vector<unsigned char> bytesOf(const std::vector<T>& v, bool bigEndian = false)
{
    std::vector<unsigned char> out(v.size() * sizeof(T));
    std::memcpy(out.data(), v.data(), out.size());
    if (bigEndian)
        for (std::size_t i = 0; i < v.size(); ++i)
            std::reverse(out.begin() + std::ptrdiff_t(i * sizeof(T)), out.begin() + std::ptrdiff_t((i + 1) * sizeof(T)));
    return out;
}

double seconds(const std::function<void()>& f)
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
void writeNifti(const std::string& path, const NiftiSpec& spec, const std::vector<unsigned char>& data)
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

} // namespace

// ----------------------------------------------------------------------------------------------
// Round trips

TEST_CASE("io: NRRD round trip, CC, every voxel type, gzip and raw, anisotropic, with its own box")
{
    const std::string dir = scratchDir("io_nrrd_cc");
    const Lattice lat = ccLattice({7, 5, 4}, {0.1, 1.0 / 3.0, std::sqrt(2.0)}, {-1.25, 0.3, 7.0 / 3.0});
    for (VoxelType t : kVoxelTypes)
        for (bool gzip : {true, false}) {
            CAPTURE(voxelTypeName(t));
            CAPTURE(gzip);
            Volume vol = patterned(lat, t);
            vol.boxMin = lat.boundsMin() + glm::dvec3(0.05, 0.1, 0.2); // a box inside the samples
            vol.boxMax = lat.boundsMax() - glm::dvec3(0.1);
            const std::string path = dir + "/cc_" + std::string(voxelTypeName(t)) + (gzip ? "_gz" : "_raw") + ".nrrd";
            REQUIRE(writeNrrd(vol, path, gzip).ok());
            auto back = readVolume(path);
            REQUIRE_MESSAGE(back.ok(), back.error());
            checkSameVolume(vol, *back);
            const std::string header = nrrdHeader(path);
            CHECK(header.find(gzip ? "encoding: gzip" : "encoding: raw") != std::string::npos);
            CHECK(header.find("sizes: 7 5 4") != std::string::npos);
            CHECK(header.find("bccray_lattice:=cc") != std::string::npos);
        }
    // Without the box keys (a generic CC NRRD) the box is the sample bounds.
    Volume vol = patterned(lat, VoxelType::UInt8);
    const std::string path = dir + "/plain.nrrd";
    REQUIRE(writeNrrd(vol, path, false).ok());
    const auto bytes = readBytes(path);
    std::string text(bytes.begin(), bytes.end());
    for (const char* key : {"bccray_box_min:=", "bccray_box_max:="}) {
        const std::size_t at = text.find(key);
        REQUIRE(at != std::string::npos);
        text.erase(at, text.find('\n', at) + 1 - at);
    }
    writeText(path, text);
    auto back = readNrrd(path);
    REQUIRE_MESSAGE(back.ok(), back.error());
    CHECK(back->boxMin == lat.boundsMin());
    CHECK(back->boxMax == lat.boundsMax());
}

TEST_CASE("io: NRRD round trip, BCC, every voxel type, gzip and raw: lattice rebuilt exactly")
{
    const std::string dir = scratchDir("io_nrrd_bcc");
    auto synth = synthMarschnerLobb(Grid::BCC, 12);
    REQUIRE(synth.ok());
    Lattice aniso = synth->lattice;
    aniso.spacing = glm::dvec3(0.3, 0.25 * std::sqrt(2.0), 1.0 / 7.0);
    aniso.origin = glm::dvec3(-0.7, 1.0 / 3.0, 2.5);
    for (const Lattice& lat : {synth->lattice, aniso})
        for (VoxelType t : kVoxelTypes)
            for (bool gzip : {true, false}) {
                CAPTURE(voxelTypeName(t));
                CAPTURE(gzip);
                Volume vol = t == VoxelType::Float32 && lat.spacing == synth->lattice.spacing ? *synth : patterned(lat, t);
                if (&lat == &aniso) {
                    vol.boxMin = glm::dvec3(-0.5, 0.5, 2.6);
                    vol.boxMax = glm::dvec3(0.5, 1.5, 3.0);
                }
                const std::string path = dir + "/bcc_" + std::string(voxelTypeName(t)) + (gzip ? "_gz" : "_raw") + ".nrrd";
                REQUIRE(writeNrrd(vol, path, gzip).ok());
                auto back = readNrrd(path);
                REQUIRE_MESSAGE(back.ok(), back.error());
                CHECK(back->lattice.grid == Grid::BCC);
                checkSameVolume(vol, *back);
            }
    // The synthetic volume keeps its CC domain [-1,1]^3 as its box, not the padded sample bounds.
    const std::string path = dir + "/ml.nrrd";
    REQUIRE(writeNrrd(*synth, path).ok());
    auto back = readNrrd(path);
    REQUIRE(back.ok());
    CHECK(back->boxMin == glm::dvec3(-1.0));
    CHECK(back->boxMax == glm::dvec3(1.0));
}

TEST_CASE("io: a BCC NRRD is an ordinary 3-D NRRD with (a, a, a/2) spacing and the bccray keys")
{
    const std::string dir = scratchDir("io_nrrd_bcc_format");
    Lattice lat;
    lat.grid = Grid::BCC;
    lat.dims = {3, 4, 5};
    lat.spacing = glm::dvec3(0.5, 0.5, 0.5);
    lat.origin = glm::dvec3(-1.0, 0.0, 2.0);
    Volume vol = patterned(lat, VoxelType::UInt16);
    const std::string path = dir + "/bcc.nrrd";
    REQUIRE(writeNrrd(vol, path, false).ok());
    const std::string header = nrrdHeader(path);
    CAPTURE(header);
    CHECK(header.find("dimension: 3") != std::string::npos);
    CHECK(header.find("sizes: 3 4 5") != std::string::npos);
    CHECK(header.find("space directions: (0.5,0,0) (0,0.5,0) (0,0,0.25)") != std::string::npos);
    CHECK(header.find("space origin: (-1,0,2)") != std::string::npos);
    CHECK(header.find("bccray_lattice:=bcc") != std::string::npos);
    CHECK(header.find("bccray_layout:=z-stacked-planes odd-planes-offset-half-xy") != std::string::npos);
    CHECK(header.find("bccray_cube_side:=0.5 0.5 0.5") != std::string::npos);
    CHECK(header.find("bccray_origin:=-1 0 2") != std::string::npos);
    CHECK(header.find("bccray_box_min:=-1 0 2") != std::string::npos);
    CHECK(header.find("bccray_box_max:=0.25 1.75 3") != std::string::npos); // secondary points reach +a/2

    auto rewrite = [&](const std::string& from, const std::string& to) {
        const auto bytes = readBytes(path);
        std::string text(bytes.begin(), bytes.end());
        const std::size_t at = text.find(from);
        REQUIRE(at != std::string::npos);
        text.replace(at, from.size(), to);
        const std::string edited = dir + "/edited.nrrd";
        writeText(edited, text);
        return edited;
    };
    // What a generic reader sees: the array, with spacing (a, a, a/2).
    {
        auto cc = readNrrd(rewrite("bccray_lattice:=bcc", "bccray_lattice:=cc"));
        REQUIRE_MESSAGE(cc.ok(), cc.error());
        CHECK(cc->lattice.grid == Grid::CC);
        CHECK(cc->lattice.spacing == glm::dvec3(0.5, 0.5, 0.25));
        CHECK(std::memcmp(cc->bytes(), vol.bytes(), vol.byteSize()) == 0);
    }
    checkFails(readNrrd(rewrite("bccray_lattice:=bcc", "bccray_lattice:=fcc")), {"edited.nrrd: ", "bccray_lattice", "fcc"});
    checkFails(readNrrd(rewrite("odd-planes-offset-half-xy", "odd-planes-offset-half-x")), {"unknown bccray_layout"});
    checkFails(readNrrd(rewrite("bccray_layout:=", "bccray_layout_x:=")), {"bccray_layout is missing"});
    checkFails(readNrrd(rewrite("bccray_cube_side:=", "bccray_cube_side_x:=")), {"without bccray_cube_side"});
    checkFails(readNrrd(rewrite("bccray_cube_side:=0.5 0.5 0.5", "bccray_cube_side:=0.5 0.5")),
               {"bccray_cube_side is not three finite numbers"});
    checkFails(readNrrd(rewrite("bccray_cube_side:=0.5 0.5 0.5", "bccray_cube_side:=0.5 0.5 0")),
               {"invalid bccray_cube_side 0 along z"});
    checkFails(readNrrd(rewrite("(0,0,0.25)", "(0,0,0.5)")), {"disagrees with the array's spacing"});
    checkFails(readNrrd(rewrite("space origin: (-1,0,2)", "space origin: (-1,0,3)")), {"disagrees with the space origin"});
    checkFails(readNrrd(rewrite("bccray_box_max:=0.25 1.75 3", "bccray_box_max:=0.25 1.75 1")), {"bccray_box_min", "exceeds"});
    checkFails(readNrrd(rewrite("bccray_box_max:=", "bccray_box_maxx:=")), {"bccray_box_max is missing"});
}

TEST_CASE("io: generic NRRD headers: spacings, space directions, origin, endianness, converted types, detached")
{
    const std::string dir = scratchDir("io_nrrd_generic");
    const std::vector<std::int16_t> shorts{-32768, -2, -1, 0, 1, 2, 1000, 32767};
    // `spacings`, no space: origin 0; big-endian data swapped by Teem.
    writeText(dir + "/a.nrrd",
              "NRRD0004\ntype: short\ndimension: 3\nsizes: 2 2 2\nspacings: 0.5 2 -3\nendian: big\nencoding: raw\n\n",
              bytesOf(shorts, true));
    auto a = readVolume(dir + "/a.nrrd");
    REQUIRE_MESSAGE(a.ok(), a.error());
    CHECK(a->type() == VoxelType::Int16);
    CHECK(a->lattice.spacing == glm::dvec3(0.5, 2.0, 3.0));
    CHECK(a->lattice.origin == glm::dvec3(0.0));
    CHECK(a->boxMax == glm::dvec3(0.5, 2.0, 3.0));
    CHECK(std::get<std::vector<std::int16_t>>(a->samples) == shorts);
    CHECK(a->minValue == -32768.0f);
    CHECK(a->maxValue == 32767.0f);

    // Space directions (with a sign flip) and origin; no spacing information at all means 1.
    writeText(dir + "/b.nrrd",
              "NRRD0005\ntype: uchar\ndimension: 3\nsizes: 2 1 1\nspace: left-posterior-superior\n"
              "space directions: (0,0.75,0) (-1.5,0,0) (0,0,2)\nspace origin: (10,20,30)\nencoding: raw\n\n",
              {7, 9});
    auto b = readNrrd(dir + "/b.nrrd");
    REQUIRE_MESSAGE(b.ok(), b.error());
    CHECK(b->lattice.spacing == glm::dvec3(0.75, 1.5, 2.0));
    CHECK(b->lattice.origin == glm::dvec3(10.0, 20.0, 30.0));
    writeText(dir + "/c.nrrd", "NRRD0001\ntype: uchar\ndimension: 3\nsizes: 1 1 2\nencoding: raw\n\n", {1, 2});
    auto c = readNrrd(dir + "/c.nrrd");
    REQUIRE_MESSAGE(c.ok(), c.error());
    CHECK(c->lattice.spacing == glm::dvec3(1.0));
    CHECK(c->boxMax == glm::dvec3(0.0, 0.0, 1.0));
    // Ascii encoding is Teem's business.
    writeText(dir + "/ascii.nrrd", "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 1 1\nencoding: ascii\n\n0.5 -2\n");
    auto asc = readNrrd(dir + "/ascii.nrrd");
    REQUIRE_MESSAGE(asc.ok(), asc.error());
    CHECK(asc->floats() == std::vector<float>{0.5f, -2.0f});

    // gzip data with a byte skip inside the stream, big-endian; and a converted type through gzip.
    auto gzipped = [&](const std::vector<unsigned char>& raw) {
        const std::string tmp = dir + "/payload.gz";
        znzFile z = znzopen(tmp.c_str(), "wb", 1);
        REQUIRE(!znz_isnull(z));
        REQUIRE(znzwrite(raw.data(), 1, raw.size(), z) == raw.size());
        znzclose(z);
        return readBytes(tmp);
    };
    std::vector<unsigned char> skipped{9, 9, 9};
    const auto beShorts = bytesOf(shorts, true);
    skipped.insert(skipped.end(), beShorts.begin(), beShorts.end());
    writeText(dir + "/gzbe.nrrd",
              "NRRD0004\ntype: short\ndimension: 3\nsizes: 2 2 2\nendian: big\nencoding: gzip\nbyte skip: 3\n\n",
              gzipped(skipped));
    auto gzbe = readNrrd(dir + "/gzbe.nrrd");
    REQUIRE_MESSAGE(gzbe.ok(), gzbe.error());
    CHECK(std::get<std::vector<std::int16_t>>(gzbe->samples) == shorts);
    writeText(dir + "/gzi32.nrrd", "NRRD0004\ntype: int\ndimension: 3\nsizes: 2 1 1\nendian: little\nencoding: gzip\n\n",
              gzipped(bytesOf(std::vector<std::int32_t>{-40000, 123})));
    auto gzi32 = readNrrd(dir + "/gzi32.nrrd");
    REQUIRE_MESSAGE(gzi32.ok(), gzi32.error());
    CHECK(gzi32->floats() == std::vector<float>{-40000.0f, 123.0f});

    // int8 -> int16 exactly; uint32, int32, float64 -> float32.
    const std::vector<std::int8_t> i8{-128, -1, 0, 127};
    writeText(dir + "/i8.nrrd", "NRRD0004\ntype: signed char\ndimension: 3\nsizes: 4 1 1\nencoding: raw\n\n", bytesOf(i8));
    auto r8 = readNrrd(dir + "/i8.nrrd");
    REQUIRE_MESSAGE(r8.ok(), r8.error());
    CHECK(std::get<std::vector<std::int16_t>>(r8->samples) == std::vector<std::int16_t>{-128, -1, 0, 127});
    const std::vector<std::uint32_t> u32{0, 16777216, 16777217, 4294967295u};
    writeText(dir + "/u32.nrrd", "NRRD0004\ntype: uint\ndimension: 3\nsizes: 4 1 1\nendian: little\nencoding: raw\n\n",
              bytesOf(u32));
    auto r32 = readNrrd(dir + "/u32.nrrd");
    REQUIRE_MESSAGE(r32.ok(), r32.error());
    CHECK(r32->floats() == std::vector<float>{0.0f, 16777216.0f, 16777216.0f, 4294967296.0f}); // rounded
    const std::vector<std::int32_t> i32{-5, 123456, -16777216, 7};
    writeText(dir + "/i32.nrrd", "NRRD0004\ntype: int\ndimension: 3\nsizes: 2 2 1\nendian: big\nencoding: raw\n\n",
              bytesOf(i32, true));
    auto ri32 = readNrrd(dir + "/i32.nrrd");
    REQUIRE_MESSAGE(ri32.ok(), ri32.error());
    CHECK(ri32->floats() == std::vector<float>{-5.0f, 123456.0f, -16777216.0f, 7.0f});
    const std::vector<double> f64{0.1, -2.5, 1e-3, 3e38};
    writeText(dir + "/f64.nrrd", "NRRD0004\ntype: double\ndimension: 3\nsizes: 1 4 1\nendian: little\nencoding: raw\n\n",
              bytesOf(f64));
    auto r64 = readNrrd(dir + "/f64.nrrd");
    REQUIRE_MESSAGE(r64.ok(), r64.error());
    CHECK(r64->floats() == std::vector<float>{0.1f, -2.5f, 1e-3f, 3e38f});
    writeText(dir + "/f64big.nrrd", "NRRD0004\ntype: double\ndimension: 3\nsizes: 1 1 1\nendian: little\nencoding: raw\n\n",
              bytesOf(std::vector<double>{1e300}));
    checkFails(readNrrd(dir + "/f64big.nrrd"), {"f64big.nrrd: ", "outside float32's range"});

    // Detached header, header-relative data file; then with that file missing.
    writeText(dir + "/det.nhdr", "NRRD0004\ntype: short\ndimension: 3\nsizes: 2 2 2\nspacings: 1 1 2\nendian: little\n"
                                 "encoding: raw\ndata file: det.raw\n");
    writeBytes(dir + "/det.raw", bytesOf(shorts));
    auto det = readVolume(dir + "/det.nhdr");
    REQUIRE_MESSAGE(det.ok(), det.error());
    CHECK(std::get<std::vector<std::int16_t>>(det->samples) == shorts);
    CHECK(det->lattice.spacing == glm::dvec3(1.0, 1.0, 2.0));
    writeBytes(dir + "/det.raw", {1, 2, 3});
    checkFails(readNrrd(dir + "/det.nhdr"), {"det.nhdr: ", "truncated data (expected 16 bytes, found 3)"});
    std::remove((dir + "/det.raw").c_str());
    checkFails(readNrrd(dir + "/det.nhdr"), {"det.nhdr: ", "det.raw"});
}

TEST_CASE("io: raw reader, every voxel type, little and big endian, spacing honoured")
{
    const std::string dir = scratchDir("io_raw");
    const Lattice lat = ccLattice({5, 3, 2}, {0.25, 0.5, 3.0}, glm::dvec3(0.0));
    for (VoxelType t : kVoxelTypes)
        for (bool big : {false, true}) {
            CAPTURE(voxelTypeName(t));
            CAPTURE(big);
            const Volume vol = patterned(lat, t);
            std::vector<unsigned char> bytes(static_cast<const unsigned char*>(vol.bytes()),
                                             static_cast<const unsigned char*>(vol.bytes()) + vol.byteSize());
            if (big)
                for (std::size_t i = 0; i < bytes.size(); i += voxelBytes(t))
                    std::reverse(bytes.begin() + std::ptrdiff_t(i), bytes.begin() + std::ptrdiff_t(i + voxelBytes(t)));
            const std::string path = dir + "/v.raw";
            writeBytes(path, bytes);
            RawLayout layout;
            layout.dims = lat.dims;
            layout.type = t;
            layout.bigEndian = big;
            layout.spacing = lat.spacing;
            auto back = readVolume(path, layout);
            REQUIRE_MESSAGE(back.ok(), back.error());
            checkSameVolume(vol, *back);
            // A header to skip.
            std::vector<unsigned char> withHeader(11 + bytes.size(), 0xAB);
            std::copy(bytes.begin(), bytes.end(), withHeader.begin() + 11);
            writeBytes(path, withHeader);
            layout.headerBytes = 11;
            auto skipped = readRaw(path, layout);
            REQUIRE_MESSAGE(skipped.ok(), skipped.error());
            checkSameVolume(vol, *skipped);
        }
}

TEST_CASE("io: raw reader errors: truncated, wrong size, dimensions, spacing")
{
    const std::string dir = scratchDir("io_raw_errors");
    const std::string path = dir + "/v.raw";
    writeBytes(path, std::vector<unsigned char>(100, 1));
    RawLayout layout;
    layout.dims = {10, 10, 1};
    layout.type = VoxelType::UInt16;
    checkFails(readRaw(path, layout), {"v.raw: ", "truncated data (expected 200 bytes, found 100)"});
    layout.type = VoxelType::UInt8;
    layout.dims = {5, 5, 2};
    checkFails(readRaw(path, layout), {"v.raw: ", "holds 100 bytes", "needs 50"});
    layout.dims = {10, 0, 1};
    checkFails(readRaw(path, layout), {"invalid dimensions 10x0x1"});
    layout.dims = {10, -3, 1};
    checkFails(readRaw(path, layout), {"invalid dimensions 10x-3x1"});
    layout.dims = {100000, 100000, 100000};
    const double t = seconds([&] { checkFails(readRaw(path, layout), {"exceed the limit of 65536 samples per axis"}); });
    CHECK(t < 1.0);
    layout.dims = {2048, 2048, 2048};
    checkFails(readRaw(path, layout), {"exceed the limit of 1073741824 samples"});
    layout.dims = {1024, 1024, 1024};
    layout.type = VoxelType::Float32; // 2^30 samples is allowed; the file is short
    checkFails(readRaw(path, layout), {"truncated data (expected 4294967296 bytes, found 100)"});
    layout.dims = {10, 10, 1};
    layout.type = VoxelType::UInt8;
    for (double bad : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
        layout.spacing = glm::dvec3(1.0, bad, 1.0);
        CAPTURE(bad);
        checkFails(readRaw(path, layout), {"v.raw: ", "spacing"});
    }
}

TEST_CASE("io: NIfTI .nii and .nii.gz written by nifticlib, every type, anisotropic pixdim")
{
    const std::string dir = scratchDir("io_nifti");
    const Lattice lat = ccLattice({4, 3, 2}, {0.5, 2.0, 1.25}, glm::dvec3(0.0));
    struct Case
    {
        VoxelType t;
        int dt;
    };
    for (Case c : {Case{VoxelType::UInt8, NIFTI_TYPE_UINT8}, Case{VoxelType::UInt16, NIFTI_TYPE_UINT16},
                   Case{VoxelType::Int16, NIFTI_TYPE_INT16}, Case{VoxelType::Float32, NIFTI_TYPE_FLOAT32}})
        for (const char* ext : {".nii", ".nii.gz"})
            for (int ftype : {NIFTI_FTYPE_NIFTI1_1, NIFTI_FTYPE_NIFTI2_1}) {
                CAPTURE(voxelTypeName(c.t));
                CAPTURE(ext);
                CAPTURE(ftype);
                const Volume vol = patterned(lat, c.t);
                NiftiSpec spec;
                spec.datatype = c.dt;
                spec.pixdim = glm::dvec3(0.5, -2.0, 1.25); // a negative pixdim counts by its size
                spec.niftiType = ftype;
                const std::string path = dir + "/v" + std::to_string(ftype) + ext;
                writeNifti(path, spec,
                           std::vector<unsigned char>(static_cast<const unsigned char*>(vol.bytes()),
                                                      static_cast<const unsigned char*>(vol.bytes()) + vol.byteSize()));
                auto back = readVolume(path);
                REQUIRE_MESSAGE(back.ok(), back.error());
                checkSameVolume(vol, *back);
            }
    // int8 -> int16; int32, uint32, float64 -> float32.
    NiftiSpec spec;
    spec.dims = {3, 2, 2, 1};
    spec.datatype = NIFTI_TYPE_INT8;
    writeNifti(dir + "/i8.nii.gz", spec, bytesOf(std::vector<std::int8_t>{-128, -1, 0, 127}));
    auto i8 = readNifti(dir + "/i8.nii.gz");
    REQUIRE_MESSAGE(i8.ok(), i8.error());
    CHECK(std::get<std::vector<std::int16_t>>(i8->samples) == std::vector<std::int16_t>{-128, -1, 0, 127});
    spec.datatype = NIFTI_TYPE_INT32;
    writeNifti(dir + "/i32.nii", spec, bytesOf(std::vector<std::int32_t>{-7, 0, 70000, 16777216}));
    auto i32 = readNifti(dir + "/i32.nii");
    REQUIRE_MESSAGE(i32.ok(), i32.error());
    CHECK(i32->floats() == std::vector<float>{-7.0f, 0.0f, 70000.0f, 16777216.0f});
    spec.datatype = NIFTI_TYPE_UINT32;
    writeNifti(dir + "/u32.nii", spec, bytesOf(std::vector<std::uint32_t>{1, 2, 3, 4000000000u}));
    auto u32 = readNifti(dir + "/u32.nii");
    REQUIRE_MESSAGE(u32.ok(), u32.error());
    CHECK(u32->floats() == std::vector<float>{1.0f, 2.0f, 3.0f, 4e9f});
    spec.datatype = NIFTI_TYPE_FLOAT64;
    writeNifti(dir + "/f64.nii.gz", spec, bytesOf(std::vector<double>{0.1, -0.25, 1e10, -3.0}));
    auto f64 = readNifti(dir + "/f64.nii.gz");
    REQUIRE_MESSAGE(f64.ok(), f64.error());
    CHECK(f64->floats() == std::vector<float>{0.1f, -0.25f, 1e10f, -3.0f});
    // A 4th axis of size 1 is a volume.
    spec.dims = {4, 2, 2, 1, 1};
    spec.datatype = NIFTI_TYPE_UINT8;
    writeNifti(dir + "/t1.nii", spec, {1, 2, 3, 4});
    auto t1 = readNifti(dir + "/t1.nii");
    REQUIRE_MESSAGE(t1.ok(), t1.error());
    CHECK(t1->lattice.dims == glm::ivec3(2, 2, 1));
}

TEST_CASE("io: NIfTI .hdr/.img pair, and its image file missing")
{
    const std::string dir = scratchDir("io_nifti_pair");
    NiftiSpec spec;
    spec.dims = {3, 3, 2, 1};
    spec.datatype = NIFTI_TYPE_UINT16;
    spec.pixdim = glm::dvec3(0.5, 0.25, 4.0);
    spec.niftiType = NIFTI_FTYPE_NIFTI1_2;
    const std::vector<std::uint16_t> v{1, 2, 3, 65535, 0, 7};
    writeNifti(dir + "/p.hdr", spec, bytesOf(v));
    auto p = readNifti(dir + "/p.hdr");
    REQUIRE_MESSAGE(p.ok(), p.error());
    CHECK(std::get<std::vector<std::uint16_t>>(p->samples) == v);
    CHECK(p->lattice.spacing == glm::dvec3(0.5, 0.25, 4.0));
    std::remove((dir + "/p.img").c_str());
    auto missing = readNifti(dir + "/p.hdr");
    REQUIRE_FALSE(missing.ok());
    checkError(missing.error(), {"p.img: no such file"});
}

TEST_CASE("io: NIfTI big-endian data is swapped")
{
    const std::string dir = scratchDir("io_nifti_be");
    const std::vector<std::int16_t> v{-300, 1, 2, 32767};
    NiftiSpec spec;
    spec.dims = {3, 4, 1, 1};
    spec.datatype = NIFTI_TYPE_INT16;
    writeNifti(dir + "/le.nii", spec, bytesOf(v));
    // Rewrite as big-endian: a NIfTI-1 header swapped field by field by nifticlib, then the data.
    auto bytes = readBytes(dir + "/le.nii");
    REQUIRE(bytes.size() >= 352 + 8);
    nifti_1_header hdr;
    std::memcpy(&hdr, bytes.data(), sizeof hdr);
    nifti_swap_as_nifti1(&hdr);
    std::memcpy(bytes.data(), &hdr, sizeof hdr);
    for (std::size_t i = 352; i + 1 < bytes.size(); i += 2)
        std::swap(bytes[i], bytes[i + 1]);
    writeBytes(dir + "/be.nii", bytes);
    auto be = readNifti(dir + "/be.nii");
    REQUIRE_MESSAGE(be.ok(), be.error());
    CHECK(std::get<std::vector<std::int16_t>>(be->samples) == v);
}

TEST_CASE("io: NIfTI scl_slope / scl_inter")
{
    const std::string dir = scratchDir("io_nifti_scl");
    NiftiSpec spec;
    spec.dims = {3, 2, 2, 1};
    spec.datatype = NIFTI_TYPE_INT16;
    const auto data = bytesOf(std::vector<std::int16_t>{-2, 0, 3, 1000});
    spec.slope = 0.5;
    spec.inter = -10.0;
    writeNifti(dir + "/s.nii.gz", spec, data);
    auto s = readNifti(dir + "/s.nii.gz");
    REQUIRE_MESSAGE(s.ok(), s.error());
    REQUIRE(s->type() == VoxelType::Float32);
    CHECK(s->floats() == std::vector<float>{-11.0f, -10.0f, -8.5f, 490.0f});
    CHECK(s->minValue == -11.0f);
    // Identity scaling, or a zero slope (no scaling): the type is kept.
    for (double slope : {1.0, 0.0}) {
        spec.slope = slope;
        spec.inter = slope == 1.0 ? 0.0 : 5.0;
        writeNifti(dir + "/k.nii", spec, data);
        auto k = readNifti(dir + "/k.nii");
        REQUIRE_MESSAGE(k.ok(), k.error());
        CHECK(k->type() == VoxelType::Int16);
        CHECK(std::get<std::vector<std::int16_t>>(k->samples) == std::vector<std::int16_t>{-2, 0, 3, 1000});
    }
    // Intercept only (slope 1): applied.
    spec.slope = 1.0;
    spec.inter = 0.25;
    writeNifti(dir + "/i.nii", spec, data);
    auto i = readNifti(dir + "/i.nii");
    REQUIRE_MESSAGE(i.ok(), i.error());
    CHECK(i->floats() == std::vector<float>{-1.75f, 0.25f, 3.25f, 1000.25f});
}

TEST_CASE("io: mricron's ch2.nii.gz")
{
    const std::string path = "/usr/share/mricron/templates/ch2.nii.gz";
    struct stat st;
    if (::stat(path.c_str(), &st) != 0) {
        MESSAGE("SKIPPED: " << path << " not installed (Debian package mricron-data)");
        return;
    }
    auto vol = readVolume(path);
    REQUIRE_MESSAGE(vol.ok(), vol.error());
    CHECK(vol->lattice.dims == glm::ivec3(181, 217, 181));
    CHECK(vol->type() == VoxelType::UInt8);
    CHECK(vol->lattice.spacing == glm::dvec3(1.0));
    CHECK(vol->boxMin == glm::dvec3(0.0));
    CHECK(vol->boxMax == glm::dvec3(180.0, 216.0, 180.0));
    CHECK(vol->maxValue > vol->minValue);
}

// ----------------------------------------------------------------------------------------------
// Malformed input

TEST_CASE("io: files that are not there, not files, empty, or of unknown kind")
{
    const std::string dir = scratchDir("io_paths");
    checkFails(readVolume(dir + "/missing.nrrd"), {"missing.nrrd: no such file"});
    checkFails(readVolume(dir + "/missing.nii.gz"), {"missing.nii.gz: no such file"});
    checkFails(readRaw(dir + "/missing.raw", RawLayout{}), {"missing.raw: no such file"});
    ::mkdir((dir + "/d.nrrd").c_str(), 0755);
    ::mkdir((dir + "/d.nii").c_str(), 0755);
    checkFails(readVolume(dir + "/d.nrrd"), {"d.nrrd: is a directory"});
    checkFails(readVolume(dir + "/d.nii"), {"d.nii: is a directory"});
    for (const char* name : {"/e.nrrd", "/e.nhdr", "/e.nii", "/e.nii.gz"}) {
        writeBytes(dir + name, {});
        checkFails(readVolume(dir + name), {name + 1, "empty file"});
    }
    writeText(dir + "/v.vtk", "# vtk DataFile Version 3.0\n");
    checkFails(readVolume(dir + "/v.vtk"), {"v.vtk: ", "unknown volume file extension", ".nrrd", ".nhdr", ".nii", ".nii.gz"});
    writeText(dir + "/text.nrrd", "1 2 3\n4 5 6\n");
    checkFails(readNrrd(dir + "/text.nrrd"), {"text.nrrd: not a NRRD file"});
    writeText(dir + "/junk.nrrd", "hello world\n");
    checkFails(readNrrd(dir + "/junk.nrrd"), {"junk.nrrd: ", "hello world"});
    writeText(dir + "/junk.nii", std::string(400, 'x'));
    checkFails(readNifti(dir + "/junk.nii"), {"junk.nii: not a NIfTI file"});
    writeText(dir + "/short.nii", "abc");
    checkFails(readNifti(dir + "/short.nii"), {"short.nii: not a NIfTI file"});
}

TEST_CASE("io: malformed NRRD headers and data")
{
    const std::string dir = scratchDir("io_nrrd_bad");
    auto nrrd = [&](const std::string& name, const std::string& fields, const std::vector<unsigned char>& payload) {
        writeText(dir + "/" + name, "NRRD0004\n" + fields + "\n", payload);
        return readNrrd(dir + "/" + name);
    };
    checkFails(nrrd("t.nrrd", "type: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n", {1, 2, 3}),
               {"t.nrrd: truncated data (expected 64 bytes, found 3)"});
    // Refused before Teem sees them (its parsers leak on these; found by fuzz_nrrd).
    checkFails(nrrd("k.nrrd", "type: uchar\nkinds: space space space\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n", {1}),
               {"k.nrrd: the field 'kinds' comes before 'dimension'"});
    checkFails(nrrd("df.nrrd", "data file: LIST\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n", {1}),
               {"df.nrrd: the field 'data file' comes before 'dimension'"});
    writeText(dir + "/magic.nrrd", "NRRD0004pi\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\n", {1});
    checkFails(readNrrd(dir + "/magic.nrrd"), {"magic.nrrd: not a NRRD file (it starts 'NRRD0004pi'"});
    checkFails(nrrd("d2.nrrd", "type: uchar\ndimension: 2\nsizes: 4 4\nencoding: raw\n", std::vector<unsigned char>(16)),
               {"d2.nrrd: 2-D data"});
    checkFails(nrrd("d4.nrrd", "type: uchar\ndimension: 4\nsizes: 3 4 4 4\nencoding: raw\n", std::vector<unsigned char>(192)),
               {"d4.nrrd: 4-D data", "vector"});
    checkFails(nrrd("z.nrrd", "type: uchar\ndimension: 3\nsizes: 4 0 4\nencoding: raw\n", {1}), {"z.nrrd: ", "size is zero"});
    checkFails(nrrd("cx.nrrd", "type: complex\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n", std::vector<unsigned char>(8)),
               {"cx.nrrd: ", "type", "complex"});
    checkFails(nrrd("ll.nrrd", "type: long long\ndimension: 3\nsizes: 1 1 1\nendian: little\nencoding: raw\n",
                    std::vector<unsigned char>(8)),
               {"ll.nrrd: unsupported voxel type", "long long"});
    checkFails(nrrd("blk.nrrd", "type: block\nblock size: 3\ndimension: 3\nsizes: 1 1 1\nendian: little\nencoding: raw\n", {1, 2, 3}),
               {"blk.nrrd: unsupported voxel type block"});
    checkFails(nrrd("noend.nrrd", "type: short\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n", {1, 2}),
               {"noend.nrrd: ", "endian"});
    checkFails(nrrd("sp.nrrd", "type: uchar\ndimension: 3\nsizes: 1 1 1\nspacings: 1 0 1\nencoding: raw\n", {1}),
               {"sp.nrrd: ", "spacing (0) invalid"}); // Teem's own check
    checkFails(nrrd("sp2.nrrd", "type: uchar\ndimension: 3\nsizes: 1 1 1\nspacings: 1 1 inf\nencoding: raw\n", {1}),
               {"sp2.nrrd: ", "spacing"});
    checkFails(nrrd("hex.nrrd", "type: uchar\ndimension: 3\nsizes: 4 1 1\nencoding: hex\n", {'a', 'b'}),
               {"hex.nrrd: truncated data"});
    // Absurd sizes: refused from the header alone, at once.
    double t = seconds([&] {
        checkFails(nrrd("huge.nrrd", "type: uchar\ndimension: 3\nsizes: 100000 100000 100000\nencoding: raw\n", {1, 2, 3}),
                   {"huge.nrrd: dimensions 100000x100000x100000 exceed the limit of 65536 samples per axis"});
        checkFails(nrrd("huge2.nrrd", "type: uchar\ndimension: 3\nsizes: 2 2 99999999999999999999999\nencoding: raw\n", {1}),
                   {"huge2.nrrd: ", "exceed"});
        checkFails(nrrd("many.nrrd", "type: uchar\ndimension: 3\nsizes: 4096 4096 4096\nencoding: raw\n", {1}),
                   {"many.nrrd: ", "exceed the limit of 1073741824 samples"});
        checkFails(nrrd("wide.nrrd", "type: double\ndimension: 3\nsizes: 1024 1024 1024\nendian: little\nencoding: raw\n", {1}),
                   {"wide.nrrd: ", "bytes of data) exceed the limit of 4294967296 bytes"});
        // Within the limits, but the data is not there: refused before Teem allocates 1 GiB.
        checkFails(nrrd("gig.nrrd", "type: uchar\ndimension: 3\nsizes: 1024 1024 1024\nencoding: raw\n", {1, 2, 3}),
                   {"gig.nrrd: truncated data (expected 1073741824 bytes, found 3)"});
        checkFails(nrrd("giggz.nrrd", "type: uchar\ndimension: 3\nsizes: 1024 1024 1024\nencoding: gzip\n",
                        std::vector<unsigned char>(1000, 0)),
                   {"giggz.nrrd: truncated data (expected 1073741824 bytes; a gzip stream of 1000 bytes cannot hold them)"});
    });
    CHECK(t < 1.0);
}

// The descriptors this process has open.
std::size_t openFileCount()
{
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator("/proc/self/fd"))
        ++n;
    return n;
}

TEST_CASE("io: Teem failing after a header it has read: one error, every file closed once")
{
    // Teem reads the whole header and opens the data before it checks the header as a whole; a
    // failure there (a "block size" on a scalar type) once closed an attached file twice (found
    // by fuzz_nrrd: an abort in glibc).
    const std::string dir = scratchDir("io_nrrd_late");
    const std::string fields = "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 2 2 1\nendian: little\nblocksize: 2\n";
    const std::vector<unsigned char> eight{1, 2, 3, 4, 5, 6, 7, 8};
    writeText(dir + "/raw.nrrd", fields + "encoding: raw\n\n", eight);
    writeText(dir + "/gz.nrrd", fields + "encoding: gzip\n\n", eight);
    writeText(dir + "/bz.nrrd", fields + "encoding: bzip2\n\n", eight);
    writeText(dir + "/ascii.nrrd", fields + "encoding: ascii\n\n1 2 3 4\n");
    writeText(dir + "/det.nhdr", fields + "encoding: raw\ndata file: det.raw\n");
    writeBytes(dir + "/det.raw", eight);
    const std::size_t before = openFileCount();
    for (int round = 0; round < 20; ++round)
        for (const char* name : {"raw.nrrd", "gz.nrrd", "bz.nrrd", "ascii.nrrd", "det.nhdr"})
            checkFails(readNrrd(dir + "/" + name), {name, ": type is unsigned short (not block) but blockSize is 2"});
    CHECK(openFileCount() == before);

    // Data file errors after the header: a detached file shorter than its line or byte skip.
    writeText(dir + "/ls.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 1\nencoding: raw\nline skip: 5\n"
                                "data file: det.raw\n");
    writeText(dir + "/bs.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 1\nencoding: raw\nbyte skip: 50\n"
                                "data file: det.raw\n");
    writeText(dir + "/ok.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: det.raw\n");
    // Data that Teem's decoders refuse, in detached files; "byte skip: -1" (the last bytes of the
    // file) with a file shorter than the data, and with an encoding it cannot apply to.
    writeText(dir + "/bad.hex", "zz");
    writeText(dir + "/bad.txt", "1 x 3 4\n");
    writeText(dir + "/hex.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: hex\ndata file: bad.hex\n");
    writeText(dir + "/asc.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 1\nencoding: ascii\ndata file: bad.txt\n");
    writeText(dir + "/back.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: raw\nbyte skip: -1\n"
                                  "data file: det.raw\n");
    writeText(dir + "/backhex.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: hex\nbyte skip: -1\n"
                                     "data file: bad.hex\n");
    for (int round = 0; round < 20; ++round) {
        checkFails(readNrrd(dir + "/hex.nhdr"), {"hex.nhdr: ", "hex"});
        checkFails(readNrrd(dir + "/asc.nhdr"), {"asc.nhdr: ", "element 2 of 4"});
        checkFails(readNrrd(dir + "/back.nhdr"), {"back.nhdr: truncated data (byte skip -1 needs 64 bytes at the end of 'det.raw', which holds 8)"});
        checkFails(readNrrd(dir + "/backhex.nhdr"), {"backhex.nhdr: a negative byte skip", "needs raw encoding, not hex"});
    }
    CHECK(openFileCount() == before);
    for (int round = 0; round < 20; ++round) {
        checkFails(readNrrd(dir + "/ls.nhdr"), {"ls.nhdr: the data file 'det.raw' ends at line 1 of the 5 it should skip"});
        checkFails(readNrrd(dir + "/bs.nhdr"), {"bs.nhdr: ", "truncated data"});
        auto ok = readNrrd(dir + "/ok.nhdr");
        REQUIRE_MESSAGE(ok.ok(), ok.error());
        CHECK(std::get<std::vector<std::uint8_t>>(ok->samples) == eight);
    }
    CHECK(openFileCount() == before);

    // Line skips that the data files do hold (a CR-only line end counted as Teem does), one data
    // file and several (a LIST, a template), and one of several that is short.
    writeText(dir + "/lines.raw", "skip me\rand me\n", eight);
    writeText(dir + "/lines1.raw", "one\n", {1, 2, 3, 4});
    writeText(dir + "/lines2.raw", "two\n", {5, 6, 7, 8});
    writeText(dir + "/short2.raw", "", {5, 6, 7, 8});
    const std::string skip2 = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\nline skip: 2\n";
    const std::string skip1 = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\nline skip: 1\n";
    writeText(dir + "/ls2.nhdr", skip2 + "data file: lines.raw\n");
    writeText(dir + "/list.nhdr", skip1 + "data file: LIST\nlines1.raw\nlines2.raw\n");
    writeText(dir + "/tmpl.nhdr", skip1 + "data file: lines%d.raw 1 2 1\n");
    writeText(dir + "/listshort.nhdr", skip1 + "data file: LIST\nlines1.raw\nshort2.raw\n");
    for (const char* name : {"ls2.nhdr", "list.nhdr", "tmpl.nhdr"}) {
        INFO(name);
        auto v = readNrrd(dir + "/" + name);
        REQUIRE_MESSAGE(v.ok(), v.error());
        CHECK(std::get<std::vector<std::uint8_t>>(v->samples) == eight);
    }
    writeText(dir + "/list0.nhdr", skip1 + "data file: LIST 3\n");
    checkFails(readNrrd(dir + "/list0.nhdr"), {"list0.nhdr: the header names 0 data files for a last axis of 2 slices"});
    writeText(dir + "/list3.nhdr", skip1 + "data file: LIST 2\nlines1.raw\nlines2.raw\nlines1.raw\n");
    checkFails(readNrrd(dir + "/list3.nhdr"), {"list3.nhdr: the header names 3 data files for 2 pieces of dimension 2"});
    writeText(dir + "/many.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 512 512\nencoding: raw\n"
                                  "data file: row%d.raw 1 262144 1 1\n");
    const double t = seconds([&] { checkFails(readNrrd(dir + "/many.nhdr"), {"many.nhdr: 262144 data files exceed the limit of 65536"}); });
    CHECK(t < 1.0);
    checkFails(readNrrd(dir + "/listshort.nhdr"), {"listshort.nhdr: the data file 'short2.raw' ends at line 1 of the 1 it should skip"});
    CHECK(openFileCount() == before);
}

TEST_CASE("io: NRRD headers Teem cannot be trusted with are refused first: one line, nothing leaked")
{
    // Each once leaked memory, crashed or read standard input inside Teem (fuzz_nrrd finds the
    // leaks under LeakSanitizer; here the message is checked, and the sanitizer build checks the rest).
    const std::string dir = scratchDir("io_nrrd_screen");
    auto nrrd = [&](const std::string& name, const std::string& fields) {
        writeText(dir + "/" + name, "NRRD0004\n" + fields + "\n", {1, 2, 3, 4});
        return readNrrd(dir + "/" + name);
    };
    const std::string geom = "type: uchar\ndimension: 3\nsizes: 2 2 1\nencoding: raw\n";
    // Fields as Teem identifies them: any case, either spelling.
    checkFails(nrrd("case.nrrd", "type: uchar\nData File: LIST\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n"),
               {"case.nrrd: the field 'Data File' comes before 'dimension'"});
    checkFails(nrrd("case2.nrrd", "type: uchar\nCENTERINGS: cell cell cell\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n"),
               {"case2.nrrd: the field 'CENTERINGS' comes before 'dimension'"});
    // Lines are read to a bound, not to the end of whatever file it is.
    writeText(dir + "/long.nrrd", std::string(17u << 20, 'x'));
    checkFails(readNrrd(dir + "/long.nrrd"), {"long.nrrd: not a NRRD file (its first line is longer than 16 MiB)"});
    writeText(dir + "/longh.nrrd", "NRRD0004\n" + geom + "# " + std::string(17u << 20, 'x'));
    checkFails(readNrrd(dir + "/longh.nrrd"), {"longh.nrrd: the header is longer than 16 MiB"});
    // A NUL inside a header line.
    writeText(dir + "/nul.nrrd", std::string("NRRD0004\ndata \0file: LIST\n", 26) + geom + "\n", {1, 2, 3, 4});
    checkFails(readNrrd(dir + "/nul.nrrd"), {"nul.nrrd: line 2 of the header holds a NUL byte"});
    // Unclosed quotes.
    checkFails(nrrd("q1.nrrd", geom + "labels: \"x\" \"y\" \"z\n"), {"q1.nrrd: a quoted string in 'labels' is not closed"});
    checkFails(nrrd("q2.nrrd", geom + "Units: \"mm\" \"m\\\"\n"), {"q2.nrrd: a quoted string in 'Units' is not closed"});
    checkFails(nrrd("q3.nrrd", "type: uchar\ndimension: 3\nspace dimension: 3\nspace units: \"a\" \"b\" \"c\" \"d\n"
                               "sizes: 2 2 1\nencoding: raw\n"),
               {"q3.nrrd: a quoted string in 'space units' is not closed"});
    checkFails(nrrd("q4.nrrd", "type: uchar\ndimension: 3\nspace dimension: 2\nspace units: \"a\" \"b\" \"c\"\n"
                               "sizes: 2 2 1\nencoding: raw\n"),
               {"q4.nrrd: 'space units' holds 3 strings for a space of 2 dimensions"});
    checkFails(nrrd("q5.nrrd", "type: uchar\ndimension: 3\nspace: RAS\nSpace Units: \"a\" \"b\" \"c\" \"d\"\n"
                               "sizes: 2 2 1\nencoding: raw\n"),
               {"q5.nrrd: 'Space Units' holds 4 strings for a space of 3 dimensions"});
    // Closed ones (an escaped quote inside) are Teem's to read.
    writeText(dir + "/lab.nrrd", "NRRD0004\n" + geom + "labels: \"x\" \"y \\\"quoted\\\"\" \"z\"\n\n", {1, 2, 3, 4});
    auto lab = readNrrd(dir + "/lab.nrrd");
    CHECK_MESSAGE(lab.ok(), lab.error());
    // Data that is not a file: a device (endless), a directory.
    checkFails(nrrd("dev.nhdr", geom + "line skip: 1\ndata file: /dev/zero\n"),
               {"dev.nhdr: the data file '/dev/zero' is not a regular file"});
    checkFails(nrrd("dir.nhdr", geom + "data file: .\n"), {"dir.nhdr: the data file '.' is not a regular file"});
    // Standard input, and templates sprintf would misread.
    checkFails(nrrd("stdin.nhdr", geom + "data file: -\n"), {"stdin.nhdr: data from standard input"});
    checkFails(nrrd("list-.nhdr", geom + "data file: LIST\n-\n"), {"list-.nhdr: data from standard input"});
    checkFails(nrrd("fmt.nhdr", geom + "data file: a%d%s 1 1 1\n"), {"fmt.nhdr: the data file template 'a%d%s' must hold one"});
    checkFails(nrrd("fmt2.nhdr", geom + "data file: a%d%d 1 1 1\n"), {"fmt2.nhdr: the data file template"});
    checkFails(nrrd("fmt3.nhdr", geom + "data file: a%999d 1 1 1\n"), {"fmt3.nhdr: the data file template"});
    // A single detached file before "dimension" is valid NRRD; a template with "%%" and a
    // zero-padded width names its files as printf would.
    writeText(dir + "/one.raw", "", {1, 2, 3, 4});
    writeText(dir + "/early.nhdr", "NRRD0004\ndata file: one.raw\n" + geom);
    auto early = readNrrd(dir + "/early.nhdr");
    REQUIRE_MESSAGE(early.ok(), early.error());
    CHECK(std::get<std::vector<std::uint8_t>>(early->samples) == std::vector<std::uint8_t>{1, 2, 3, 4});
    writeText(dir + "/p%-007.raw", "", {1, 2, 3, 4});
    writeText(dir + "/pct.nhdr", "NRRD0004\n" + geom + "data file: p%%%04d.raw -7 -7 1\n");
    auto pct = readNrrd(dir + "/pct.nhdr");
    REQUIRE_MESSAGE(pct.ok(), pct.error());
    CHECK(std::get<std::vector<std::uint8_t>>(pct->samples) == std::vector<std::uint8_t>{1, 2, 3, 4});
}

TEST_CASE("io: corrupt and truncated gzip in NRRD and NIfTI")
{
    const std::string dir = scratchDir("io_gzip_bad");
    auto ml = synthMarschnerLobb(Grid::CC, 24);
    REQUIRE(ml.ok());
    const std::string good = dir + "/good.nrrd";
    REQUIRE(writeNrrd(*ml, good, true).ok());
    const auto bytes = readBytes(good);
    const std::size_t start = nrrdHeader(good).size() + 2;
    REQUIRE(bytes.size() > start + 1000);
    const std::size_t payload = bytes.size() - start;
    struct Damage
    {
        const char* what;
        std::size_t at; // offset into the gzip stream
    };
    for (Damage d : {Damage{"magic", 0}, Damage{"method", 2}, Damage{"early", 40}, Damage{"middle", payload / 2},
                     Damage{"late", payload - 30}, Damage{"crc", payload - 7}, Damage{"isize", payload - 2}})
        for (int mask : {0x01, 0xff}) {
            CAPTURE(d.what);
            CAPTURE(mask);
            auto broken = bytes;
            broken[start + d.at] = static_cast<unsigned char>(broken[start + d.at] ^ mask);
            writeBytes(dir + "/bad.nrrd", broken);
            auto r = readNrrd(dir + "/bad.nrrd");
            REQUIRE_FALSE(r.ok());
            checkError(r.error(), {"bad.nrrd: "});
            CHECK((r.error().find("gzip") != std::string::npos || r.error().find("truncated") != std::string::npos));
        }
    for (std::size_t keep : {std::size_t(5), payload / 2, payload - 4}) {
        CAPTURE(keep);
        writeBytes(dir + "/cut.nrrd", std::vector<unsigned char>(bytes.begin(), bytes.begin() + std::ptrdiff_t(start + keep)));
        checkFails(readNrrd(dir + "/cut.nrrd"), {"cut.nrrd: ", "truncated"});
    }

    // .nii.gz: written by nifticlib, then damaged.
    NiftiSpec spec;
    spec.dims = {3, ml->lattice.dims.x, ml->lattice.dims.y, ml->lattice.dims.z};
    spec.datatype = NIFTI_TYPE_FLOAT32;
    writeNifti(dir + "/good.nii.gz", spec,
               std::vector<unsigned char>(static_cast<const unsigned char*>(ml->bytes()),
                                          static_cast<const unsigned char*>(ml->bytes()) + ml->byteSize()));
    REQUIRE(readNifti(dir + "/good.nii.gz").ok());
    const auto nii = readBytes(dir + "/good.nii.gz");
    for (std::size_t at : {nii.size() / 2, nii.size() * 3 / 4, nii.size() - 30, nii.size() - 6, nii.size() - 1}) {
        CAPTURE(at);
        auto broken = nii;
        broken[at] = static_cast<unsigned char>(broken[at] ^ 0x5a);
        writeBytes(dir + "/bad.nii.gz", broken);
        auto r = readNifti(dir + "/bad.nii.gz");
        REQUIRE_FALSE(r.ok());
        checkError(r.error(), {"bad.nii.gz: "});
        CHECK((r.error().find("gzip") != std::string::npos || r.error().find("truncated") != std::string::npos));
    }
    writeBytes(dir + "/cut.nii.gz", std::vector<unsigned char>(nii.begin(), nii.begin() + std::ptrdiff_t(nii.size() / 2)));
    const std::string cut = "cut.nii.gz: truncated data (expected " + std::to_string(ml->byteSize()) + " bytes, found ";
    checkFails(readNifti(dir + "/cut.nii.gz"), {cut.c_str()});
    writeBytes(dir + "/cut2.nii.gz", std::vector<unsigned char>(nii.begin(), nii.end() - 4));
    checkFails(readNifti(dir + "/cut2.nii.gz"), {"cut2.nii.gz: truncated gzip stream"});
}

TEST_CASE("io: bzip2 NRRD data: read to the end of the stream, byte skip, corrupt and truncated streams refused")
{
    const std::string dir = scratchDir("io_bzip2");
    std::vector<unsigned char> samples;
    for (int i = 0; i < 4000; ++i)
        samples.push_back(static_cast<unsigned char>(i * 7 % 251));
    auto bzip2 = [](const std::vector<unsigned char>& in) {
        std::vector<unsigned char> out(in.size() + in.size() / 50 + 700);
        auto n = unsigned(out.size());
        REQUIRE(BZ2_bzBuffToBuffCompress(reinterpret_cast<char*>(out.data()), &n,
                                         const_cast<char*>(reinterpret_cast<const char*>(in.data())), unsigned(in.size()),
                                         9, 0, 0) == BZ_OK);
        out.resize(n);
        return out;
    };
    const std::string fields = "type: uchar\ndimension: 3\nsizes: 20 10 20\nencoding: bzip2\n";
    writeText(dir + "/ok.nrrd", "NRRD0004\n" + fields + "\n", bzip2(samples));
    auto v = readNrrd(dir + "/ok.nrrd");
    REQUIRE_MESSAGE(v.ok(), v.error());
    CHECK(std::get<std::vector<std::uint8_t>>(v->samples) == samples);

    std::vector<unsigned char> skipped{'a', 'b', 'c'};
    skipped.insert(skipped.end(), samples.begin(), samples.end());
    writeText(dir + "/skip.nrrd", "NRRD0004\n" + fields + "byte skip: 3\n\n", bzip2(skipped));
    v = readNrrd(dir + "/skip.nrrd");
    REQUIRE_MESSAGE(v.ok(), v.error());
    CHECK(std::get<std::vector<std::uint8_t>>(v->samples) == samples);

    const auto stream = bzip2(samples);
    auto corrupt = stream;
    corrupt[corrupt.size() / 2] ^= 0xff;
    writeText(dir + "/corrupt.nrrd", "NRRD0004\n" + fields + "\n", corrupt);
    checkFails(readNrrd(dir + "/corrupt.nrrd"), {"corrupt.nrrd: corrupt bzip2 data"});
    writeText(dir + "/cut.nrrd", "NRRD0004\n" + fields + "\n", {stream.begin(), stream.begin() + long(stream.size() / 2)});
    checkFails(readNrrd(dir + "/cut.nrrd"), {"cut.nrrd: "});
    // A header claiming far more than a few bytes of stream hold: refused before allocating.
    writeText(dir + "/claim.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4096 4096 16\nencoding: bzip2\n\n",
              bzip2({1, 2, 3}));
    checkFails(readNrrd(dir + "/claim.nrrd"), {"claim.nrrd: truncated data (expected 268435456 bytes, found 3)"});
}

TEST_CASE("io: malformed NIfTI: truncated, unsupported types, 4-D, spacing, absurd dimensions")
{
    const std::string dir = scratchDir("io_nifti_bad");
    NiftiSpec spec;
    spec.dims = {3, 20, 20, 20};
    spec.datatype = NIFTI_TYPE_INT16;
    writeNifti(dir + "/v.nii", spec, std::vector<unsigned char>(16000));
    const auto v = readBytes(dir + "/v.nii");
    REQUIRE(v.size() == 352 + 16000);
    writeBytes(dir + "/t.nii", std::vector<unsigned char>(v.begin(), v.begin() + 352 + 1000));
    checkFails(readNifti(dir + "/t.nii"), {"t.nii: truncated data (expected 16000 bytes, found 1000)"});

    spec.dims = {3, 2, 2, 2};
    spec.datatype = NIFTI_TYPE_RGB24;
    writeNifti(dir + "/rgb.nii", spec, std::vector<unsigned char>(24));
    checkFails(readNifti(dir + "/rgb.nii"), {"rgb.nii: unsupported voxel type RGB24"});
    spec.datatype = NIFTI_TYPE_COMPLEX64;
    writeNifti(dir + "/cx.nii.gz", spec, std::vector<unsigned char>(64));
    checkFails(readNifti(dir + "/cx.nii.gz"), {"cx.nii.gz: unsupported voxel type COMPLEX64"});
    spec.datatype = NIFTI_TYPE_INT64;
    writeNifti(dir + "/i64.nii", spec, std::vector<unsigned char>(64));
    checkFails(readNifti(dir + "/i64.nii"), {"i64.nii: unsupported voxel type INT64"});
    spec.datatype = NIFTI_TYPE_UINT8;
    spec.dims = {4, 2, 2, 2, 3};
    writeNifti(dir + "/ts.nii", spec, std::vector<unsigned char>(24));
    checkFails(readNifti(dir + "/ts.nii"), {"ts.nii: 4-D data with 3 samples along axis 4"});
    spec.dims = {2, 4, 4};
    writeNifti(dir + "/2d.nii", spec, std::vector<unsigned char>(16));
    checkFails(readNifti(dir + "/2d.nii"), {"2d.nii: 2-D image"});
    spec.dims = {3, 2, 2, 2};
    spec.pixdim = glm::dvec3(1.0, 0.0, 1.0);
    writeNifti(dir + "/sp.nii", spec, std::vector<unsigned char>(8));
    checkFails(readNifti(dir + "/sp.nii"), {"sp.nii: invalid voxel spacing (pixdim) 0 along y"});
    spec.pixdim = glm::dvec3(1.0, 1.0, std::nan(""));
    writeNifti(dir + "/sp2.nii", spec, std::vector<unsigned char>(8));
    checkFails(readNifti(dir + "/sp2.nii"), {"sp2.nii: invalid voxel spacing (pixdim) nan along z"});
    spec.pixdim = glm::dvec3(1.0);
    spec.slope = std::nan("");
    writeNifti(dir + "/scl.nii", spec, std::vector<unsigned char>(8));
    // nifticlib itself turns a non-finite slope into 0 (no scaling) on reading; either way no NaNs.
    auto scl = readNifti(dir + "/scl.nii");
    if (scl.ok())
        CHECK(scl->type() == VoxelType::UInt8);
    else
        checkError(scl.error(), {"scl_slope"});

    // Headers claiming huge volumes (patched dims): refused at once, from the header.
    spec.slope = 0.0;
    writeNifti(dir + "/small.nii", spec, std::vector<unsigned char>(8));
    auto patch1 = [&](const std::string& name, std::int16_t nx, std::int16_t ny, std::int16_t nz) {
        auto b = readBytes(dir + "/small.nii");
        std::memcpy(&b[42], &nx, 2); // NIfTI-1 dim[1..3]: shorts at byte 42
        std::memcpy(&b[44], &ny, 2);
        std::memcpy(&b[46], &nz, 2);
        writeBytes(dir + "/" + name, b);
        return readNifti(dir + "/" + name);
    };
    double t = seconds([&] {
        checkFails(patch1("huge.nii", 32767, 32767, 32767), {"huge.nii: ", "exceed the limit of 1073741824 samples"});
        checkFails(patch1("gig.nii", 1024, 1024, 1024), {"gig.nii: truncated data (expected 1073741824 bytes, found 8)"});
        checkFails(patch1("zero.nii", 2, 0, 2), {"zero.nii: "});
    });
    CHECK(t < 1.0);
    spec.niftiType = NIFTI_FTYPE_NIFTI2_1;
    writeNifti(dir + "/small2.nii", spec, std::vector<unsigned char>(8));
    {
        auto b = readBytes(dir + "/small2.nii");
        REQUIRE(b.size() == 544 + 8);
        const std::int64_t big = 100000;
        for (int a = 1; a <= 3; ++a)
            std::memcpy(&b[16 + 8 * std::size_t(a)], &big, 8); // NIfTI-2 dim[]: int64 at byte 16
        writeBytes(dir + "/huge2.nii", b);
        t = seconds([&] {
            checkFails(readNifti(dir + "/huge2.nii"), {"huge2.nii: ", "exceed the limit of 65536 samples per axis"});
        });
        CHECK(t < 1.0);
    }
    // An extension claiming 900 MB before a vox_offset of 1 GB, in files of a few hundred bytes
    // (nifticlib would allocate the claim before reading it; found by fuzz_volume).
    auto extClaim = [&](const std::string& from, const std::string& name, std::size_t voxAt, bool nifti2) {
        auto b = readBytes(dir + "/" + from);
        const std::size_t hsize = nifti2 ? 540 : 348;
        if (nifti2) {
            const std::int64_t vox = 1000000000;
            std::memcpy(&b[voxAt], &vox, 8);
        } else {
            const float vox = 1e9f;
            std::memcpy(&b[voxAt], &vox, 4);
        }
        b.resize(hsize + 4 + 16);
        b[hsize] = 1; // the extender: extensions follow
        const std::int32_t esize = 900000000, ecode = 4;
        std::memcpy(&b[hsize + 4], &esize, 4);
        std::memcpy(&b[hsize + 8], &ecode, 4);
        writeBytes(dir + "/" + name, b);
        return readNifti(dir + "/" + name);
    };
    t = seconds([&] {
        checkFails(extClaim("small.nii", "ext1.nii", 108, false),
                   {"ext1.nii: truncated file (its data starts at vox_offset 1000000000, but it ends after 368 bytes)"});
        checkFails(extClaim("small2.nii", "ext2.nii", 168, true),
                   {"ext2.nii: truncated file (its data starts at vox_offset 1000000000, but it ends after 560 bytes)"});
    });
    CHECK(t < 1.0);
    // .nii.gz claiming 1 GiB in a stream of a few hundred bytes.
    spec.niftiType = NIFTI_FTYPE_NIFTI1_1;
    writeNifti(dir + "/small.nii.gz", spec, std::vector<unsigned char>(8));
    {
        // Re-compress a patched header with nifticlib's own writer: write 1024^3 dims via the header
        // of small.nii and gzip it with znzlib.
        auto b = readBytes(dir + "/small.nii");
        const std::int16_t n = 1024;
        for (std::size_t at : {std::size_t(42), std::size_t(44), std::size_t(46)})
            std::memcpy(&b[at], &n, 2);
        znzFile z = znzopen((dir + "/giggz.nii.gz").c_str(), "wb", 1);
        REQUIRE(!znz_isnull(z));
        REQUIRE(znzwrite(b.data(), 1, b.size(), z) == b.size());
        znzclose(z);
        t = seconds([&] {
            checkFails(readNifti(dir + "/giggz.nii.gz"), {"giggz.nii.gz: truncated data (expected 1073741824 bytes; "
                                                          "a gzip stream of "});
        });
        CHECK(t < 1.0);
    }
}

TEST_CASE("io: writeNrrd refuses what it cannot write and never leaves a partial file")
{
    const std::string dir = scratchDir("io_write");
    const Volume vol = patterned(ccLattice({3, 3, 3}, glm::dvec3(1.0), glm::dvec3(0.0)), VoxelType::UInt8);
    checkFails(writeNrrd(vol, dir + "/v.nii"), {"v.nii: ", ".nrrd"});
    checkFails(writeNrrd(vol, dir + "/v.nhdr"), {"v.nhdr: ", ".nrrd"});
    ::mkdir((dir + "/d.nrrd").c_str(), 0755);
    checkFails(writeNrrd(vol, dir + "/d.nrrd"), {"d.nrrd", "directory"});
    checkFails(writeNrrd(vol, dir + "/no/such/dir/v.nrrd"), {"v.nrrd"});
    // An inconsistent volume is refused, and an existing file stays as it was.
    const std::string path = dir + "/keep.nrrd";
    REQUIRE(writeNrrd(vol, path).ok());
    const auto before = readBytes(path);
    Volume bad = vol;
    bad.lattice.dims = {4, 3, 3};
    checkFails(writeNrrd(bad, path), {"keep.nrrd: ", "27 samples"});
    bad = vol;
    bad.lattice.spacing = glm::dvec3(1.0, 0.0, 1.0);
    checkFails(writeNrrd(bad, path), {"keep.nrrd: ", "spacing"});
    bad = vol;
    bad.boxMin = glm::dvec3(5.0);
    checkFails(writeNrrd(bad, path), {"keep.nrrd: ", "box"});
    CHECK(readBytes(path) == before);
    // No temporary left behind.
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(dir))
        names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    CHECK(names == std::vector<std::string>{"d.nrrd", "keep.nrrd"});
}
