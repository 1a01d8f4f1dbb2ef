// resample_command.hpp - `bccray resample`: CC volumes to BCC NRRD files.
#pragma once

namespace CLI {
class App; // <CLI/CLI.hpp> only where options are declared: it costs each file that includes it 5-10 s
}

namespace bccray::cli {

void addResampleCommand(CLI::App& app, int* exitCode);

} // namespace bccray::cli
