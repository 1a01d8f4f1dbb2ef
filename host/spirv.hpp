// spirv.hpp - the compute shaders, compiled at build time and embedded (build/generated/).
#pragma once

#include <cstdint>
#include <span>

namespace bccray {

// SPIR-V of shaders/raycast.comp compiled with -DBCC_SCHEME=scheme and the feature set's
// BCC_MODE, BCC_SHADING, BCC_PRECLASS (CMakeLists.txt: BCCRAY_FEATURE_SETS); empty for an unknown
// scheme or feature set.
std::span<const std::uint32_t> raycastSpirv(int scheme, int featureSet);
// The same compiled with -DBCC_FETCH_FILTERED (hardware filtering, shaders/filtered.glsl): the
// schemes of BCC_SCHEME_FILTERED, feature sets without pre-classification; empty for the others.
std::span<const std::uint32_t> filteredRaycastSpirv(int scheme, int featureSet);
// The same for shaders/probe.comp.
std::span<const std::uint32_t> probeSpirv(int scheme);
std::span<const std::uint32_t> filteredProbeSpirv(int scheme);
// shaders/target.comp compiled with -DBCC_TARGET_FORMAT=format (BCC_TARGET_FORMAT_*, shared/interface.h).
std::span<const std::uint32_t> targetSpirv(int format);

} // namespace bccray
