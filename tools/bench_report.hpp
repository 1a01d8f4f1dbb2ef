// bench_report.hpp - the outputs of `bccray bench`: results.csv, results.json, tables.md and
// time_vs_error.png (gnuplot), each written whole under a temporary name.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "result.hpp"

namespace bccray::cli {

struct BenchRow
{
    std::string grid, lattice, interp;
    int res = 0;
    std::size_t latticeSamples = 0; // samples inside [-1,1]^3
    std::size_t storedSamples = 0;  // with the padding
    double step = 0.0;              // used, in units of T = 2/N
    std::string stepLabel;          // "locked", "plane", "half-plane" or "" (a free step)
    std::string backend, device;
    double renderMs = 0.0, renderMsMin = 0.0, renderMsMax = 0.0, wallMs = 0.0;
    double fetchBoundMs = 0.0; // Vulkan only: the fetch-bound reference kernel
    double refMs = 0.0;        // CC trilinear at step 0.5, same resolution, timed alternately with this row
    std::uint64_t samples = 0;
    double rms = 0.0, maxErr = 0.0;        // reconstruction against the analytic function
    double imageRmse = 0.0, imagePsnr = 0.0; // image against the analytic ground-truth render
};

struct BenchMeta
{
    std::string device;
    int width = 0, height = 0, repeats = 0;
    std::size_t points = 0;
    std::uint64_t seed = 0;
    double truthStep = 0.0;
    bool quick = false;
    // A file volume instead of Marschner-Lobb: rows have res 0 and no reconstruction error, and
    // the image error is against CC trilinear at truthStep on the file's own CC lattice.
    std::string volume;
};

// A row's time with the machine's drift taken out: its paired ratio to CC trilinear times the
// median of that reference over the run (same backend and resolution). The plot and the Pareto
// fronts use it; the tables keep the raw medians too.
double steadyMs(const std::vector<BenchRow>& rows, const BenchRow& r);

// Indices of the rows on the Pareto front of (steadyMs, imageRmse) among `rows` with the given
// lattice and backend: no other such row is at least as fast and at least as accurate.
std::vector<std::size_t> paretoFront(const std::vector<BenchRow>& rows, const std::string& lattice,
                                     const std::string& backend);

// Reads the rows and meta of a results.json written by writeBenchReport.
Result<std::vector<BenchRow>> readBenchRows(const std::string& path, BenchMeta* meta);

Result<void> writeBenchReport(const std::string& dir, const BenchMeta& meta, const std::vector<BenchRow>& rows);

} // namespace bccray::cli
