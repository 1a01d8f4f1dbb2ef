// common.hpp - what the volume file readers and writers share (internal to bccray_io): one-line
// errors, numbers as text, input files, and the checks of a header's claims that every reader makes
// before it allocates anything.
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

#include <glm/glm.hpp>

#include "result.hpp"
#include "volume.hpp"

namespace bccray::io_detail {

Error fileError(const std::string& path, const std::string& what);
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

// The header's claim, checked before anything is allocated.
Result<glm::ivec3> checkDims(const std::array<std::int64_t, 3>& d, std::size_t bytesPerSample);
Result<glm::dvec3> checkSpacing(glm::dvec3 s, const char* what);
Volume ccVolume(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin);

// Nothing escapes: a failed allocation (or any other exception) becomes an error.
template <class F>
auto guarded(const std::string& path, F&& f) -> decltype(f())
{
    try {
        return f();
    } catch (const std::bad_alloc&) {
        return fileError(path, "out of memory");
    } catch (const std::exception& e) {
        return fileError(path, e.what());
    }
}

} // namespace bccray::io_detail
