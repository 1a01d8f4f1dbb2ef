// image.hpp - 8-bit conversion and PNG output that never leaves a partial file.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "result.hpp"

namespace bccray {

// round(clamp(x, 0, 1) * 255) per channel; alpha is written opaque (the image is composited over
// the background already).
std::vector<std::uint8_t> toRgba8(const std::vector<glm::vec4>& pixels);

// A file written under a temporary name beside its destination and renamed into place only by
// commit(); destroyed uncommitted, it removes the temporary. Opening early checks writability
// before any work is done.
class AtomicFile
{
public:
    static Result<AtomicFile> open(const std::string& path);
    AtomicFile(AtomicFile&& o) noexcept;
    AtomicFile& operator=(AtomicFile&&) = delete;
    AtomicFile(const AtomicFile&) = delete;
    ~AtomicFile();

    std::FILE* handle() const { return f_; }
    Result<void> commit();

private:
    AtomicFile(std::string path, std::string tmp, std::FILE* f);
    std::string path_, tmp_;
    std::FILE* f_ = nullptr;
};

// Encodes RGBA8 as PNG into an opened AtomicFile (commit is left to the caller).
Result<void> writePng(AtomicFile& file, int width, int height, const std::vector<std::uint8_t>& rgba);

// Opens, writes and commits in one go.
Result<void> savePng(const std::string& path, int width, int height, const std::vector<std::uint8_t>& rgba);

// A text file, written under a temporary name and renamed when complete.
Result<void> saveText(const std::string& path, const std::string& text);

} // namespace bccray
