#include "image.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <sys/stat.h>
#include <unistd.h>

// Static: an application that links the library and has its own stb_image_write gets no clash.
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO
#include <stb/stb_image_write.h>

namespace bccray {

std::vector<std::uint8_t> toRgba8(const std::vector<glm::vec4>& pixels)
{
    std::vector<std::uint8_t> out(pixels.size() * 4);
    auto q = [](float x) {
        const float c = x < 0.0f ? 0.0f : (x > 1.0f ? 1.0f : x);
        return std::uint8_t(std::floor(c * 255.0f + 0.5f));
    };
    for (std::size_t i = 0; i < pixels.size(); ++i) {
        out[4 * i + 0] = q(pixels[i].r);
        out[4 * i + 1] = q(pixels[i].g);
        out[4 * i + 2] = q(pixels[i].b);
        out[4 * i + 3] = 255;
    }
    return out;
}

AtomicFile::AtomicFile(std::string path, std::string tmp, std::FILE* f)
    : path_(std::move(path)), tmp_(std::move(tmp)), f_(f)
{
}

AtomicFile::AtomicFile(AtomicFile&& o) noexcept : path_(std::move(o.path_)), tmp_(std::move(o.tmp_)), f_(o.f_)
{
    o.f_ = nullptr;
    o.tmp_.clear();
}

AtomicFile::~AtomicFile()
{
    if (f_)
        std::fclose(f_);
    if (!tmp_.empty())
        std::remove(tmp_.c_str());
}

Result<AtomicFile> AtomicFile::open(const std::string& path)
{
    if (path.empty())
        return fail("output path is empty");
    struct stat st;
    if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
        return fail(ErrorCode::io_error, "cannot write '" + path + "': it is a directory");
    std::string tmp = path + ".tmp" + std::to_string(::getpid());
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f)
        return fail(ErrorCode::io_error, "cannot write '" + path + "': " + std::strerror(errno));
    return AtomicFile(path, std::move(tmp), f);
}

Result<void> AtomicFile::commit()
{
    if (!f_)
        return fail("'" + path_ + "' was already committed");
    const bool flushed = std::fflush(f_) == 0 && !std::ferror(f_);
    const bool closed = std::fclose(f_) == 0;
    f_ = nullptr;
    if (!flushed || !closed)
        return fail(ErrorCode::io_error, "writing '" + path_ + "' failed: " + std::strerror(errno));
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0)
        return fail(ErrorCode::io_error, "cannot rename onto '" + path_ + "': " + std::strerror(errno));
    tmp_.clear();
    return {};
}

Result<void> writePng(AtomicFile& file, int width, int height, const std::vector<std::uint8_t>& rgba)
{
    struct Sink
    {
        std::FILE* f;
        bool ok;
    } sink{file.handle(), true};
    auto write = [](void* ctx, void* data, int size) {
        auto* s = static_cast<Sink*>(ctx);
        if (std::fwrite(data, 1, std::size_t(size), s->f) != std::size_t(size))
            s->ok = false;
    };
    if (!stbi_write_png_to_func(write, &sink, width, height, 4, rgba.data(), width * 4) || !sink.ok)
        return fail(ErrorCode::io_error, "PNG encoding failed");
    return {};
}

Result<void> savePng(const std::string& path, int width, int height, const std::vector<std::uint8_t>& rgba)
{
    auto f = AtomicFile::open(path);
    if (!f)
        return f.failure();
    if (auto r = writePng(*f, width, height, rgba); !r)
        return r;
    return f->commit();
}

Result<void> saveText(const std::string& path, const std::string& text)
{
    auto f = AtomicFile::open(path);
    if (!f)
        return f.failure();
    if (std::fwrite(text.data(), 1, text.size(), f->handle()) != text.size())
        return fail(ErrorCode::io_error, "writing '" + path + "' failed");
    return f->commit();
}

} // namespace bccray
