// compression.hpp - gzip (zlib) and bzip2 (libbz2) data of the volume file readers (internal to
// bccray_io), decoded to the end of the stream, so that every member's CRC-32 and length (gzip) and
// the stream's CRCs (bzip2) are checked: a corrupt stream is an error, never silently wrong samples.
#pragma once

#include <cstdint>
#include <functional>
#include <cstdio>
#include <optional>
#include <string>

namespace bccray::io_detail {

// Bytes of gzip input that can expand to `bytes`: deflate's densest code is 258 bytes per 2 bits,
// 1032:1, so a shorter stream is truncated whatever it holds.
constexpr std::uint64_t kDeflateMaxRatio = 1032;

struct InflateOutcome
{
    std::uint64_t produced = 0; // decompressed bytes, skipped ones included
    bool complete = false;      // the last member ended with a valid trailer
    std::string zlibError;      // the stream is corrupt (or the file unreadable)
};

// Decompresses the gzip member(s) from f's position to the end of the file: the first `skip`
// bytes are dropped, the next `size` go to dst (null: counted only), the rest is counted. Bytes
// after a member that do not start another are ignored, as gzip(1) and zlib's gzread do.
InflateOutcome inflateGzip(std::FILE* f, std::uint64_t skip, void* dst, std::uint64_t size);
// The same, the `size` bytes after `skip` handed to sink(offset from skip, bytes, count) in the
// pieces they are inflated in (64 KiB at most): a stream read for part of its data.
InflateOutcome inflateGzipTo(std::FILE* f, std::uint64_t skip, std::uint64_t size,
                             const std::function<void(std::uint64_t, const unsigned char*, std::size_t)>& sink);

// One line for a gzip stream that should hold skip + size bytes, or nothing when it is sound.
std::optional<std::string> gzipProblem(const InflateOutcome& r, std::uint64_t skip, std::uint64_t size);

// bzip2 (libbz2) the same way, to the end of the stream, so that its CRCs are checked. (Teem's
// bzip2 reader also leaks its stream state on a corrupt stream; found by fuzz_nrrd.) One stream:
// bytes after its end are ignored.
InflateOutcome inflateBzip2(std::FILE* f, std::uint64_t skip, void* dst, std::uint64_t size);
std::optional<std::string> bzip2Problem(const InflateOutcome& r, std::uint64_t skip, std::uint64_t size);

} // namespace bccray::io_detail
