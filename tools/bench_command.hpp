// bench_command.hpp - `bccray bench`: run time against error on Marschner-Lobb.
#pragma once

#include <CLI/CLI.hpp>

namespace bccray::cli {

void addBenchCommand(CLI::App& app, int* exitCode);

} // namespace bccray::cli
