// probe_command.hpp - `bccray probe`: a scheme's values at given world positions.
#pragma once

#include <CLI/CLI.hpp>

namespace bccray::cli {

void addProbeCommand(CLI::App& app, int* exitCode);

} // namespace bccray::cli
