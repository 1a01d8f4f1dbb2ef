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

// Exactly `count` comma-separated finite numbers.
bool parseList(const std::string& text, std::size_t count, std::vector<double>& out)
{
    out.clear();
    std::size_t start = 0;
    while (true) {
        const std::size_t comma = text.find(',', start);
        double v = 0.0;
        if (!parseDouble(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start), &v))
            return false;
        out.push_back(v);
        if (comma == std::string::npos)
            break;
        start = comma + 1;
    }
    return out.size() == count;
}

} // namespace

Result<std::pair<glm::dvec3, glm::dvec3>> parseBox(const std::string& flag, const std::string& text)
{
    std::vector<double> v;
    if (!parseList(text, 6, v))
        return fail(flag + " expects six comma-separated numbers xmin,ymin,zmin,xmax,ymax,zmax, got '" + text + "'");
    return std::pair(glm::dvec3(v[0], v[1], v[2]), glm::dvec3(v[3], v[4], v[5]));
}

Result<std::vector<glm::dvec4>> parsePlanes(const std::string& flag, const std::string& text)
{
    std::vector<glm::dvec4> planes;
    std::size_t start = 0;
    while (start < text.size()) {
        const std::size_t semi = text.find(';', start);
        const std::string part = text.substr(start, semi == std::string::npos ? std::string::npos : semi - start);
        std::vector<double> v;
        if (!parseList(part, 4, v))
            return fail(flag + " expects planes a,b,c,d separated by ';' (a x + b y + c z + d >= 0 is kept), got '" +
                        part + "'");
        planes.emplace_back(v[0], v[1], v[2], v[3]);
        if (semi == std::string::npos)
            break;
        start = semi + 1;
    }
    return planes;
}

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
