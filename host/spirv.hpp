// spirv.hpp - the compute shaders, compiled at build time and embedded (build/generated/).
#pragma once

#include <cstdint>
#include <span>

namespace bccray {

// SPIR-V of shaders/raycast.comp compiled with -DBCC_SCHEME=scheme; empty for an unknown scheme.
std::span<const std::uint32_t> raycastSpirv(int scheme);
// The same for shaders/probe.comp.
std::span<const std::uint32_t> probeSpirv(int scheme);

} // namespace bccray
