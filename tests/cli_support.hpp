// cli_support.hpp - what the `bccray` command tests share (test_cli.cpp, test_cli_files.cpp):
// running the command with its output and exit code captured, counting lines, writing a text file.
#pragma once

#include <array>
#include <cstdio>
#include <string>
#include <sys/wait.h>

#include <doctest/doctest.h>

namespace bccray::cli_test {

struct Run
{
    int code = -1;
    std::string out, err;
};

// Runs bccray with `args` (shell words), capturing stdout and stderr; `wrapper` (shell words) runs
// it, e.g. under xvfb-run.
inline Run runBccray(const std::string& args, const std::string& dir, const std::string& wrapper = "")
{
    const std::string errFile = dir + "/stderr.txt";
    const std::string cmd = wrapper + " '" + BCCRAY_EXE + "' " + args + " 2>'" + errFile + "'";
    Run r;
    FILE* p = popen(cmd.c_str(), "r");
    REQUIRE(p != nullptr);
    std::array<char, 4096> buf{};
    std::size_t n;
    while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0)
        r.out.append(buf.data(), n);
    const int status = pclose(p);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (FILE* e = std::fopen(errFile.c_str(), "r")) {
        while ((n = std::fread(buf.data(), 1, buf.size(), e)) > 0)
            r.err.append(buf.data(), n);
        std::fclose(e);
    }
    return r;
}

inline int lines(const std::string& s)
{
    int n = 0;
    for (char c : s)
        n += c == '\n';
    return n;
}

inline void writeFile(const std::string& path, const std::string& body)
{
    FILE* f = std::fopen(path.c_str(), "w");
    REQUIRE(f);
    std::fputs(body.c_str(), f);
    std::fclose(f);
}

} // namespace bccray::cli_test
