// bccray render --distributed (tools/distributed_render.cpp; docs/distributed.md).
#pragma once

#include <string>

namespace CLI {
class App; // <CLI/CLI.hpp> only where options are declared: it costs each file that includes it 5-10 s
}

#include "scene.hpp"

namespace bccray::cli {

struct DistributedOptions
{
    bool on = false;
    std::string composite = "direct-send"; // or "gather"
    int blocks = 0;                        // blocks of the volume (0: one per rank)
};

// Runs under mpirun (or alone, as one rank); the exit status of this rank.
int runDistributedRender(const RenderOptions& cli, const CLI::App& cmd, const DistributedOptions& dist);

} // namespace bccray::cli
