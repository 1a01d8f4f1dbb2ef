#include "common.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <system_error>

#include <sys/stat.h>

#include "volume_io.hpp"

namespace bccray::io_detail {

Error fileError(const std::string& path, const std::string& what, ErrorCode code)
{
    return fail(code, path + ": " + what);
}

Error fileError(const std::string& path, const Error& cause)
{
    return fail(cause, path);
}

bool endsWithNoCase(std::string_view s, std::string_view suffix)
{
    if (s.size() < suffix.size())
        return false;
    const std::string_view tail = s.substr(s.size() - suffix.size());
    for (std::size_t i = 0; i < suffix.size(); ++i)
        if (std::tolower(static_cast<unsigned char>(tail[i])) != std::tolower(static_cast<unsigned char>(suffix[i])))
            return false;
    return true;
}

std::string dimsText(const std::array<std::int64_t, 3>& d)
{
    return std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]);
}

std::string numberText(double v)
{
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

std::string vecText(glm::dvec3 v)
{
    return numberText(v.x) + " " + numberText(v.y) + " " + numberText(v.z);
}

std::optional<glm::dvec3> parseVec3(std::string_view s)
{
    glm::dvec3 v(0.0);
    const char* p = s.data();
    const char* end = s.data() + s.size();
    for (int c = 0; c < 3; ++c) {
        while (p < end && (*p == ' ' || *p == '\t'))
            ++p;
        const auto r = std::from_chars(p, end, v[c]);
        if (r.ec != std::errc())
            return std::nullopt;
        p = r.ptr;
    }
    while (p < end && (*p == ' ' || *p == '\t'))
        ++p;
    if (p != end)
        return std::nullopt;
    return v;
}

bool finite3(glm::dvec3 v)
{
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

Result<std::uint64_t> inputFileSize(const std::string& path)
{
    if (path.empty())
        return fail("input path is empty"); // the caller's: invalid_argument
    struct stat st;
    if (::stat(path.c_str(), &st) != 0)
        return fileError(path, errno == ENOENT ? std::string("no such file") : std::strerror(errno));
    if (S_ISDIR(st.st_mode))
        return fileError(path, "is a directory, not a volume file");
    if (!S_ISREG(st.st_mode))
        return fileError(path, "not a regular file");
    if (st.st_size == 0)
        return fileError(path, "empty file");
    return std::uint64_t(st.st_size);
}

Result<FilePtr> openInput(const std::string& path)
{
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f)
        return fileError(path, std::string("cannot open: ") + std::strerror(errno));
    return FilePtr(f);
}

std::uint64_t fileSizeOf(std::FILE* f)
{
    struct stat st;
    if (::fstat(fileno(f), &st) != 0 || st.st_size < 0)
        return 0;
    return std::uint64_t(st.st_size);
}

std::string truncatedText(std::uint64_t expected, std::uint64_t found)
{
    return "truncated data (expected " + std::to_string(expected) + " bytes, found " + std::to_string(found) + ")";
}

Result<glm::ivec3> checkDims(const std::array<std::int64_t, 3>& d, std::size_t bytesPerSample)
{
    for (int a = 0; a < 3; ++a)
        if (d[a] < 1)
            return fail("invalid dimensions " + dimsText(d) + " (each must be at least 1)");
    for (int a = 0; a < 3; ++a)
        if (d[a] > kMaxVolumeDim)
            return fail("dimensions " + dimsText(d) + " exceed the limit of " + std::to_string(kMaxVolumeDim) +
                        " samples per axis");
    const std::uint64_t n = std::uint64_t(d[0]) * std::uint64_t(d[1]) * std::uint64_t(d[2]);
    if (n > kMaxSamples)
        return fail("dimensions " + dimsText(d) + " (" + std::to_string(n) + " samples) exceed the limit of " +
                    std::to_string(kMaxSamples) + " samples");
    if (n * bytesPerSample > kMaxVolumeFileBytes)
        return fail("dimensions " + dimsText(d) + " (" + std::to_string(n * bytesPerSample) +
                    " bytes of data) exceed the limit of " + std::to_string(kMaxVolumeFileBytes) + " bytes");
    return glm::ivec3(int(d[0]), int(d[1]), int(d[2]));
}

Result<glm::dvec3> checkSpacing(glm::dvec3 s, const char* what)
{
    static const char* axes[] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(s[a]) || s[a] == 0.0)
            return fail(std::string("invalid ") + what + " " + numberText(s[a]) + " along " + axes[a] +
                        " (must be finite and non-zero)");
    return glm::abs(s);
}

Volume ccVolume(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin)
{
    Volume vol;
    vol.lattice.grid = Grid::CC;
    vol.lattice.dims = dims;
    vol.lattice.spacing = spacing;
    vol.lattice.origin = origin;
    vol.boxMin = vol.lattice.boundsMin();
    vol.boxMax = vol.lattice.boundsMax();
    return vol;
}

BlockRows::BlockRows(glm::ivec3 dims, glm::ivec3 lo, glm::ivec3 hi, std::size_t width, unsigned char* dst)
    : dims_(dims), lo_(lo), hi_(hi), width_(width), dst_(dst)
{
}

void BlockRows::feed(std::uint64_t at, const unsigned char* p, std::size_t n)
{
    const std::uint64_t rowBytes = std::uint64_t(dims_.x) * width_;
    const std::uint64_t x0 = std::uint64_t(lo_.x) * width_, x1 = std::uint64_t(hi_.x) * width_;
    const std::uint64_t blockRow = x1 - x0;
    const std::uint64_t end = at + n;
    while (at < end) {
        const std::uint64_t row = at / rowBytes, inRow = at % rowBytes;
        const std::uint64_t rowEnd = std::min(end, (row + 1) * rowBytes);
        const std::int64_t y = std::int64_t(row % std::uint64_t(dims_.y)), z = std::int64_t(row / std::uint64_t(dims_.y));
        if (z >= lo_.z && z < hi_.z && y >= lo_.y && y < hi_.y) {
            // The part of this row's bytes [inRow, inRow + (rowEnd - at)) within [x0, x1).
            const std::uint64_t from = std::max(inRow, x0), to = std::min(inRow + (rowEnd - at), x1);
            if (from < to) {
                const std::uint64_t out =
                    ((std::uint64_t(z - lo_.z) * std::uint64_t(hi_.y - lo_.y) + std::uint64_t(y - lo_.y)) * blockRow) +
                    (from - x0);
                std::memcpy(dst_ + out, p + (from - inRow), std::size_t(to - from));
            }
        }
        p += rowEnd - at;
        at = rowEnd;
    }
}

Result<Volume> blockOf(const Volume& whole, glm::ivec3 lo, glm::ivec3 hi)
{
    const glm::ivec3 n = whole.lattice.dims;
    for (int a = 0; a < 3; ++a)
        if (!(lo[a] >= 0 && lo[a] < hi[a] && hi[a] <= n[a]))
            return fail("block " + dimsText({lo.x, lo.y, lo.z}) + " to " + dimsText({hi.x, hi.y, hi.z}) +
                        " is not within the lattice of " + dimsText({n.x, n.y, n.z}));
    if (whole.lattice.grid == Grid::BCC && lo.z % 2 != 0)
        return fail("a BCC block starts on an even plane");
    Volume v;
    v.lattice = whole.lattice;
    v.lattice.dims = hi - lo;
    v.lattice.origin = whole.lattice.position(lo);
    v.boxMin = whole.boxMin;
    v.boxMax = whole.boxMax;
    return v;
}

} // namespace bccray::io_detail
