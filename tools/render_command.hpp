// render_command.hpp - `bccray render`: one image of a volume to PNG.
#pragma once

#include <CLI/CLI.hpp>

namespace bccray::cli {

// Adds the subcommand; its callback sets *exitCode.
void addRenderCommand(CLI::App& app, int* exitCode);

} // namespace bccray::cli
