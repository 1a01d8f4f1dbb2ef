#include "compression.hpp"

#include <algorithm>
#include <cstring>
#include <vector>

#include <bzlib.h>
#include <zlib.h>

#include "common.hpp"

namespace bccray::io_detail {

InflateOutcome inflateGzipTo(std::FILE* f, std::uint64_t skip, std::uint64_t size,
                             const std::function<void(std::uint64_t, const unsigned char*, std::size_t)>& sink)
{
    InflateOutcome out;
    z_stream zs{};
    if (inflateInit2(&zs, 15 + 16) != Z_OK) { // 15-bit window, gzip wrapper only
        out.zlibError = "zlib initialisation failed";
        return out;
    }
    struct End
    {
        z_stream* z;
        ~End() { inflateEnd(z); }
    } end{&zs};
    std::vector<unsigned char> in(std::size_t(1) << 16), scratch(std::size_t(1) << 16);
    bool inMember = true;
    for (;;) {
        if (zs.avail_in == 0) {
            const std::size_t got = std::fread(in.data(), 1, in.size(), f);
            if (got == 0) {
                if (std::ferror(f))
                    out.zlibError = "read error";
                break;
            }
            zs.next_in = in.data();
            zs.avail_in = uInt(got);
        }
        if (!inMember) {
            if (zs.next_in[0] != 0x1f)
                break; // trailing bytes, not another member
            inflateReset(&zs);
            inMember = true;
        }
        zs.next_out = scratch.data();
        zs.avail_out = uInt(scratch.size());
        const int rc = inflate(&zs, Z_NO_FLUSH);
        const std::uint64_t made = scratch.size() - zs.avail_out;
        // The part of [produced, produced + made) within [skip, skip + size), to the sink.
        const std::uint64_t from = std::max(out.produced, skip), to = std::min(out.produced + made, skip + size);
        if (from < to)
            sink(from - skip, scratch.data() + (from - out.produced), std::size_t(to - from));
        out.produced += made;
        if (rc == Z_STREAM_END) {
            inMember = false;
            continue;
        }
        if (rc == Z_OK || rc == Z_BUF_ERROR) // Z_BUF_ERROR: needs input, read at the top
            continue;
        out.zlibError = zs.msg ? zs.msg : "zlib error " + std::to_string(rc);
        break;
    }
    out.complete = !inMember && out.zlibError.empty();
    return out;
}

InflateOutcome inflateGzip(std::FILE* f, std::uint64_t skip, void* dst, std::uint64_t size)
{
    auto* d = static_cast<unsigned char*>(dst);
    return inflateGzipTo(f, skip, dst ? size : 0, [d](std::uint64_t at, const unsigned char* p, std::size_t n) {
        std::memcpy(d + at, p, n);
    });
}

std::optional<std::string> gzipProblem(const InflateOutcome& r, std::uint64_t skip, std::uint64_t size)
{
    if (!r.zlibError.empty())
        return "corrupt gzip data (" + r.zlibError + ")";
    if (r.produced < skip + size)
        return truncatedText(size, r.produced > skip ? r.produced - skip : 0);
    if (!r.complete)
        return std::string("truncated gzip stream (it ends before its CRC-32 trailer)");
    return std::nullopt;
}

InflateOutcome inflateBzip2(std::FILE* f, std::uint64_t skip, void* dst, std::uint64_t size)
{
    InflateOutcome out;
    bz_stream bz{};
    if (BZ2_bzDecompressInit(&bz, 0, 0) != BZ_OK) {
        out.zlibError = "libbz2 initialisation failed";
        return out;
    }
    struct End
    {
        bz_stream* b;
        ~End() { BZ2_bzDecompressEnd(b); }
    } end{&bz};
    std::vector<char> in(std::size_t(1) << 16), scratch(std::size_t(1) << 16);
    constexpr std::uint64_t kChunk = std::uint64_t(1) << 30;
    bool ended = false;
    while (!ended) {
        if (bz.avail_in == 0) {
            const std::size_t got = std::fread(in.data(), 1, in.size(), f);
            if (got == 0) {
                if (std::ferror(f))
                    out.zlibError = "read error";
                break;
            }
            bz.next_in = in.data();
            bz.avail_in = unsigned(got);
        }
        char* o;
        std::uint64_t room;
        if (out.produced < skip) {
            o = scratch.data();
            room = std::min<std::uint64_t>(scratch.size(), skip - out.produced);
        } else if (dst && out.produced < skip + size) {
            o = static_cast<char*>(dst) + (out.produced - skip);
            room = std::min(kChunk, skip + size - out.produced);
        } else {
            o = scratch.data();
            room = scratch.size();
        }
        bz.next_out = o;
        bz.avail_out = unsigned(room);
        const int rc = BZ2_bzDecompress(&bz);
        out.produced += room - bz.avail_out;
        if (rc == BZ_STREAM_END)
            ended = true;
        else if (rc != BZ_OK) {
            out.zlibError = rc == BZ_DATA_ERROR_MAGIC ? "not a bzip2 stream" : "libbz2 error " + std::to_string(rc);
            break;
        }
    }
    out.complete = ended && out.zlibError.empty();
    return out;
}

std::optional<std::string> bzip2Problem(const InflateOutcome& r, std::uint64_t skip, std::uint64_t size)
{
    if (!r.zlibError.empty())
        return "corrupt bzip2 data (" + r.zlibError + ")";
    if (r.produced < skip + size)
        return truncatedText(size, r.produced > skip ? r.produced - skip : 0);
    if (!r.complete)
        return std::string("truncated bzip2 stream (it ends before its end-of-stream marker)");
    return std::nullopt;
}

} // namespace bccray::io_detail
