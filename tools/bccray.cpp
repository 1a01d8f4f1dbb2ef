// bccray - headless raycaster for BCC and CC volumes.
#include <cstdio>
#include <exception>
#include <new>

#include <CLI/CLI.hpp>

#include "accuracy_command.hpp"
#include "bench_command.hpp"
#include "common_options.hpp"
#include "probe_command.hpp"
#include "render_command.hpp"
#include "resample_command.hpp"
#include "view/view_command.hpp"

int main(int argc, char** argv)
{
    using namespace bccray::cli;
    CLI::App app{"bccray: Vulkan compute raycaster for body-centred cubic (BCC) and Cartesian cubic (CC) volumes"};
    app.require_subcommand(1);
    // BCCRAY_VERSION is project(VERSION) in CMakeLists.txt, the one place the version is written.
    app.set_version_flag("--version", "bccray " BCCRAY_VERSION, "Print the version and exit");
    int exitCode = kExitOk;
    addRenderCommand(app, &exitCode);
    addProbeCommand(app, &exitCode);
    addAccuracyCommand(app, &exitCode);
    addBenchCommand(app, &exitCode);
    addResampleCommand(app, &exitCode);
    addViewCommand(app, &exitCode);
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp&) {
        std::printf("%s", app.help(app.get_subcommands().empty() ? "" : app.get_subcommands().front()->get_name()).c_str());
        return kExitOk;
    } catch (const CLI::CallForAllHelp&) {
        std::printf("%s", app.help("", CLI::AppFormatMode::All).c_str());
        return kExitOk;
    } catch (const CLI::CallForVersion& e) {
        std::printf("%s\n", e.what());
        return kExitOk;
    } catch (const CLI::ParseError& e) {
        std::fprintf(stderr, "bccray: error: %s (see bccray --help)\n", e.what());
        return kExitUsage;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "bccray: error: out of memory\n");
        return kExitFailure;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bccray: error: %s\n", e.what());
        return kExitFailure;
    }
    return exitCode;
}
