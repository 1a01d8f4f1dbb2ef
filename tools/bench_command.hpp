// bench_command.hpp - `bccray bench`: run time against error on Marschner-Lobb.
#pragma once

namespace CLI {
class App; // <CLI/CLI.hpp> only where options are declared: it costs each file that includes it 5-10 s
}

namespace bccray::cli {

void addBenchCommand(CLI::App& app, int* exitCode);

} // namespace bccray::cli
