#include "nrrd_header.hpp"

#include <algorithm>
#include <cctype>
#include <string_view>
#include <utility>

#include <teem/nrrd.h>

#include "common.hpp"

namespace bccray::io_detail {

namespace {

// Teem's test for a data file template (_nrrdContainsPercentThisAndMore(info, 'd')): the first
// '%' that is not "%%" starts a conversion of digits and then 'd'.
bool nrrdIsDataFileTemplate(std::string_view v)
{
    std::size_t i = 0;
    for (;;) {
        i = v.find('%', i);
        if (i == std::string_view::npos || i + 1 >= v.size())
            return false;
        if (v[i + 1] != '%')
            break;
        i += 2;
    }
    ++i;
    while (i < v.size() && std::isdigit(static_cast<unsigned char>(v[i])))
        ++i;
    return i < v.size() && v[i] == 'd';
}

Result<NrrdDataFileTemplate> parseDataFileTemplate(std::string_view format)
{
    NrrdDataFileTemplate t;
    bool seen = false;
    for (std::size_t i = 0; i < format.size(); ++i) {
        std::string& out = seen ? t.after : t.before;
        if (format[i] != '%') {
            out += format[i];
            continue;
        }
        if (i + 1 < format.size() && format[i + 1] == '%') {
            out += '%';
            ++i;
            continue;
        }
        std::size_t j = i + 1;
        while (j < format.size() && std::isdigit(static_cast<unsigned char>(format[j])))
            ++j;
        const std::string_view digits = format.substr(i + 1, j - i - 1);
        if (seen || j >= format.size() || format[j] != 'd' || digits.size() > 2)
            return fail("the data file template '" + std::string(format) +
                        "' must hold one conversion %d (with at most a 2-digit width) and %% for a percent sign");
        seen = true;
        t.zeroPad = !digits.empty() && digits[0] == '0';
        for (char c : digits)
            t.width = t.width * 10 + (c - '0');
        i = j;
    }
    return t;
}

} // namespace

bool nrrdLine(std::FILE* f, std::string* line, std::size_t limit, bool* tooLong)
{
    for (std::size_t n = 0;; ++n) {
        const int c = std::getc(f);
        if (c == EOF)
            return false;
        if (n >= limit) {
            if (tooLong)
                *tooLong = true;
            return false;
        }
        if (c == '\n')
            return true;
        if (c == '\r') {
            const int next = std::getc(f);
            if (next != '\n' && next != EOF)
                std::ungetc(next, f);
            return true;
        }
        if (line)
            *line += char(c);
    }
}

Result<NrrdDataSpec> readNrrdHeaderText(const std::string& path)
{
    auto file = openInput(path);
    if (!file)
        return fail(file.error());
    auto isSep = [](char c) { return c == ' ' || c == '\t'; }; // Teem's _nrrdFieldSep
    // Teem's _nrrdGetQuotedString, one after another as its parsers call it: how many closed
    // quoted strings lead the value, and whether an opening quote after them is never closed.
    // (\" is a quote inside one.)
    struct Quoted
    {
        unsigned closed = 0;
        bool unterminated = false;
    };
    auto quotedStrings = [&](std::string_view v) {
        Quoted q;
        std::size_t i = 0;
        for (;;) {
            while (i < v.size() && isSep(v[i]))
                ++i;
            if (i >= v.size() || v[i] != '"')
                return q;
            for (++i; i < v.size() && v[i] != '"'; ++i)
                if (v[i] == '\\' && i + 1 < v.size() && v[i + 1] == '"')
                    ++i;
            if (i >= v.size()) {
                q.unterminated = true;
                return q;
            }
            ++i;
            ++q.closed;
        }
    };
    constexpr std::uint64_t kMaxHeader = 16u << 20;
    NrrdDataSpec spec;
    bool haveDimension = false, haveDataFile = false, haveLineSkip = false, haveByteSkip = false;
    unsigned spaceDim = 0; // from "space dimension" or "space", as Teem will have it
    bool blankLine = false;
    std::uint64_t size = 0;
    for (int lineNo = 1;; ++lineNo) {
        bool tooLong = false;
        std::string text;
        const bool more = nrrdLine(file->get(), &text, std::size_t(size < kMaxHeader ? kMaxHeader - size : 0), &tooLong);
        if (tooLong)
            return fileError(path, lineNo == 1 ? "not a NRRD file (its first line is longer than 16 MiB)"
                                               : "the header is longer than 16 MiB");
        if (!more)
            break;
        size += text.size() + 1;
        if (lineNo == 1) {
            if (text.size() == 8 && text.starts_with("NRRD000") && text[7] >= '1' && text[7] <= '5') {
                spec.magic = text;
                continue;
            }
            std::string shown;
            for (char c : std::string_view(text).substr(0, 60))
                shown += c >= 32 && c < 127 ? c : '?';
            return fileError(path, "not a NRRD file (it starts '" + shown + "', not with a line NRRD0001..NRRD0005)");
        }
        if (text.find('\0') != std::string::npos)
            return fileError(path, "line " + std::to_string(lineNo) + " of the header holds a NUL byte");
        if (spec.kind == NrrdDataSpec::Kind::List) {
            // Teem: every line to the end of the file is a data file name.
            if (!text.empty())
                spec.names.push_back(text);
            continue;
        }
        if (text.empty()) {
            blankLine = true;
            break;
        }
        const std::size_t colon = text.find(": "); // as Teem's _nrrdReadNrrdParseField
        if (text[0] == '#' || colon == std::string::npos) {
            spec.teemHeader += text + "\n";
            continue;
        }
        const std::string field = text.substr(0, colon);
        const int fld = airEnumVal(nrrdField, field.c_str());
        std::string value = text.substr(colon + 2);
        value.erase(0, std::min(value.find_first_not_of(" \t"), value.size()));
        auto before = [&] { return fileError(path, "the field '" + field + "' comes before 'dimension'"); };
        auto twice = [&] { return fileError(path, "the field '" + field + "' appears twice"); };
        switch (fld) {
        case nrrdField_dimension: haveDimension = true; break;
        case nrrdField_sizes:
        case nrrdField_spacings:
        case nrrdField_thicknesses:
        case nrrdField_axis_mins:
        case nrrdField_axis_maxs:
        case nrrdField_space_directions:
        case nrrdField_centers:
        case nrrdField_kinds:
            if (!haveDimension)
                return before();
            break;
        case nrrdField_space_dimension:
            if (std::sscanf(value.c_str(), "%u", &spaceDim) != 1)
                spaceDim = 0; // Teem refuses it
            break;
        case nrrdField_space: spaceDim = nrrdSpaceDimension(airEnumVal(nrrdSpace, value.c_str())); break;
        case nrrdField_labels:
        case nrrdField_units:
        case nrrdField_space_units: {
            if (fld != nrrdField_space_units && !haveDimension)
                return before();
            const Quoted q = quotedStrings(value);
            if (q.unterminated)
                return fileError(path, "a quoted string in '" + field + "' is not closed");
            // Teem reads one string past the space dimension, to refuse it, and leaks it.
            if (fld == nrrdField_space_units && spaceDim > 0 && q.closed > spaceDim)
                return fileError(path, "'" + field + "' holds " + std::to_string(q.closed) + " strings for a space of " +
                                           std::to_string(spaceDim) + " dimensions");
            break;
        }
        case nrrdField_line_skip:
            if (std::exchange(haveLineSkip, true))
                return twice();
            if (std::sscanf(value.c_str(), "%u", &spec.lineSkip) != 1)
                return fileError(path, "cannot parse '" + field + ": " + value + "' (an unsigned integer)");
            continue; // not for Teem
        case nrrdField_byte_skip:
            if (std::exchange(haveByteSkip, true))
                return twice();
            if (std::sscanf(value.c_str(), "%ld", &spec.byteSkip) != 1)
                return fileError(path, "cannot parse '" + field + ": " + value + "' (an integer)");
            continue;
        case nrrdField_data_file: {
            if (std::exchange(haveDataFile, true))
                return twice();
            if (nrrdIsDataFileTemplate(value)) {
                if (!haveDimension)
                    return before();
                const std::size_t end = std::min(value.find_first_of(" \t"), value.size());
                auto t = parseDataFileTemplate(std::string_view(value).substr(0, end));
                if (!t)
                    return fileError(path, t.error());
                spec.kind = NrrdDataSpec::Kind::Template;
                spec.templ = *t;
                int lo = 0, hi = 0, step = 0;
                unsigned dim = 0;
                const char* nums = value.c_str() + end;
                if (std::sscanf(nums, "%d %d %d", &lo, &hi, &step) != 3)
                    return fileError(path, "the data file template '" + value.substr(0, end) +
                                               "' needs three integers after it (min, max, step)");
                if (std::sscanf(nums, "%d %d %d %u", &lo, &hi, &step, &dim) == 4)
                    spec.pieceDim = dim;
                if (step == 0 || (std::int64_t(hi) - lo) * step < 0)
                    return fileError(path, "the data file numbers " + std::to_string(lo) + " to " + std::to_string(hi) +
                                               " cannot be counted in steps of " + std::to_string(step));
                spec.fnMin = lo;
                spec.fnMax = hi;
                spec.fnStep = step;
            } else if (value.starts_with("LIST")) {
                if (!haveDimension)
                    return before();
                spec.kind = NrrdDataSpec::Kind::List;
                const std::string rest = value.substr(4);
                unsigned dim = 0;
                if (!rest.empty()) {
                    if (std::sscanf(rest.c_str(), "%u", &dim) != 1)
                        return fileError(path, "cannot parse '" + rest + "' after 'data file: LIST' (a dimension)");
                    spec.pieceDim = dim;
                }
            } else {
                spec.kind = NrrdDataSpec::Kind::Single;
                spec.names.push_back(value);
            }
            continue;
        }
        default: break;
        }
        spec.teemHeader += text + "\n";
    }
    if (spec.kind == NrrdDataSpec::Kind::Attached) {
        if (!blankLine)
            return fileError(path, "the header ends without the blank line before the data, and names no data file");
        const off_t at = ftello(file->get());
        spec.attachedAt = at > 0 ? std::uint64_t(at) : 0;
    }
    for (const std::string& name : spec.names)
        if (name == "-")
            return fileError(path, "data from standard input ('data file: -') is not supported");
    spec.teemHeader += "\n";
    return spec;
}

} // namespace bccray::io_detail
