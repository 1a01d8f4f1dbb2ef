#include "volume_io.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <sys/stat.h>

#include <teem/nrrd.h>

#include "common.hpp"
#include "compression.hpp"
#include "nrrd_header.hpp"
#include "samples.hpp"
#include "teem.hpp"

// Teem parses the header (nrrd_header.hpp says why, and what bccray refuses before); bccray opens,
// skips and reads the data files.

namespace bccray {

using namespace io_detail;

namespace {

std::optional<FileType> fileTypeOfNrrd(int t)
{
    switch (t) {
    case nrrdTypeChar: return FileType::Int8;
    case nrrdTypeUChar: return FileType::UInt8;
    case nrrdTypeShort: return FileType::Int16;
    case nrrdTypeUShort: return FileType::UInt16;
    case nrrdTypeInt: return FileType::Int32;
    case nrrdTypeUInt: return FileType::UInt32;
    case nrrdTypeFloat: return FileType::Float32;
    case nrrdTypeDouble: return FileType::Float64;
    default: return std::nullopt;
    }
}

std::optional<std::string> keyValue(const Nrrd* n, const char* key)
{
    char* v = nrrdKeyValueGet(n, key); // a copy, ours to free
    if (!v)
        return std::nullopt;
    std::string s(v);
    std::free(v);
    return s;
}

Result<std::optional<glm::dvec3>> keyVec3(const Nrrd* n, const char* key)
{
    const auto text = keyValue(n, key);
    if (!text)
        return std::optional<glm::dvec3>();
    const auto v = parseVec3(*text);
    if (!v || !finite3(*v))
        return ioFail(std::string(key) + " is not three finite numbers: '" + *text + "'");
    return std::optional<glm::dvec3>(*v);
}

// Spacing per axis as NRRD states it: `spacings`, or the length of the axis's space direction
// (for an axis-aligned direction, that component itself, so the value read is the value written).
struct NrrdGeometry
{
    glm::dvec3 spacing{1.0};
    bool spacingGiven = false; // any axis had spacing information
    glm::dvec3 origin{0.0};
    bool originGiven = false;
};

Result<NrrdGeometry> nrrdGeometry(const Nrrd* n)
{
    NrrdGeometry g;
    glm::dvec3 s(1.0);
    for (unsigned ax = 0; ax < 3; ++ax) {
        double sp = AIR_NAN;
        double vec[NRRD_SPACE_DIM_MAX];
        const int status = nrrdSpacingCalculate(n, ax, &sp, vec);
        if (status == nrrdSpacingStatusNone)
            continue; // NRRD's "not known": unit spacing
        if (status == nrrdSpacingStatusDirection) {
            int nonZero = 0, which = 0;
            for (unsigned c = 0; c < n->spaceDim; ++c)
                if (n->axis[ax].spaceDirection[c] != 0.0) {
                    ++nonZero;
                    which = int(c);
                }
            if (nonZero == 1)
                sp = n->axis[ax].spaceDirection[which];
        } else if (status != nrrdSpacingStatusScalarNoSpace && status != nrrdSpacingStatusScalarWithSpace) {
            return ioFail("cannot determine the spacing of axis " + std::to_string(ax));
        }
        s[int(ax)] = sp;
        g.spacingGiven = true;
    }
    auto checked = checkSpacing(s, "spacing");
    if (!checked)
        return ioFail(checked.error()); // the header's spacing
    g.spacing = *checked;
    if (n->spaceDim == 3) {
        const glm::dvec3 o(n->spaceOrigin[0], n->spaceOrigin[1], n->spaceOrigin[2]);
        if (finite3(o)) {
            g.origin = o;
            g.originGiven = true;
        }
    }
    return g;
}

bool closeTo(glm::dvec3 a, glm::dvec3 b)
{
    const double scale = std::max({1.0, glm::length(a), glm::length(b)});
    return glm::length(a - b) <= 1e-6 * scale;
}

// The lattice and box from the header: generic NRRD, or the bccray keys.
Result<Volume> nrrdLattice(const Nrrd* n, glm::ivec3 dims)
{
    auto g = nrrdGeometry(n);
    if (!g)
        return g.failure();
    Volume vol = ccVolume(dims, g->spacing, g->origin);
    const auto lattice = keyValue(n, kNrrdKeyLattice);
    if (lattice && *lattice == "bcc") {
        const auto layout = keyValue(n, kNrrdKeyLayout);
        if (!layout)
            return ioFail(std::string(kNrrdKeyLattice) + " is bcc but " + kNrrdKeyLayout + " is missing");
        if (*layout != kNrrdBccLayout)
            return ioFail(std::string("unknown ") + kNrrdKeyLayout + " '" + *layout + "' (known: '" + kNrrdBccLayout +
                          "')");
        auto side = keyVec3(n, kNrrdKeyCubeSide);
        if (!side)
            return side.failure();
        auto origin = keyVec3(n, kNrrdKeyOrigin);
        if (!origin)
            return origin.failure();
        if (!*side || !*origin)
            return ioFail(std::string("BCC volume without ") + (*side ? kNrrdKeyOrigin : kNrrdKeyCubeSide));
        auto a = checkSpacing(**side, kNrrdKeyCubeSide);
        if (!a)
            return ioFail(a.error()); // the header's cube side
        if (!(**side == *a))
            return ioFail(std::string(kNrrdKeyCubeSide) + " must be positive");
        const glm::dvec3 planes = *a * glm::dvec3(1.0, 1.0, 0.5);
        if (g->spacingGiven && !closeTo(g->spacing, planes))
            return ioFail(std::string(kNrrdKeyCubeSide) + " " + vecText(*a) + " disagrees with the array's spacing " +
                          vecText(g->spacing) + " (expected a, a, a/2): resampled by another tool?");
        if (g->originGiven && !closeTo(g->origin, **origin))
            return ioFail(std::string(kNrrdKeyOrigin) + " " + vecText(**origin) + " disagrees with the space origin " +
                          vecText(g->origin) + ": cropped by another tool?");
        vol.lattice.grid = Grid::BCC;
        vol.lattice.spacing = *a;
        vol.lattice.origin = **origin;
        vol.boxMin = vol.lattice.boundsMin();
        vol.boxMax = vol.lattice.boundsMax();
    } else if (lattice && *lattice != "cc") {
        return ioFail(std::string("unknown ") + kNrrdKeyLattice + " '" + *lattice + "' (known: cc, bcc)");
    }
    auto boxMin = keyVec3(n, kNrrdKeyBoxMin);
    if (!boxMin)
        return boxMin.failure();
    auto boxMax = keyVec3(n, kNrrdKeyBoxMax);
    if (!boxMax)
        return boxMax.failure();
    if (bool(*boxMin) != bool(*boxMax))
        return ioFail(std::string(*boxMin ? kNrrdKeyBoxMax : kNrrdKeyBoxMin) + " is missing");
    if (*boxMin) {
        if (glm::any(glm::greaterThan(**boxMin, **boxMax)))
            return ioFail(std::string(kNrrdKeyBoxMin) + " " + vecText(**boxMin) + " exceeds " + kNrrdKeyBoxMax + " " +
                          vecText(**boxMax));
        vol.boxMin = **boxMin;
        vol.boxMax = **boxMax;
    }
    return vol;
}

// A data file's name as Teem resolves it (nrrdIoStateDataFileIterNext): relative to the header's
// directory, unless it starts with '/' (or looks like a Windows path, "C:...").
std::string nrrdDataPath(const std::string& headerPath, const std::string& name)
{
    if (name.starts_with('/') || (name.size() > 1 && name[1] == ':'))
        return name;
    const std::size_t slash = headerPath.rfind('/');
    const std::string dir = slash == std::string::npos || slash + 1 == headerPath.size() ? "." : headerPath.substr(0, slash);
    return dir + "/" + name;
}

// One data file, ready to be read: open, its lines and (for an encoding without compression) its
// bytes skipped. `at` is where a piece's bytes start, for a file reopened to read them.
struct NrrdPiece
{
    std::string name; // as the header gives it (for messages)
    std::string path;
    std::uint64_t at = 0;
    std::uint64_t avail = 0; // bytes from `at` to the end of the file
};

Result<FilePtr> openNrrdPiece(NrrdPiece& piece, const NrrdDataSpec& spec, const NrrdEncoding* enc,
                              std::uint64_t pieceBytes, std::uint64_t startAt)
{
    std::FILE* raw = std::fopen(piece.path.c_str(), "rb");
    if (!raw)
        return ioFail("cannot open the data file '" + piece.name + "': " + std::strerror(errno));
    FilePtr f(raw);
    struct stat st;
    if (::fstat(fileno(f.get()), &st) != 0 || !S_ISREG(st.st_mode))
        return ioFail("the data file '" + piece.name + "' is not a regular file");
    if (startAt && fseeko(f.get(), off_t(startAt), SEEK_SET) != 0)
        return ioFail("cannot seek to the data");
    for (unsigned i = 1; i <= spec.lineSkip; ++i)
        if (!nrrdLine(f.get(), nullptr))
            return ioFail("the data file '" + piece.name + "' ends at line " + std::to_string(i) + " of the " +
                          std::to_string(spec.lineSkip) + " it should skip");
    const std::uint64_t size = fileSizeOf(f.get());
    if (spec.byteSkip < 0) {
        // "byte skip: -1": the data is the file's last bytes (-N-1: with N bytes after it).
        if (enc != nrrdEncodingRaw)
            return ioFail(std::string("a negative byte skip (data at the end of the file) needs raw encoding, not ") +
                          enc->name);
        const std::uint64_t back = pieceBytes + std::uint64_t(-(spec.byteSkip + 1));
        if (back > size)
            return ioFail("truncated data (byte skip " + std::to_string(spec.byteSkip) + " needs " + std::to_string(back) +
                          " bytes at the end of '" + piece.name + "', which holds " + std::to_string(size) + ")");
        if (fseeko(f.get(), off_t(size - back), SEEK_SET) != 0)
            return ioFail("cannot seek to the data");
    } else if (!enc->isCompression && spec.byteSkip > 0) {
        if (fseeko(f.get(), off_t(spec.byteSkip), SEEK_CUR) != 0)
            return ioFail("cannot seek to the data");
    }
    const off_t pos = ftello(f.get());
    piece.at = pos > 0 ? std::uint64_t(pos) : 0;
    piece.avail = size > piece.at ? size - piece.at : 0;
    return f;
}

// A NRRD file's header parsed and its data files opened and checked, nothing read yet.
struct NrrdSource
{
    NrrdPtr hdr;
    NioPtr nio;
    Volume geometry; // lattice and box, no samples
    FileType type = FileType::UInt8;
    std::uint64_t count = 0; // samples
    std::size_t width = 1;   // bytes per file value
    const NrrdEncoding* enc = nullptr;
    std::vector<NrrdPiece> pieces;
    std::uint64_t pieceCount = 0, pieceBytes = 0;
    std::uint64_t skip = 0; // bytes skipped in the inflated stream
    bool swap = false;
};

Result<NrrdSource> openNrrdSource(const std::string& path)
{
    auto fileSize = inputFileSize(path);
    if (!fileSize)
        return fileSize.failure();
    auto specOr = readNrrdHeaderText(path);
    if (!specOr)
        return specOr.failure();
    const NrrdDataSpec& spec = *specOr;
    TeemQuiet quiet;
    NrrdSource src;

    // Teem parses the header, from memory (it opens nothing), with the NRRD format's own reader:
    // nrrdRead would first read the magic line, which is known here, and then check the result
    // with nrrdCheck, leaking its cleanup list when that fails (found by fuzz_nrrd: a "block
    // size" on a scalar type), so the check is made here.
    NrrdPtr hdr(nrrdNew());
    NioPtr nio(nrrdIoStateNew());
    if (!hdr || !nio)
        return fileError(path, "out of memory", ErrorCode::out_of_host_memory);
    nrrdIoStateSet(nio.get(), nrrdIoStateSkipData, AIR_TRUE);
    nio->format = nrrdFormatNRRD;
    nio->line = airStrdup(spec.magic.c_str()); // what nrrdRead leaves there: the reader checks it
    if (!nio->line)
        return fileError(path, "out of memory", ErrorCode::out_of_host_memory);
    nio->lineLen = unsigned(spec.magic.size() + 1);
    {
        FilePtr text(fmemopen(const_cast<char*>(spec.teemHeader.data()), spec.teemHeader.size(), "rb"));
        if (!text)
            return fileError(path, "out of memory", ErrorCode::out_of_host_memory);
        if (nrrdFormatNRRD->read(text.get(), hdr.get(), nio.get()))
            return fileError(path, biffMessage());
    }
    nio->dataFile = nullptr; // the memory stream, closed above
    // nrrdCheck wants the data too: a stand-in pointer, never read through, while it looks.
    unsigned char stand = 0;
    hdr->data = &stand;
    const bool malformed = nrrdCheck(hdr.get()) != 0;
    hdr->data = nullptr;
    if (malformed)
        return fileError(path, biffMessage());
    if (hdr->dim != 3)
        return fileError(path,
                         std::to_string(hdr->dim) + "-D data (a volume is 3-D; vector or multi-channel data " +
                             "is not supported)",
                         ErrorCode::unsupported);
    const auto type = fileTypeOfNrrd(hdr->type);
    if (!type)
        return fileError(path, std::string("unsupported voxel type ") + airEnumStr(nrrdType, hdr->type), ErrorCode::unsupported);
    std::array<std::int64_t, 3> d{};
    for (int a = 0; a < 3; ++a)
        d[a] = std::int64_t(std::min<std::size_t>(hdr->axis[a].size, std::size_t(INT64_MAX)));
    auto dims = checkDims(d, fileTypeBytes(*type));
    if (!dims)
        return fileError(path, dims.error());
    const std::uint64_t count = std::uint64_t(dims->x) * std::uint64_t(dims->y) * std::uint64_t(dims->z);
    const std::size_t width = fileTypeBytes(*type);
    const NrrdEncoding* enc = nio->encoding;
    const bool gzip = enc == nrrdEncodingGzip;
    const bool bzip2 = enc == nrrdEncodingBzip2;
    if (!gzip && !bzip2 && enc != nrrdEncodingRaw && enc != nrrdEncodingAscii && enc != nrrdEncodingHex)
        return fileError(path, std::string("unsupported encoding ") + enc->name, ErrorCode::unsupported);
    if (enc->isCompression && spec.byteSkip < 0)
        return fileError(path, std::string("a negative byte skip (data at the end of the file) needs raw encoding, not ") +
                                   enc->name);

    // The pieces: one file, or one per slab of pieceDim axes (Teem's _nrrdDataFNCheck).
    std::vector<NrrdPiece> pieces;
    if (spec.kind == NrrdDataSpec::Kind::Attached) {
        pieces.push_back({std::filesystem::path(path).filename().string(), path});
    } else if (spec.kind == NrrdDataSpec::Kind::Single) {
        pieces.push_back({spec.names[0], nrrdDataPath(path, spec.names[0])});
    } else {
        std::uint64_t files = spec.names.size();
        if (spec.kind == NrrdDataSpec::Kind::Template)
            files = std::uint64_t((spec.fnMax - spec.fnMin) / spec.fnStep + 1);
        const unsigned pieceDim = spec.pieceDim.value_or(2);
        if (pieceDim < 1 || pieceDim > 3)
            return fileError(path, "data file pieces of dimension " + std::to_string(pieceDim) + " (valid: 1 to 3)");
        const std::int64_t sizes[3] = {dims->x, dims->y, dims->z};
        std::uint64_t expected = 1;
        for (unsigned a = pieceDim; a < 3; ++a)
            expected *= std::uint64_t(sizes[a]);
        const bool fits = files != 0 && (pieceDim < 3 ? files == expected
                                                      : files <= std::uint64_t(dims->z) && std::uint64_t(dims->z) % files == 0);
        if (!fits)
            return fileError(path, "the header names " + std::to_string(files) + " data files for " +
                                       (pieceDim < 3 ? std::to_string(expected) + " pieces of dimension " + std::to_string(pieceDim)
                                                     : "a last axis of " + std::to_string(dims->z) + " slices"));
        constexpr std::uint64_t kMaxFiles = 65536; // a slice per file along the longest axis
        if (files > kMaxFiles)
            return fileError(path, std::to_string(files) + " data files exceed the limit of " + std::to_string(kMaxFiles));
        for (std::uint64_t i = 0; i < files; ++i) {
            const std::string name = spec.kind == NrrdDataSpec::Kind::List
                                         ? spec.names[i]
                                         : spec.templ.name(spec.fnMin + std::int64_t(i) * spec.fnStep);
            pieces.push_back({name, nrrdDataPath(path, name)});
        }
    }
    const std::uint64_t pieceCount = count / pieces.size();
    const std::uint64_t pieceBytes = pieceCount * width;

    // Every piece opened and skipped, and its length checked, before anything is allocated.
    const std::uint64_t skip = enc->isCompression ? std::uint64_t(spec.byteSkip) : 0; // in the inflated stream
    for (NrrdPiece& piece : pieces) {
        auto f = openNrrdPiece(piece, spec, enc, pieceBytes, spec.kind == NrrdDataSpec::Kind::Attached ? spec.attachedAt : 0);
        if (!f)
            return fileError(path, f.failure());
        const std::uint64_t avail = piece.avail;
        if (enc == nrrdEncodingRaw && avail < pieceBytes)
            return fileError(path, truncatedText(pieceBytes, avail));
        if (gzip && avail * kDeflateMaxRatio < pieceBytes + skip)
            return fileError(path, "truncated data (expected " + std::to_string(pieceBytes) + " bytes; a gzip stream of " +
                                       std::to_string(avail) + " bytes cannot hold them)");
        if (enc == nrrdEncodingHex && avail < 2 * pieceBytes)
            return fileError(path, "truncated data (expected " + std::to_string(pieceBytes) + " bytes as " +
                                       std::to_string(2 * pieceBytes) + " hex digits, found " + std::to_string(avail) +
                                       " characters)");
        if (enc == nrrdEncodingAscii && avail + 1 < 2 * pieceCount)
            return fileError(path, "truncated data (expected " + std::to_string(pieceCount) + " numbers, found " +
                                       std::to_string(avail) + " characters)");
        // bzip2's expansion has no useful bound (a few bytes can claim gigabytes): the stream is
        // decoded once counting only, so that the samples are allocated only for data that is there.
        if (bzip2)
            if (auto p = bzip2Problem(inflateBzip2(f->get(), skip, nullptr, pieceBytes), skip, pieceBytes))
                return fileError(path, *p);
    }
    auto geometry = nrrdLattice(hdr.get(), *dims);
    if (!geometry)
        return fileError(path, geometry.failure());
    src.geometry = std::move(*geometry);
    src.type = *type;
    src.count = count;
    src.width = width;
    src.enc = enc;
    src.pieces = std::move(pieces);
    src.pieceCount = pieceCount;
    src.pieceBytes = pieceBytes;
    src.skip = skip;
    src.swap = width > 1 && enc->endianMatters && nio->endian != airMyEndian();
    src.hdr = std::move(hdr);
    src.nio = std::move(nio);
    return src;
}

Result<Volume> readNrrdLocked(const std::string& path)
{
    auto srcOr = openNrrdSource(path);
    if (!srcOr)
        return srcOr.failure();
    NrrdSource& src = *srcOr;
    TeemQuiet quiet;
    const NrrdEncoding* enc = src.enc;
    const bool gzip = enc == nrrdEncodingGzip;
    const bool bzip2 = enc == nrrdEncodingBzip2;
    const std::uint64_t skip = src.skip, pieceBytes = src.pieceBytes, pieceCount = src.pieceCount;
    Volume vol = std::move(src.geometry);
    const auto& pieces = src.pieces;
    const auto& hdr = src.hdr;
    const auto& nio = src.nio;
    const FileType* type = &src.type;
    const std::uint64_t count = src.count;
    const bool swap = src.swap;
    // The samples, piece by piece, straight into the volume where the type is kept. gzip is
    // inflated to the end of each stream (its CRC and length checked: Teem's reader stops once
    // it has the bytes it needs, so a corrupt stream could decode to wrong samples).
    auto samples = readSamples(std::size_t(count), *type, swap, std::nullopt, [&](void* dst) -> std::optional<std::string> {
        auto* out = static_cast<unsigned char*>(dst);
        for (const NrrdPiece& piece : pieces) {
            FilePtr f(std::fopen(piece.path.c_str(), "rb"));
            if (!f || fseeko(f.get(), off_t(piece.at), SEEK_SET) != 0)
                return "cannot reopen the data file '" + piece.name + "'";
            std::optional<std::string> problem;
            if (gzip)
                problem = gzipProblem(inflateGzip(f.get(), skip, out, pieceBytes), skip, pieceBytes);
            else if (bzip2)
                problem = bzip2Problem(inflateBzip2(f.get(), skip, out, pieceBytes), skip, pieceBytes);
            else if (enc == nrrdEncodingRaw) {
                if (std::fread(out, 1, std::size_t(pieceBytes), f.get()) != pieceBytes)
                    problem = std::string("read error: ") + std::strerror(errno);
            } else if (enc->read(f.get(), out, std::size_t(pieceCount), hdr.get(), nio.get())) {
                problem = biffMessage(); // Teem's ascii or hex decoder
            }
            if (problem)
                return problem;
            out += pieceBytes;
        }
        return std::nullopt;
    });
    if (!samples)
        return fileError(path, samples.failure());
    vol.samples = std::move(*samples);
    vol.updateRange();
    return vol;
}

Result<Volume> readNrrdBlockLocked(const std::string& path, glm::ivec3 lo, glm::ivec3 hi)
{
    auto srcOr = openNrrdSource(path);
    if (!srcOr)
        return srcOr.failure();
    NrrdSource& src = *srcOr;
    TeemQuiet quiet;
    const bool gzip = src.enc == nrrdEncodingGzip;
    if ((src.enc != nrrdEncodingRaw && !gzip) || src.pieces.size() != 1)
        return fileError(path, std::string("reading a part of a NRRD needs raw or gzip encoding in one data file (this is ") +
                                   src.enc->name + (src.pieces.size() != 1 ? ", in several files)" : ")"),
                         ErrorCode::unsupported);
    auto vol = blockOf(src.geometry, lo, hi);
    if (!vol)
        return fileError(path, vol.failure());
    const NrrdPiece& piece = src.pieces[0];
    FilePtr f(std::fopen(piece.path.c_str(), "rb"));
    if (!f || fseeko(f.get(), off_t(piece.at), SEEK_SET) != 0)
        return fileError(path, "cannot reopen the data file '" + piece.name + "'");
    const std::size_t count = vol->lattice.sampleCount();
    std::vector<unsigned char> bytes(count * src.width);
    const glm::ivec3 dims = src.geometry.lattice.dims, n = vol->lattice.dims;
    if (gzip) {
        // Inflated through to the end (its CRC and length checked), keeping the block's rows.
        BlockRows rows(dims, lo, hi, src.width, bytes.data());
        auto r = inflateGzipTo(f.get(), src.skip, src.pieceBytes,
                               [&](std::uint64_t at, const unsigned char* p, std::size_t k) { rows.feed(at, p, k); });
        if (auto problem = gzipProblem(r, src.skip, src.pieceBytes))
            return fileError(path, *problem);
    } else {
        const std::size_t run = std::size_t(n.x) * src.width;
        for (int z = 0; z < n.z; ++z)
            for (int y = 0; y < n.y; ++y) {
                const std::uint64_t at = piece.at + src.geometry.lattice.linearIndex(lo + glm::ivec3(0, y, z)) * src.width;
                if (fseeko(f.get(), off_t(at), SEEK_SET) != 0 ||
                    std::fread(bytes.data() + vol->lattice.linearIndex(glm::ivec3(0, y, z)) * src.width, 1, run,
                               f.get()) != run)
                    return fileError(path, std::string("read error: ") + std::strerror(errno));
            }
    }
    if (src.swap)
        swapBytes(bytes.data(), count, src.width);
    auto samples = toSamples(bytes.data(), count, src.type, std::nullopt);
    if (!samples)
        return fileError(path, samples.failure());
    vol->samples = std::move(*samples);
    vol->updateRange();
    return vol;
}

} // namespace

Result<Volume> readNrrdHeader(const std::string& path)
{
    return guarded(path, [&]() -> Result<Volume> {
        std::lock_guard lock(teemMutex());
        auto src = openNrrdSource(path);
        if (!src)
            return src.failure();
        return std::move(src->geometry);
    });
}

Result<Volume> readNrrdBlock(const std::string& path, glm::ivec3 lo, glm::ivec3 hi)
{
    return guarded(path, [&] {
        std::lock_guard lock(teemMutex());
        return readNrrdBlockLocked(path, lo, hi);
    });
}

Result<Volume> readNrrd(const std::string& path)
{
    return guarded(path, [&] {
        std::lock_guard lock(teemMutex());
        return readNrrdLocked(path);
    });
}

} // namespace bccray
