// render_command.hpp - `bccray render`: one image of a volume to PNG.
#pragma once

#include <CLI/CLI.hpp>

namespace bccray::cli {

// Exit codes of the command.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;     // the render could not be done (no device, Vulkan error)
inline constexpr int kExitUsage = 2;       // bad flags, values or input files
inline constexpr int kExitValidation = 3;  // --validate and the validation layer reported something

// Adds the subcommand; its callback sets *exitCode.
void addRenderCommand(CLI::App& app, int* exitCode);

} // namespace bccray::cli
