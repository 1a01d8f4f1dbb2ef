#include "scratch.hpp"

#include <cstdlib>
#include <vector>

#include <doctest/doctest.h>

namespace bccray::test {

std::string scratchDir(const std::string& name)
{
    std::string tmpl = std::string(BCCRAY_TEST_OUTPUT_DIR) + "/" + name + "-XXXXXX";
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    REQUIRE(mkdtemp(buf.data()) != nullptr);
    return std::string(buf.data());
}

} // namespace bccray::test
