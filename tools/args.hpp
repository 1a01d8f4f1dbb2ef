// args.hpp - parsing of the command's compound values ("x,y,z", "WxH", clip boxes and planes).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "result.hpp"

namespace bccray::cli {

Result<glm::dvec3> parseVec3(const std::string& flag, const std::string& text);
Result<glm::ivec2> parseSize(const std::string& flag, const std::string& text);
// "x0,y0,z0,x1,y1,z1": a box's minimum and maximum corners.
Result<std::pair<glm::dvec3, glm::dvec3>> parseBox(const std::string& flag, const std::string& text);
// "a,b,c,d;a,b,c,d;...": planes a x + b y + c z + d = 0 ("" : none).
Result<std::vector<glm::dvec4>> parsePlanes(const std::string& flag, const std::string& text);

} // namespace bccray::cli
