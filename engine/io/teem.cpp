#include "teem.hpp"

#include <cctype>
#include <cstdlib>
#include <vector>

namespace bccray::io_detail {

std::mutex& teemMutex()
{
    static std::mutex m;
    return m;
}

std::string biffMessage()
{
    char* raw = biffGetDone(NRRD);
    if (!raw)
        return "unknown Teem error";
    std::string all(raw);
    std::free(raw);
    std::vector<std::string> lines;
    std::size_t pos = 0;
    while (pos <= all.size()) {
        std::size_t nl = all.find('\n', pos);
        if (nl == std::string::npos)
            nl = all.size();
        std::string line = all.substr(pos, nl - pos);
        pos = nl + 1;
        if (line.rfind("[nrrd] ", 0) == 0)
            line.erase(0, 7);
        // Drop the "function: " prefix.
        std::size_t i = 0;
        while (i < line.size() && (std::isalnum(static_cast<unsigned char>(line[i])) || line[i] == '_'))
            ++i;
        if (i > 0 && line.compare(i, 2, ": ") == 0)
            line.erase(0, i + 2);
        else if (i > 0 && i + 1 == line.size() && line[i] == ':')
            line.clear();
        while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back())))
            line.pop_back();
        if (!line.empty() && line != "trouble")
            lines.push_back(line);
    }
    if (lines.empty())
        return "unknown Teem error";
    return lines.back();
}

} // namespace bccray::io_detail
