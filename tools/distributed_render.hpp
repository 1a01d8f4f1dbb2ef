// bccray render --distributed (tools/distributed_render.cpp; docs/distributed.md).
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "scene.hpp"

namespace bccray::cli {

struct DistributedOptions
{
    bool on = false;
    std::string composite = "direct-send"; // or "gather"
};

// Runs under mpirun (or alone, as one rank); the exit status of this rank.
int runDistributedRender(const RenderOptions& cli, const CLI::App& cmd, const DistributedOptions& dist);

} // namespace bccray::cli
