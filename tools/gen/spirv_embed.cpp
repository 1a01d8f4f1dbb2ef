// spirv_embed - the build's own steps on a SPIR-V module (CMakeLists.txt: bccray_spirv).
//   spirv_embed INPUT.spv NAME OUTPUT.h
//       checks the module and writes a C++ header that declares it as NAME (its words) and
//       NAME_words (their count), with the assembler directive that puts INPUT's bytes there
//       (.incbin, by INPUT's absolute path); the last step: host/spirv.cpp.in includes the
//       headers. Written out as an array initialiser instead, the 123 modules (123 MB of text)
//       took GCC 6 s to parse, on the build's critical path (docs/building.md).
//   spirv_embed --dont-inline INPUT.spv OUTPUT.spv FUNCTION...
//       sets the DontInline function control on each function whose OpName is FUNCTION followed
//       by glslang's "(" and parameter types, so that spirv-opt's inliner keeps it a function
//       (the box splines: docs/building.md). At least one FUNCTION must be in the module.
// The output is written beside OUTPUT and renamed over it, so that an interrupted build never
// leaves a truncated one. Exit 1 with one line on stderr on any failure.
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace {

int fail(const std::string& message)
{
    std::fprintf(stderr, "spirv_embed: %s\n", message.c_str());
    return 1;
}

// The module's words (little-endian file), or an empty vector and `error` set.
std::vector<std::uint32_t> readModule(const std::string& input, std::string& error)
{
    std::ifstream in(input, std::ios::binary);
    if (!in) {
        error = "cannot open " + input;
        return {};
    }
    std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) {
        error = "cannot read " + input;
        return {};
    }
    if (bytes.size() < 20 || bytes.size() % 4 != 0) {
        error = input + " is not a SPIR-V module (" + std::to_string(bytes.size()) + " bytes)";
        return {};
    }
    std::vector<std::uint32_t> words(bytes.size() / 4);
    for (std::size_t i = 0; i < words.size(); ++i)
        words[i] = std::uint32_t(bytes[4 * i]) | std::uint32_t(bytes[4 * i + 1]) << 8 |
                   std::uint32_t(bytes[4 * i + 2]) << 16 | std::uint32_t(bytes[4 * i + 3]) << 24;
    if (words[0] != 0x07230203u) {
        error = input + " is not a SPIR-V module (magic number)";
        return {};
    }
    return words;
}

// Writes through `write` into OUTPUT.tmp, then renames it over OUTPUT.
template <class Write>
int writeAtomically(const std::string& output, Write write)
{
    const std::string temporary = output + ".tmp";
    {
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        if (!out)
            return fail("cannot write " + temporary);
        write(out);
        out.flush();
        if (!out)
            return fail("cannot write " + temporary);
    }
    std::error_code error;
    std::filesystem::rename(temporary, output, error);
    if (error)
        return fail("cannot rename " + temporary + " to " + output + ": " + error.message());
    return 0;
}

int markDontInline(const std::string& input, const std::string& output, const std::vector<std::string>& functions)
{
    std::string error;
    std::vector<std::uint32_t> words = readModule(input, error);
    if (words.empty())
        return fail(error);
    constexpr std::uint32_t kOpName = 5, kOpFunction = 54, kDontInline = 0x2;
    std::vector<std::uint32_t> ids; // result ids of the named functions
    for (int pass = 0; pass < 2; ++pass) {
        for (std::size_t i = 5; i < words.size();) {
            const std::uint32_t opcode = words[i] & 0xffffu, count = words[i] >> 16;
            if (count == 0 || i + count > words.size())
                return fail(input + ": malformed instruction at word " + std::to_string(i));
            if (pass == 0 && opcode == kOpName && count >= 3) {
                const char* name = reinterpret_cast<const char*>(&words[i + 2]);
                const std::size_t room = 4 * (count - 2);
                for (std::size_t f = 0; f < functions.size(); ++f) {
                    const std::string& fn = functions[f];
                    if (fn.size() + 1 <= room && std::memcmp(name, fn.data(), fn.size()) == 0 && name[fn.size()] == '(') {
                        ids.push_back(words[i + 1]);
                    }
                }
            }
            if (pass == 1 && opcode == kOpFunction && count == 5)
                for (std::uint32_t id : ids)
                    if (words[i + 2] == id)
                        words[i + 3] |= kDontInline;
            i += count;
        }
    }
    // A module need not call every one of them (glslang leaves out what its entry point does not
    // reach: the probe has no gradient), but one that has none was not meant.
    if (ids.empty())
        return fail(input + ": no function named " + functions.front() + (functions.size() > 1 ? " or the others" : ""));
    return writeAtomically(output, [&](std::ofstream& out) {
        for (std::uint32_t w : words) {
            const unsigned char b[4] = {static_cast<unsigned char>(w), static_cast<unsigned char>(w >> 8),
                                        static_cast<unsigned char>(w >> 16), static_cast<unsigned char>(w >> 24)};
            out.write(reinterpret_cast<const char*>(b), 4);
        }
    });
}

int embed(const std::string& input, const std::string& name, const std::string& output)
{
    std::string error;
    const std::vector<std::uint32_t> words = readModule(input, error);
    if (words.empty())
        return fail(error);
    std::error_code ec;
    const std::string path = std::filesystem::absolute(input, ec).lexically_normal().string();
    if (ec)
        return fail("cannot make " + input + " absolute: " + ec.message());
    // The path goes into an assembler string inside a C++ string literal: refuse what would need
    // escaping in either.
    if (path.find_first_of("\\\"\n\r") != std::string::npos)
        return fail(input + ": the path holds a quote, a backslash or a line break (.incbin cannot name it)");
    return writeAtomically(output, [&](std::ofstream& out) {
        out << "// Generated by spirv_embed from " << std::filesystem::path(input).filename().string() << " ("
            << words.size() << " words).\n"
            << "#pragma once\n#include <cstdint>\n"
            << "extern \"C\" __attribute__((visibility(\"hidden\"))) const std::uint32_t " << name << "[];\n"
            << "extern \"C\" __attribute__((visibility(\"hidden\"))) const std::uint32_t " << name << "_words;\n"
            << "__asm__(\".pushsection .rodata\\n\"\n"
            << "        \".balign 4\\n\"\n"
            << "        \".globl " << name << "\\n\"\n"
            << "        \".hidden " << name << "\\n\"\n"
            << "        \"" << name << ":\\n\"\n"
            << "        \".incbin \\\"" << path << "\\\"\\n\"\n"
            << "        \"" << name << "_end:\\n\"\n"
            << "        \".balign 4\\n\"\n"
            << "        \".globl " << name << "_words\\n\"\n"
            << "        \".hidden " << name << "_words\\n\"\n"
            << "        \"" << name << "_words:\\n\"\n"
            << "        \".long (" << name << "_end - " << name << ") / 4\\n\"\n"
            << "        \".popsection\\n\");\n";
    });
}

} // namespace

int main(int argc, char** argv)
{
    if (argc >= 5 && std::strcmp(argv[1], "--dont-inline") == 0)
        return markDontInline(argv[2], argv[3], std::vector<std::string>(argv + 4, argv + argc));
    if (argc != 4)
        return fail("usage: spirv_embed INPUT.spv NAME OUTPUT.h | spirv_embed --dont-inline INPUT.spv OUTPUT.spv FUNCTION...");
    return embed(argv[1], argv[2], argv[3]);
}
