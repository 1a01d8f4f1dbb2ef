// resample_command.hpp - `bccray resample`: CC volumes to BCC NRRD files.
#pragma once

#include <CLI/CLI.hpp>

namespace bccray::cli {

void addResampleCommand(CLI::App& app, int* exitCode);

} // namespace bccray::cli
