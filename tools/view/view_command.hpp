// view_command.hpp - `bccray view`: the interactive viewer (docs/viewer.md).
#pragma once

namespace CLI {
class App; // <CLI/CLI.hpp> only where options are declared: it costs each file that includes it 5-10 s
}

namespace bccray::cli {

void addViewCommand(CLI::App& app, int* exitCode);

} // namespace bccray::cli
