// fuzz_support.hpp - what the libFuzzer targets share: the readers take paths, so each input is
// written to a file in a directory of this process's own (removed at exit), under the name that
// selects the format.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace bccray::fuzz {

inline const std::filesystem::path& workDir()
{
    static const std::filesystem::path dir = [] {
        std::string tmpl = (std::filesystem::temp_directory_path() / "bccray-fuzz-XXXXXX").string();
        if (!::mkdtemp(tmpl.data()))
            std::abort();
        static std::filesystem::path removeAtExit;
        removeAtExit = tmpl;
        std::atexit([] {
            std::error_code ec;
            std::filesystem::remove_all(removeAtExit, ec);
        });
        return std::filesystem::path(tmpl);
    }();
    return dir;
}

// Writes `size` bytes to `name` in the work directory and returns its path.
inline std::string writeInput(const std::string& name, const std::uint8_t* data, std::size_t size)
{
    const std::string path = (workDir() / name).string();
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f || (size && std::fwrite(data, 1, size, f) != size) || std::fclose(f) != 0)
        std::abort();
    return path;
}

// Removes the work directory's files, so that one input's files are not another's.
inline void clearInputs()
{
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(workDir(), ec))
        std::filesystem::remove(e.path(), ec);
}

} // namespace bccray::fuzz
