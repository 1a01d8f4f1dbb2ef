// view_command.hpp - `bccray view`: the interactive viewer (docs/viewer.md).
#pragma once

#include <CLI/CLI.hpp>

namespace bccray::cli {

void addViewCommand(CLI::App& app, int* exitCode);

} // namespace bccray::cli
