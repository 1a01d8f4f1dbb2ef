// common.hpp - what the volume file readers and writers share (internal to bccray_io): one-line
// errors, numbers as text, input files, and the checks of a header's claims that every reader makes
// before it allocates anything.
//
// Error codes: io_error where a file cannot be opened, read, written or renamed, is truncated, or its
// contents are malformed or beyond the readers' limits; unsupported where a well-formed file holds
// what bccray does not read (the message says "unsupported" or "not supported"); invalid_argument
// for what the caller passed (an empty path, a raw layout, an output name, the volume to write);
// out_of_host_memory for a failed allocation. An error from a helper is passed on whole, its code kept.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <memory>
#include <new>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include <glm/glm.hpp>

#include "result.hpp"
#include "volume.hpp"

namespace bccray::io_detail {

// "<path>: <what>", an io_error unless told otherwise.
Error fileError(const std::string& path, const std::string& what, ErrorCode code = ErrorCode::io_error);
// "<path>: <cause's message>", with the cause's code.
Error fileError(const std::string& path, const Error& cause);
// An io_error without a path in front (a helper's; its caller adds the path).
inline Error ioFail(std::string message)
{
    return fail(ErrorCode::io_error, std::move(message));
}
bool endsWithNoCase(std::string_view s, std::string_view suffix);
std::string dimsText(const std::array<std::int64_t, 3>& d);
// Shortest decimal that reads back as the same double.
std::string numberText(double v);
std::string vecText(glm::dvec3 v);
// Three space-separated numbers and nothing else.
std::optional<glm::dvec3> parseVec3(std::string_view s);
bool finite3(glm::dvec3 v);

struct FileCloser
{
    void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

// The input must be a non-empty regular file; returns its size. Checked up front so that a missing
// file, a directory or an empty file gets a plain message rather than whatever a library makes of it.
Result<std::uint64_t> inputFileSize(const std::string& path);
Result<FilePtr> openInput(const std::string& path);
std::uint64_t fileSizeOf(std::FILE* f);

std::string truncatedText(std::uint64_t expected, std::uint64_t found);

// The header's claim, checked before anything is allocated. Both give invalid_argument, the code of
// a check of what the caller gave (a raw layout, a volume to write); a reader checking a file's
// header reports them as io_error: fileError(path, x.error()).
Result<glm::ivec3> checkDims(const std::array<std::int64_t, 3>& d, std::size_t bytesPerSample);
Result<glm::dvec3> checkSpacing(glm::dvec3 s, const char* what);
Volume ccVolume(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin);

// Copies the samples of the block [lo, hi) of a lattice of `dims` (x fastest, `width` bytes a
// value) out of the lattice's bytes as they arrive: feed(at, p, n) hands bytes [at, at + n) of
// the whole, in any pieces, in order or not; dst holds the block (x fastest) when all have come.
class BlockRows
{
public:
    BlockRows(glm::ivec3 dims, glm::ivec3 lo, glm::ivec3 hi, std::size_t width, unsigned char* dst);
    void feed(std::uint64_t at, const unsigned char* p, std::size_t n);

private:
    glm::ivec3 dims_, lo_, hi_;
    std::size_t width_;
    unsigned char* dst_;
};

// The lattice of the samples [lo, hi) of `whole` (origin at lo's position), with whole's box;
// an error unless 0 <= lo < hi <= dims (BCC: lo.z even, a primary plane first).
Result<Volume> blockOf(const Volume& whole, glm::ivec3 lo, glm::ivec3 hi);

// Nothing escapes: a failed allocation becomes out_of_host_memory, any other exception internal.
template <class F>
auto guarded(const std::string& path, F&& f) -> decltype(f())
{
    try {
        return f();
    } catch (const std::bad_alloc&) {
        return fileError(path, "out of memory", ErrorCode::out_of_host_memory);
    } catch (const std::exception& e) {
        return fileError(path, e.what(), ErrorCode::internal);
    }
}

} // namespace bccray::io_detail
