// probe_command.hpp - `bccray probe`: a scheme's values at given world positions.
#pragma once

namespace CLI {
class App; // <CLI/CLI.hpp> only where options are declared: it costs each file that includes it 5-10 s
}

namespace bccray::cli {

void addProbeCommand(CLI::App& app, int* exitCode);

} // namespace bccray::cli
