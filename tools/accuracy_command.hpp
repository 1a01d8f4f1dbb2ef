// accuracy_command.hpp - `bccray accuracy`: reconstruction error of every probe-able scheme on
// Marschner-Lobb (docs/reference.md#error-protocol), as a Markdown table.
#pragma once

namespace CLI {
class App; // <CLI/CLI.hpp> only where options are declared: it costs each file that includes it 5-10 s
}

namespace bccray::cli {

void addAccuracyCommand(CLI::App& app, int* exitCode);

} // namespace bccray::cli
