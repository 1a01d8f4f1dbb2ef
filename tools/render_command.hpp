// render_command.hpp - `bccray render`: one image of a volume to PNG.
#pragma once

namespace CLI {
class App; // <CLI/CLI.hpp> only where options are declared: it costs each file that includes it 5-10 s
}

namespace bccray::cli {

// Adds the subcommand; its callback sets *exitCode.
void addRenderCommand(CLI::App& app, int* exitCode);

} // namespace bccray::cli
