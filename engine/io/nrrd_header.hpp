// nrrd_header.hpp - the lines of a NRRD header, read by bccray before Teem sees them (internal to
// bccray_io; nrrd_read.cpp reads the data):
//
// Teem 1.12's reader, handed a whole file, leaks (memory or an open data file) on many malformed
// inputs, reads standard input for "data file: -", hands a data file template to sprintf as a
// format, and once closed an attached file twice (all found by fuzz_nrrd or by reading its
// source). So bccray reads the header's lines itself, refuses what Teem cannot be trusted with,
// and gives Teem the header only - from memory, without the lines that name and position the
// data ("data file", "line skip", "byte skip"), so that Teem opens nothing. The data files are
// then bccray's: raw, gzip and bzip2 decoded in nrrd_read.cpp, ascii and hex by Teem's own decoders
// (NrrdEncoding::read) on files bccray opened.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "result.hpp"

namespace bccray::io_detail {

// A data file template's one "%[0][width]d" conversion and the text around it ("%%" is a
// percent sign), named as printf would.
struct NrrdDataFileTemplate
{
    std::string before, after;
    bool zeroPad = false;
    int width = 0;
    std::string name(std::int64_t index) const
    {
        std::string digits = std::to_string(index < 0 ? -index : index);
        const std::size_t sign = index < 0 ? 1 : 0;
        if (zeroPad && digits.size() + sign < std::size_t(width))
            digits.insert(0, std::size_t(width) - digits.size() - sign, '0');
        std::string num = (sign ? "-" : "") + digits;
        if (num.size() < std::size_t(width))
            num.insert(0, std::size_t(width) - num.size(), ' ');
        return before + num + after;
    }
};

// One line as Teem's airOneLine reads it: it ends at '\n', '\r' or "\r\n". Appended to *line
// (null: skipped, not kept) up to `limit` characters; false at the end of the file, also after
// characters without a line end (Teem drops such a last line), and (with *tooLong set) once the
// line would pass the limit.
bool nrrdLine(std::FILE* f, std::string* line, std::size_t limit = std::size_t(-1), bool* tooLong = nullptr);

// Where a NRRD's data is, from its header.
struct NrrdDataSpec
{
    enum class Kind
    {
        Attached,
        Single,
        List,
        Template
    } kind = Kind::Attached;
    std::vector<std::string> names; // single or listed names, as written
    NrrdDataFileTemplate templ;
    std::int64_t fnMin = 0, fnMax = 0, fnStep = 0;
    std::optional<unsigned> pieceDim; // "LIST <d>", or the template's 4th number
    unsigned lineSkip = 0;
    long byteSkip = 0;
    std::uint64_t attachedAt = 0; // where the data of an attached NRRD starts (after the blank line)
    std::string magic;            // the first line
    std::string teemHeader;       // the lines after it for Teem: without the three data lines, then a blank line
};

// Reads the header's lines (to the blank line that ends it, or for a LIST to the end of the
// file), refusing what Teem 1.12's parser leaks or crashes on, each found by fuzz_nrrd or by
// reading its parsers:
//  - a first line that is not exactly a NRRD magic: Teem reads more formats than NRRD under any
//    name (plain text, PNM, VTK, ...), which bccray refuses anyway, and its text reader leaks on
//    malformed input, as does its NRRD reader on a line that only begins with the magic;
//  - a NUL byte in a line (Teem's parsers stop at it: the line Teem parsed would not be the one
//    checked here);
//  - a per-axis field before "dimension" (the parsers of centers and kinds leak there; the rest
//    are refused by Teem anyway);
//  - a quoted string (labels, units, space units) that is never closed, and more space units
//    than the space has dimensions.
// Fields are identified by Teem's own table (airEnumVal: case and spelling variants included);
// the data lines are parsed as Teem parses them.
Result<NrrdDataSpec> readNrrdHeaderText(const std::string& path);

} // namespace bccray::io_detail
