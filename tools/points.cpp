#include "points.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>

namespace bccray::cli {

namespace {

const char* skipSpace(const char* p, const char* end)
{
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\r'))
        ++p;
    return p;
}

// Parses "x y z" (whitespace separated, finite in single precision); false on anything else.
bool parsePoint(const char* p, const char* end, glm::vec3* out)
{
    for (int c = 0; c < 3; ++c) {
        p = skipSpace(p, end);
        double v = 0.0;
        auto [next, ec] = std::from_chars(p, end, v);
        if (ec != std::errc() || next == p || !std::isfinite(float(v)))
            return false;
        if (next < end && *next != ' ' && *next != '\t' && *next != '\r')
            return false;
        (*out)[c] = float(v);
        p = next;
    }
    return skipSpace(p, end) == end;
}

} // namespace

Result<std::vector<glm::vec3>> readPoints(std::FILE* f, const std::string& where)
{
    std::vector<glm::vec3> pts;
    char* line = nullptr;
    std::size_t cap = 0;
    ssize_t len;
    std::size_t lineNo = 0, blankSince = 0; // blank lines are allowed at the end only
    bool bad = false;
    std::string text;
    while ((len = ::getline(&line, &cap, f)) >= 0) {
        ++lineNo;
        const char* end = line + len;
        if (end > line && end[-1] == '\n')
            --end;
        if (skipSpace(line, end) == end) {
            if (!blankSince)
                blankSince = lineNo;
            continue;
        }
        glm::vec3 p;
        if (blankSince || !parsePoint(line, end, &p)) {
            if (blankSince)
                lineNo = blankSince;
            for (const char* c = line; c < end && text.size() < 60; ++c)
                text += (*c >= 32 && *c < 127) ? *c : '?';
            bad = true;
            break;
        }
        pts.push_back(p);
    }
    const bool readError = std::ferror(f) != 0;
    std::free(line);
    if (bad)
        return fail(where + ":" + std::to_string(lineNo) +
                    ": expected three numbers 'x y z' (finite in single precision), got '" +
                    (blankSince == lineNo ? std::string() : text) + "'");
    if (readError)
        return fail("reading " + where + " failed");
    return pts;
}

} // namespace bccray::cli
