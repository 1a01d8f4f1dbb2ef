// scratch.hpp - per-test scratch directories in the build tree, for every test executable (the
// engine-only ones included, which do not link the Vulkan support).
#pragma once

#include <string>

namespace bccray::test {

// A fresh scratch directory for one test (unique, so parallel ctest runs never collide).
std::string scratchDir(const std::string& name);

} // namespace bccray::test
