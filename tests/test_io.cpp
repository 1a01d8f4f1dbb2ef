// test_io.cpp - volume files (engine/io/volume_io.hpp): round trips through every reader and the NRRD
// writer for each voxel type, CC and BCC; geometry (spacing, origin, box); missing files and error
// codes. Malformed input: test_io_malformed.cpp. NIfTI test files are written with nifticlib itself.
#include "io_support.hpp"

using namespace bccray;
using namespace bccray::io_test;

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
    checkFails(readRaw(path, layout), ErrorCode::io_error, {"v.raw: ", "truncated data (expected 200 bytes, found 100)"});
    layout.type = VoxelType::UInt8;
    layout.dims = {5, 5, 2};
    checkFails(readRaw(path, layout), ErrorCode::io_error, {"v.raw: ", "holds 100 bytes", "needs 50"});
    layout.dims = {10, 0, 1};
    checkFails(readRaw(path, layout), ErrorCode::invalid_argument, {"invalid dimensions 10x0x1"});
    layout.dims = {10, -3, 1};
    checkFails(readRaw(path, layout), ErrorCode::invalid_argument, {"invalid dimensions 10x-3x1"});
    layout.dims = {100000, 100000, 100000};
    const double t = seconds([&] { checkFails(readRaw(path, layout), ErrorCode::invalid_argument,
                                              {"exceed the limit of 65536 samples per axis"}); });
    CHECK(t < 1.0);
    layout.dims = {2048, 2048, 2048};
    checkFails(readRaw(path, layout), ErrorCode::invalid_argument, {"exceed the limit of 1073741824 samples"});
    layout.dims = {1024, 1024, 1024};
    layout.type = VoxelType::Float32; // 2^30 samples is allowed; the file is short
    checkFails(readRaw(path, layout), ErrorCode::io_error, {"truncated data (expected 4294967296 bytes, found 100)"});
    layout.dims = {10, 10, 1};
    layout.type = VoxelType::UInt8;
    for (double bad : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
        layout.spacing = glm::dvec3(1.0, bad, 1.0);
        CAPTURE(bad);
        checkFails(readRaw(path, layout), ErrorCode::invalid_argument, {"v.raw: ", "spacing"});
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
    checkFails(readVolume(dir + "/missing.nrrd"), ErrorCode::io_error, {"missing.nrrd: no such file"});
    checkFails(readVolume(dir + "/missing.nii.gz"), ErrorCode::io_error, {"missing.nii.gz: no such file"});
    checkFails(readRaw(dir + "/missing.raw", RawLayout{}), ErrorCode::io_error, {"missing.raw: no such file"});
    ::mkdir((dir + "/d.nrrd").c_str(), 0755);
    ::mkdir((dir + "/d.nii").c_str(), 0755);
    checkFails(readVolume(dir + "/d.nrrd"), ErrorCode::io_error, {"d.nrrd: is a directory"});
    checkFails(readVolume(dir + "/d.nii"), ErrorCode::io_error, {"d.nii: is a directory"});
    for (const char* name : {"/e.nrrd", "/e.nhdr", "/e.nii", "/e.nii.gz"}) {
        writeBytes(dir + name, {});
        checkFails(readVolume(dir + name), ErrorCode::io_error, {name + 1, "empty file"});
    }
    writeText(dir + "/v.vtk", "# vtk DataFile Version 3.0\n");
    checkFails(readVolume(dir + "/v.vtk"), ErrorCode::invalid_argument,
               {"v.vtk: ", "unknown volume file extension", ".nrrd", ".nhdr", ".nii", ".nii.gz"});
    writeText(dir + "/text.nrrd", "1 2 3\n4 5 6\n");
    checkFails(readNrrd(dir + "/text.nrrd"), ErrorCode::io_error, {"text.nrrd: not a NRRD file"});
    writeText(dir + "/junk.nrrd", "hello world\n");
    checkFails(readNrrd(dir + "/junk.nrrd"), ErrorCode::io_error, {"junk.nrrd: ", "hello world"});
    writeText(dir + "/junk.nii", std::string(400, 'x'));
    checkFails(readNifti(dir + "/junk.nii"), ErrorCode::io_error, {"junk.nii: not a NIfTI file"});
    writeText(dir + "/short.nii", "abc");
    checkFails(readNifti(dir + "/short.nii"), ErrorCode::io_error, {"short.nii: not a NIfTI file"});
}

TEST_CASE("io: error codes: a file's fault is io_error, the caller's invalid_argument")
{
    const std::string dir = scratchDir("io_codes");
    // Files that are not there, or cannot be volumes.
    checkFails(readVolume(dir + "/missing.nrrd"), ErrorCode::io_error, {"missing.nrrd: no such file"});
    checkFails(readNifti(dir + "/missing.nii"), ErrorCode::io_error, {"missing.nii: no such file"});
    RawLayout layout;
    layout.dims = {4, 4, 4};
    checkFails(readRaw(dir + "/missing.raw", layout), ErrorCode::io_error, {"missing.raw: no such file"});
    // A raw file shorter, or longer, than the caller's layout.
    writeBytes(dir + "/v.raw", std::vector<unsigned char>(60, 7));
    checkFails(readRaw(dir + "/v.raw", layout), ErrorCode::io_error, {"v.raw: truncated data (expected 64 bytes, found 60)"});
    layout.dims = {2, 2, 2};
    checkFails(readRaw(dir + "/v.raw", layout), ErrorCode::io_error, {"v.raw: file holds 60 bytes of data"});
    // A malformed NRRD header (bccray's checks, Teem's, the bccray keys), and a NRRD of what
    // bccray does not read.
    writeText(dir + "/h.nrrd", "NRRD0004\ntype: uchar\nsizes: 2 2 2\ndimension: 3\nencoding: raw\n\n",
              std::vector<unsigned char>(8));
    checkFails(readNrrd(dir + "/h.nrrd"), ErrorCode::io_error, {"h.nrrd: the field 'sizes' comes before 'dimension'"});
    writeText(dir + "/t.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: nonsense\n\n",
              std::vector<unsigned char>(8));
    checkFails(readNrrd(dir + "/t.nrrd"), ErrorCode::io_error, {"t.nrrd: "});
    writeText(dir + "/b.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: raw\nbccray_lattice:=hex\n\n", {1});
    checkFails(readNrrd(dir + "/b.nrrd"), ErrorCode::io_error, {"b.nrrd: unknown bccray_lattice 'hex' (known: cc, bcc)"});
    writeText(dir + "/ll.nrrd", "NRRD0004\ntype: long long\ndimension: 3\nsizes: 1 1 1\nendian: little\nencoding: raw\n\n",
              std::vector<unsigned char>(8));
    checkFails(readNrrd(dir + "/ll.nrrd"), ErrorCode::unsupported, {"ll.nrrd: unsupported voxel type long long"});
    // A bad NIfTI.
    writeText(dir + "/junk.nii", std::string(400, 'x'));
    checkFails(readNifti(dir + "/junk.nii"), ErrorCode::io_error, {"junk.nii: not a NIfTI file"});
    // A corrupt gzip stream.
    auto ml = synthMarschnerLobb(Grid::CC, 16);
    REQUIRE(ml.ok());
    REQUIRE(writeNrrd(*ml, dir + "/good.nrrd", true).ok());
    auto bytes = readBytes(dir + "/good.nrrd");
    const std::size_t start = nrrdHeader(dir + "/good.nrrd").size() + 2;
    REQUIRE(bytes.size() > start + 100);
    bytes[start + (bytes.size() - start) / 2] ^= 0xff;
    writeBytes(dir + "/bad.nrrd", bytes);
    checkFails(readNrrd(dir + "/bad.nrrd"), ErrorCode::io_error, {"bad.nrrd: "});
    // What the caller gave: an empty path, a raw layout, a name no reader or the writer takes.
    checkFails(readRaw("", layout), ErrorCode::invalid_argument, {"input path is empty"});
    checkFails(readNrrd(""), ErrorCode::invalid_argument, {"input path is empty"});
    checkFails(readNifti(""), ErrorCode::invalid_argument, {"input path is empty"});
    checkFails(readVolume("", layout), ErrorCode::invalid_argument, {"input path is empty"});
    checkFails(readVolume(""), ErrorCode::invalid_argument, {"unknown volume file extension"});
    layout.dims = {8, 0, 8};
    checkFails(readRaw(dir + "/v.raw", layout), ErrorCode::invalid_argument, {"v.raw: invalid dimensions 8x0x8"});
    layout.dims = {70000, 1, 1};
    checkFails(readRaw(dir + "/v.raw", layout), ErrorCode::invalid_argument, {"v.raw: ", "exceed the limit of 65536"});
    layout.dims = {60, 1, 1};
    layout.spacing = glm::dvec3(1.0, -2.0, 1.0);
    checkFails(readRaw(dir + "/v.raw", layout), ErrorCode::invalid_argument, {"v.raw: spacing must be positive"});
    layout.spacing = glm::dvec3(1.0, 1.0, 0.0);
    checkFails(readRaw(dir + "/v.raw", layout), ErrorCode::invalid_argument, {"v.raw: invalid spacing 0 along z"});
    checkFails(writeNrrd(*ml, ""), ErrorCode::invalid_argument, {"needs the extension .nrrd"});
    checkFails(writeNrrd(*ml, dir + "/out.nii"), ErrorCode::invalid_argument, {"out.nii: ", "needs the extension .nrrd"});
    // The writer's file system: io_error.
    ::mkdir((dir + "/d.nrrd").c_str(), 0755);
    checkFails(writeNrrd(*ml, dir + "/d.nrrd"), ErrorCode::io_error, {"d.nrrd", "directory"});
    checkFails(writeNrrd(*ml, dir + "/no/such/dir/v.nrrd"), ErrorCode::io_error, {"v.nrrd"});
}


// Parts of a file (distributed rendering): a block read equals the same samples of the whole
// read, for raw files, NRRD raw and gzip, CC and BCC, every voxel type; and what cannot be read in
// parts is refused.
TEST_CASE("io: a block of a raw or NRRD file equals that part of the whole")
{
    const std::string dir = scratchDir("io_block");
    const glm::ivec3 lo(2, 1, 2), hi(9, 6, 8);
    for (VoxelType t : kVoxelTypes) {
        CAPTURE(voxelTypeName(t));
        for (Grid grid : {Grid::CC, Grid::BCC}) {
            Lattice lat = ccLattice(glm::ivec3(11, 7, 10), glm::dvec3(0.5, 0.75, 1.25), glm::dvec3(-1.0, 2.0, 0.5));
            lat.grid = grid;
            Volume whole = patterned(lat, t);
            if (t == VoxelType::Float32)
                for (float& v : whole.floats())
                    v = std::isfinite(v) ? v : 1.0f;
            whole.updateRange();
            for (bool gzip : {false, true}) {
                CAPTURE(gzip);
                const std::string path = dir + "/v" + (gzip ? "g" : "r") + ".nrrd";
                REQUIRE(writeNrrd(whole, path, gzip).ok());
                auto full = readNrrd(path);
                REQUIRE(full.ok());
                auto head = readVolumeHeader(path);
                REQUIRE_MESSAGE(head.ok(), head.error());
                CHECK(head->lattice.dims == full->lattice.dims);
                CHECK(head->lattice.origin == full->lattice.origin);
                CHECK(head->boxMin == full->boxMin);
                CHECK(head->sampleCount() == 0);
                auto part = readVolumeBlock(path, std::nullopt, lo, hi);
                REQUIRE_MESSAGE(part.ok(), part.error());
                CHECK(part->lattice.dims == hi - lo);
                CHECK(part->lattice.origin == full->lattice.position(lo));
                CHECK(part->boxMin == full->boxMin);
                const std::size_t w = voxelBytes(t);
                const auto* a = static_cast<const unsigned char*>(full->bytes());
                const auto* b = static_cast<const unsigned char*>(part->bytes());
                bool same = true;
                for (int z = lo.z; z < hi.z; ++z)
                    for (int y = lo.y; y < hi.y; ++y)
                        same = same && std::memcmp(a + full->lattice.linearIndex(glm::ivec3(lo.x, y, z)) * w,
                                                   b + part->lattice.linearIndex(glm::ivec3(0, y - lo.y, z - lo.z)) * w,
                                                   std::size_t(hi.x - lo.x) * w) == 0;
                CHECK(same);
            }
            if (grid == Grid::CC) {
                const std::string raw = dir + "/v.raw";
                writeBytes(raw, std::vector<unsigned char>(static_cast<const unsigned char*>(whole.bytes()),
                                                           static_cast<const unsigned char*>(whole.bytes()) + whole.byteSize()));
                RawLayout layout;
                layout.dims = lat.dims;
                layout.type = t;
                auto full = readRaw(raw, layout);
                REQUIRE(full.ok());
                auto part = readVolumeBlock(raw, layout, lo, hi);
                REQUIRE(part.ok());
                auto again = readVolumeBlock(raw, layout, glm::ivec3(0), lat.dims);
                REQUIRE(again.ok());
                CHECK(std::memcmp(again->bytes(), full->bytes(), full->byteSize()) == 0);
                CHECK(part->sampleCount() == std::size_t((hi - lo).x * (hi - lo).y * (hi - lo).z));
            }
        }
    }
    // Refused: a block outside, an odd first BCC plane, encodings read only whole, NIfTI.
    Lattice lat = ccLattice(glm::ivec3(6, 5, 4), glm::dvec3(1.0), glm::dvec3(0.0));
    const Volume whole = patterned(lat, VoxelType::UInt8);
    const std::string path = dir + "/small.nrrd";
    REQUIRE(writeNrrd(whole, path, false).ok());
    checkFails(readVolumeBlock(path, std::nullopt, glm::ivec3(0), glm::ivec3(7, 5, 4)), {"not within the lattice"});
    lat.grid = Grid::BCC;
    REQUIRE(writeNrrd(patterned(lat, VoxelType::UInt8), dir + "/bcc.nrrd", true).ok());
    checkFails(readVolumeBlock(dir + "/bcc.nrrd", std::nullopt, glm::ivec3(0, 0, 1), glm::ivec3(6, 5, 4)), {"even plane"});
    writeText(dir + "/ascii.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: ascii\n\n1 2 3 4 5 6 7 8\n");
    checkFails(readVolumeBlock(dir + "/ascii.nrrd", std::nullopt, glm::ivec3(0), glm::ivec3(1)), ErrorCode::unsupported,
               {"raw or gzip encoding"});
    checkFails(readVolumeHeader(dir + "/x.nii.gz"), ErrorCode::unsupported, {"in parts"});
    // A corrupt gzip stream is an error here too (its CRC is checked even past the block).
    std::vector<unsigned char> bytes = readBytes(dir + "/vg.nrrd");
    bytes[bytes.size() - 12] ^= 0x55;
    writeBytes(dir + "/corrupt.nrrd", bytes);
    CHECK_FALSE(readVolumeBlock(dir + "/corrupt.nrrd", std::nullopt, glm::ivec3(0), glm::ivec3(1)).ok());
}
