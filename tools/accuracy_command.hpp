// accuracy_command.hpp - `bccray accuracy`: reconstruction error of every probe-able scheme on
// Marschner-Lobb (docs/reference.md#error-protocol), as a Markdown table.
#pragma once

#include <CLI/CLI.hpp>

namespace bccray::cli {

void addAccuracyCommand(CLI::App& app, int* exitCode);

} // namespace bccray::cli
