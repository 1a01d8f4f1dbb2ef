// test_io_malformed.cpp - malformed volume files (engine/io/volume_io.hpp): each must give a one-line
// error naming the problem, quickly, without a large allocation, a leak or an open file left behind.
#include "io_support.hpp"

using namespace bccray;
using namespace bccray::io_test;

TEST_CASE("io: malformed NRRD headers and data")
{
    const std::string dir = scratchDir("io_nrrd_bad");
    auto nrrd = [&](const std::string& name, const std::string& fields, const std::vector<unsigned char>& payload) {
        writeText(dir + "/" + name, "NRRD0004\n" + fields + "\n", payload);
        return readNrrd(dir + "/" + name);
    };
    checkFails(nrrd("t.nrrd", "type: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n", {1, 2, 3}),
               ErrorCode::io_error, {"t.nrrd: truncated data (expected 64 bytes, found 3)"});
    // Refused before Teem sees them (its parsers leak on these; found by fuzz_nrrd).
    checkFails(nrrd("k.nrrd", "type: uchar\nkinds: space space space\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n", {1}),
               ErrorCode::io_error, {"k.nrrd: the field 'kinds' comes before 'dimension'"});
    checkFails(nrrd("df.nrrd", "data file: LIST\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n", {1}),
               ErrorCode::io_error, {"df.nrrd: the field 'data file' comes before 'dimension'"});
    writeText(dir + "/magic.nrrd", "NRRD0004pi\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\n", {1});
    checkFails(readNrrd(dir + "/magic.nrrd"), ErrorCode::io_error, {"magic.nrrd: not a NRRD file (it starts 'NRRD0004pi'"});
    checkFails(nrrd("d2.nrrd", "type: uchar\ndimension: 2\nsizes: 4 4\nencoding: raw\n", std::vector<unsigned char>(16)),
               ErrorCode::unsupported, {"d2.nrrd: 2-D data"});
    checkFails(nrrd("d4.nrrd", "type: uchar\ndimension: 4\nsizes: 3 4 4 4\nencoding: raw\n", std::vector<unsigned char>(192)),
               ErrorCode::unsupported, {"d4.nrrd: 4-D data", "vector"});
    checkFails(nrrd("z.nrrd", "type: uchar\ndimension: 3\nsizes: 4 0 4\nencoding: raw\n", {1}), ErrorCode::io_error,
               {"z.nrrd: ", "size is zero"});
    checkFails(nrrd("cx.nrrd", "type: complex\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n", std::vector<unsigned char>(8)),
               ErrorCode::io_error, {"cx.nrrd: ", "type", "complex"});
    checkFails(nrrd("ll.nrrd", "type: long long\ndimension: 3\nsizes: 1 1 1\nendian: little\nencoding: raw\n",
                    std::vector<unsigned char>(8)), ErrorCode::unsupported,
               {"ll.nrrd: unsupported voxel type", "long long"});
    checkFails(nrrd("blk.nrrd", "type: block\nblock size: 3\ndimension: 3\nsizes: 1 1 1\nendian: little\nencoding: raw\n", {1, 2, 3}),
               ErrorCode::unsupported, {"blk.nrrd: unsupported voxel type block"});
    checkFails(nrrd("noend.nrrd", "type: short\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n", {1, 2}),
               ErrorCode::io_error, {"noend.nrrd: ", "endian"});
    checkFails(nrrd("sp.nrrd", "type: uchar\ndimension: 3\nsizes: 1 1 1\nspacings: 1 0 1\nencoding: raw\n", {1}),
               ErrorCode::io_error, {"sp.nrrd: ", "spacing (0) invalid"}); // Teem's own check
    checkFails(nrrd("sp2.nrrd", "type: uchar\ndimension: 3\nsizes: 1 1 1\nspacings: 1 1 inf\nencoding: raw\n", {1}),
               ErrorCode::io_error, {"sp2.nrrd: ", "spacing"});
    checkFails(nrrd("hex.nrrd", "type: uchar\ndimension: 3\nsizes: 4 1 1\nencoding: hex\n", {'a', 'b'}),
               ErrorCode::io_error, {"hex.nrrd: truncated data"});
    // Absurd sizes: refused from the header alone, at once.
    double t = seconds([&] {
        checkFails(nrrd("huge.nrrd", "type: uchar\ndimension: 3\nsizes: 100000 100000 100000\nencoding: raw\n", {1, 2, 3}),
                   ErrorCode::io_error, {"huge.nrrd: dimensions 100000x100000x100000 exceed the limit of 65536 samples per axis"});
        checkFails(nrrd("huge2.nrrd", "type: uchar\ndimension: 3\nsizes: 2 2 99999999999999999999999\nencoding: raw\n", {1}),
                   ErrorCode::io_error, {"huge2.nrrd: ", "exceed"});
        checkFails(nrrd("many.nrrd", "type: uchar\ndimension: 3\nsizes: 4096 4096 4096\nencoding: raw\n", {1}),
                   ErrorCode::io_error, {"many.nrrd: ", "exceed the limit of 1073741824 samples"});
        checkFails(nrrd("wide.nrrd", "type: double\ndimension: 3\nsizes: 1024 1024 1024\nendian: little\nencoding: raw\n", {1}),
                   ErrorCode::io_error, {"wide.nrrd: ", "bytes of data) exceed the limit of 4294967296 bytes"});
        // Within the limits, but the data is not there: refused before Teem allocates 1 GiB.
        checkFails(nrrd("gig.nrrd", "type: uchar\ndimension: 3\nsizes: 1024 1024 1024\nencoding: raw\n", {1, 2, 3}),
                   ErrorCode::io_error, {"gig.nrrd: truncated data (expected 1073741824 bytes, found 3)"});
        checkFails(nrrd("giggz.nrrd", "type: uchar\ndimension: 3\nsizes: 1024 1024 1024\nencoding: gzip\n",
                        std::vector<unsigned char>(1000, 0)), ErrorCode::io_error,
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
            checkFails(readNrrd(dir + "/" + name), ErrorCode::io_error, {name, ": type is unsigned short (not block) but blockSize is 2"});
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
        checkFails(readNrrd(dir + "/hex.nhdr"), ErrorCode::io_error, {"hex.nhdr: ", "hex"});
        checkFails(readNrrd(dir + "/asc.nhdr"), ErrorCode::io_error, {"asc.nhdr: ", "element 2 of 4"});
        checkFails(readNrrd(dir + "/back.nhdr"), ErrorCode::io_error,
                   {"back.nhdr: truncated data (byte skip -1 needs 64 bytes at the end of 'det.raw', which holds 8)"});
        checkFails(readNrrd(dir + "/backhex.nhdr"), ErrorCode::io_error,
                   {"backhex.nhdr: a negative byte skip", "needs raw encoding, not hex"});
    }
    CHECK(openFileCount() == before);
    for (int round = 0; round < 20; ++round) {
        checkFails(readNrrd(dir + "/ls.nhdr"), ErrorCode::io_error,
                   {"ls.nhdr: the data file 'det.raw' ends at line 1 of the 5 it should skip"});
        checkFails(readNrrd(dir + "/bs.nhdr"), ErrorCode::io_error, {"bs.nhdr: ", "truncated data"});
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
    checkFails(readNrrd(dir + "/list0.nhdr"), ErrorCode::io_error,
               {"list0.nhdr: the header names 0 data files for a last axis of 2 slices"});
    writeText(dir + "/list3.nhdr", skip1 + "data file: LIST 2\nlines1.raw\nlines2.raw\nlines1.raw\n");
    checkFails(readNrrd(dir + "/list3.nhdr"), ErrorCode::io_error,
               {"list3.nhdr: the header names 3 data files for 2 pieces of dimension 2"});
    writeText(dir + "/many.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 512 512\nencoding: raw\n"
                                  "data file: row%d.raw 1 262144 1 1\n");
    const double t = seconds([&] { checkFails(readNrrd(dir + "/many.nhdr"), ErrorCode::io_error,
                                              {"many.nhdr: 262144 data files exceed the limit of 65536"}); });
    CHECK(t < 1.0);
    checkFails(readNrrd(dir + "/listshort.nhdr"), ErrorCode::io_error,
               {"listshort.nhdr: the data file 'short2.raw' ends at line 1 of the 1 it should skip"});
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
               ErrorCode::io_error, {"case.nrrd: the field 'Data File' comes before 'dimension'"});
    checkFails(nrrd("case2.nrrd", "type: uchar\nCENTERINGS: cell cell cell\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n"),
               ErrorCode::io_error, {"case2.nrrd: the field 'CENTERINGS' comes before 'dimension'"});
    // Lines are read to a bound, not to the end of whatever file it is.
    writeText(dir + "/long.nrrd", std::string(17u << 20, 'x'));
    checkFails(readNrrd(dir + "/long.nrrd"), ErrorCode::io_error, {"long.nrrd: not a NRRD file (its first line is longer than 16 MiB)"});
    writeText(dir + "/longh.nrrd", "NRRD0004\n" + geom + "# " + std::string(17u << 20, 'x'));
    checkFails(readNrrd(dir + "/longh.nrrd"), ErrorCode::io_error, {"longh.nrrd: the header is longer than 16 MiB"});
    // A NUL inside a header line.
    writeText(dir + "/nul.nrrd", std::string("NRRD0004\ndata \0file: LIST\n", 26) + geom + "\n", {1, 2, 3, 4});
    checkFails(readNrrd(dir + "/nul.nrrd"), ErrorCode::io_error, {"nul.nrrd: line 2 of the header holds a NUL byte"});
    // Unclosed quotes.
    checkFails(nrrd("q1.nrrd", geom + "labels: \"x\" \"y\" \"z\n"), {"q1.nrrd: a quoted string in 'labels' is not closed"});
    checkFails(nrrd("q2.nrrd", geom + "Units: \"mm\" \"m\\\"\n"), {"q2.nrrd: a quoted string in 'Units' is not closed"});
    checkFails(nrrd("q3.nrrd", "type: uchar\ndimension: 3\nspace dimension: 3\nspace units: \"a\" \"b\" \"c\" \"d\n"
                               "sizes: 2 2 1\nencoding: raw\n"), ErrorCode::io_error,
               {"q3.nrrd: a quoted string in 'space units' is not closed"});
    checkFails(nrrd("q4.nrrd", "type: uchar\ndimension: 3\nspace dimension: 2\nspace units: \"a\" \"b\" \"c\"\n"
                               "sizes: 2 2 1\nencoding: raw\n"), ErrorCode::io_error,
               {"q4.nrrd: 'space units' holds 3 strings for a space of 2 dimensions"});
    checkFails(nrrd("q5.nrrd", "type: uchar\ndimension: 3\nspace: RAS\nSpace Units: \"a\" \"b\" \"c\" \"d\"\n"
                               "sizes: 2 2 1\nencoding: raw\n"), ErrorCode::io_error,
               {"q5.nrrd: 'Space Units' holds 4 strings for a space of 3 dimensions"});
    // Closed ones (an escaped quote inside) are Teem's to read.
    writeText(dir + "/lab.nrrd", "NRRD0004\n" + geom + "labels: \"x\" \"y \\\"quoted\\\"\" \"z\"\n\n", {1, 2, 3, 4});
    auto lab = readNrrd(dir + "/lab.nrrd");
    CHECK_MESSAGE(lab.ok(), lab.error());
    // Data that is not a file: a device (endless), a directory.
    checkFails(nrrd("dev.nhdr", geom + "line skip: 1\ndata file: /dev/zero\n"), ErrorCode::io_error,
               {"dev.nhdr: the data file '/dev/zero' is not a regular file"});
    checkFails(nrrd("dir.nhdr", geom + "data file: .\n"), ErrorCode::io_error, {"dir.nhdr: the data file '.' is not a regular file"});
    // Standard input, and templates sprintf would misread.
    checkFails(nrrd("stdin.nhdr", geom + "data file: -\n"), ErrorCode::unsupported, {"stdin.nhdr: data from standard input"});
    checkFails(nrrd("list-.nhdr", geom + "data file: LIST\n-\n"), ErrorCode::unsupported, {"list-.nhdr: data from standard input"});
    checkFails(nrrd("fmt.nhdr", geom + "data file: a%d%s 1 1 1\n"), ErrorCode::io_error,
               {"fmt.nhdr: the data file template 'a%d%s' must hold one"});
    checkFails(nrrd("fmt2.nhdr", geom + "data file: a%d%d 1 1 1\n"), ErrorCode::io_error, {"fmt2.nhdr: the data file template"});
    checkFails(nrrd("fmt3.nhdr", geom + "data file: a%999d 1 1 1\n"), ErrorCode::io_error, {"fmt3.nhdr: the data file template"});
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
        checkFails(readNrrd(dir + "/cut.nrrd"), ErrorCode::io_error, {"cut.nrrd: ", "truncated"});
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
    checkFails(readNifti(dir + "/cut.nii.gz"), ErrorCode::io_error, {cut.c_str()});
    writeBytes(dir + "/cut2.nii.gz", std::vector<unsigned char>(nii.begin(), nii.end() - 4));
    checkFails(readNifti(dir + "/cut2.nii.gz"), ErrorCode::io_error, {"cut2.nii.gz: truncated gzip stream"});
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
    checkFails(readNrrd(dir + "/corrupt.nrrd"), ErrorCode::io_error, {"corrupt.nrrd: corrupt bzip2 data"});
    writeText(dir + "/cut.nrrd", "NRRD0004\n" + fields + "\n", {stream.begin(), stream.begin() + long(stream.size() / 2)});
    checkFails(readNrrd(dir + "/cut.nrrd"), ErrorCode::io_error, {"cut.nrrd: "});
    // A header claiming far more than a few bytes of stream hold: refused before allocating.
    writeText(dir + "/claim.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4096 4096 16\nencoding: bzip2\n\n",
              bzip2({1, 2, 3}));
    checkFails(readNrrd(dir + "/claim.nrrd"), ErrorCode::io_error, {"claim.nrrd: truncated data (expected 268435456 bytes, found 3)"});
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
    checkFails(readNifti(dir + "/t.nii"), ErrorCode::io_error, {"t.nii: truncated data (expected 16000 bytes, found 1000)"});

    spec.dims = {3, 2, 2, 2};
    spec.datatype = NIFTI_TYPE_RGB24;
    writeNifti(dir + "/rgb.nii", spec, std::vector<unsigned char>(24));
    checkFails(readNifti(dir + "/rgb.nii"), ErrorCode::unsupported, {"rgb.nii: unsupported voxel type RGB24"});
    spec.datatype = NIFTI_TYPE_COMPLEX64;
    writeNifti(dir + "/cx.nii.gz", spec, std::vector<unsigned char>(64));
    checkFails(readNifti(dir + "/cx.nii.gz"), ErrorCode::unsupported, {"cx.nii.gz: unsupported voxel type COMPLEX64"});
    spec.datatype = NIFTI_TYPE_INT64;
    writeNifti(dir + "/i64.nii", spec, std::vector<unsigned char>(64));
    checkFails(readNifti(dir + "/i64.nii"), ErrorCode::unsupported, {"i64.nii: unsupported voxel type INT64"});
    spec.datatype = NIFTI_TYPE_UINT8;
    spec.dims = {4, 2, 2, 2, 3};
    writeNifti(dir + "/ts.nii", spec, std::vector<unsigned char>(24));
    checkFails(readNifti(dir + "/ts.nii"), ErrorCode::unsupported, {"ts.nii: 4-D data with 3 samples along axis 4"});
    spec.dims = {2, 4, 4};
    writeNifti(dir + "/2d.nii", spec, std::vector<unsigned char>(16));
    checkFails(readNifti(dir + "/2d.nii"), ErrorCode::io_error, {"2d.nii: 2-D image"});
    spec.dims = {3, 2, 2, 2};
    spec.pixdim = glm::dvec3(1.0, 0.0, 1.0);
    writeNifti(dir + "/sp.nii", spec, std::vector<unsigned char>(8));
    checkFails(readNifti(dir + "/sp.nii"), ErrorCode::io_error, {"sp.nii: invalid voxel spacing (pixdim) 0 along y"});
    spec.pixdim = glm::dvec3(1.0, 1.0, std::nan(""));
    writeNifti(dir + "/sp2.nii", spec, std::vector<unsigned char>(8));
    checkFails(readNifti(dir + "/sp2.nii"), ErrorCode::io_error, {"sp2.nii: invalid voxel spacing (pixdim) nan along z"});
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
        checkFails(patch1("huge.nii", 32767, 32767, 32767), ErrorCode::io_error, {"huge.nii: ", "exceed the limit of 1073741824 samples"});
        checkFails(patch1("gig.nii", 1024, 1024, 1024), ErrorCode::io_error,
                   {"gig.nii: truncated data (expected 1073741824 bytes, found 8)"});
        checkFails(patch1("zero.nii", 2, 0, 2), ErrorCode::io_error, {"zero.nii: "});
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
            checkFails(readNifti(dir + "/huge2.nii"), ErrorCode::io_error, {"huge2.nii: ", "exceed the limit of 65536 samples per axis"});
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
        checkFails(extClaim("small.nii", "ext1.nii", 108, false), ErrorCode::io_error,
                   {"ext1.nii: truncated file (its data starts at vox_offset 1000000000, but it ends after 368 bytes)"});
        checkFails(extClaim("small2.nii", "ext2.nii", 168, true), ErrorCode::io_error,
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
            checkFails(readNifti(dir + "/giggz.nii.gz"), ErrorCode::io_error, {"giggz.nii.gz: truncated data (expected 1073741824 bytes; "
                                                          "a gzip stream of "});
        });
        CHECK(t < 1.0);
    }
}

TEST_CASE("io: writeNrrd refuses what it cannot write and never leaves a partial file")
{
    const std::string dir = scratchDir("io_write");
    const Volume vol = patterned(ccLattice({3, 3, 3}, glm::dvec3(1.0), glm::dvec3(0.0)), VoxelType::UInt8);
    checkFails(writeNrrd(vol, dir + "/v.nii"), ErrorCode::invalid_argument, {"v.nii: ", ".nrrd"});
    checkFails(writeNrrd(vol, dir + "/v.nhdr"), ErrorCode::invalid_argument, {"v.nhdr: ", ".nrrd"});
    ::mkdir((dir + "/d.nrrd").c_str(), 0755);
    checkFails(writeNrrd(vol, dir + "/d.nrrd"), ErrorCode::io_error, {"d.nrrd", "directory"});
    checkFails(writeNrrd(vol, dir + "/no/such/dir/v.nrrd"), ErrorCode::io_error, {"v.nrrd"});
    // An inconsistent volume is refused, and an existing file stays as it was.
    const std::string path = dir + "/keep.nrrd";
    REQUIRE(writeNrrd(vol, path).ok());
    const auto before = readBytes(path);
    Volume bad = vol;
    bad.lattice.dims = {4, 3, 3};
    checkFails(writeNrrd(bad, path), ErrorCode::invalid_argument, {"keep.nrrd: ", "27 samples"});
    bad = vol;
    bad.lattice.spacing = glm::dvec3(1.0, 0.0, 1.0);
    checkFails(writeNrrd(bad, path), ErrorCode::invalid_argument, {"keep.nrrd: ", "spacing"});
    bad = vol;
    bad.boxMin = glm::dvec3(5.0);
    checkFails(writeNrrd(bad, path), ErrorCode::invalid_argument, {"keep.nrrd: ", "box"});
    CHECK(readBytes(path) == before);
    // No temporary left behind.
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(dir))
        names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    CHECK(names == std::vector<std::string>{"d.nrrd", "keep.nrrd"});
}
