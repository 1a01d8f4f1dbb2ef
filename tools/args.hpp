// args.hpp - parsing of the command's compound values ("x,y,z", "WxH").
#pragma once

#include <string>

#include <glm/glm.hpp>

#include "result.hpp"

namespace bccray::cli {

Result<glm::dvec3> parseVec3(const std::string& flag, const std::string& text);
Result<glm::ivec2> parseSize(const std::string& flag, const std::string& text);

} // namespace bccray::cli
