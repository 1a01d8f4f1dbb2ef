#include "args.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>

namespace bccray::cli {

namespace {

bool parseDouble(const std::string& s, double* out)
{
    if (s.empty())
        return false;
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end != s.c_str() + s.size() || !std::isfinite(v))
        return false;
    *out = v;
    return true;
}

} // namespace

Result<glm::dvec3> parseVec3(const std::string& flag, const std::string& text)
{
    glm::dvec3 v;
    std::size_t start = 0;
    for (int c = 0; c < 3; ++c) {
        const std::size_t comma = text.find(',', start);
        const bool last = c == 2;
        if (last != (comma == std::string::npos))
            return fail(flag + " expects three comma-separated numbers x,y,z, got '" + text + "'");
        const std::string part = text.substr(start, last ? std::string::npos : comma - start);
        if (!parseDouble(part, &v[c]))
            return fail(flag + ": '" + part + "' is not a finite number");
        start = comma + 1;
    }
    return v;
}

Result<glm::ivec2> parseSize(const std::string& flag, const std::string& text)
{
    const std::size_t x = text.find('x');
    glm::ivec2 s{0, 0};
    if (x != std::string::npos) {
        const char* b = text.data();
        const char* e = b + text.size();
        auto r1 = std::from_chars(b, b + x, s.x);
        auto r2 = std::from_chars(b + x + 1, e, s.y);
        if (r1.ec == std::errc() && r1.ptr == b + x && r2.ec == std::errc() && r2.ptr == e && s.x > 0 && s.y > 0)
            return s;
    }
    return fail(flag + " expects WIDTHxHEIGHT with positive integers, got '" + text + "'");
}

} // namespace bccray::cli
