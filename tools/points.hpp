// points.hpp - the point lists that `bccray probe` reads: one "x y z" per line.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "result.hpp"

namespace bccray::cli {

// Reads lines "x y z" (whitespace separated, each finite in single precision) to the end of `f`;
// blank lines are allowed at the end only. A malformed line is an error naming `where` and the
// line number.
Result<std::vector<glm::vec3>> readPoints(std::FILE* f, const std::string& where);

} // namespace bccray::cli
