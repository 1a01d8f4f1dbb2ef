// bench_skipping.hpp - `bccray bench --skipping`: render time with and without empty-space
// skipping, the speed-up and the largest image difference, on Marschner-Lobb and on a volume file,
// both grids, and on scene files; the share of the empty samples left out and the time to rebuild
// the skipping table after a transfer-function change.
#pragma once

#include <string>
#include <vector>

namespace bccray::cli {

struct SkippingBenchOptions
{
    std::string out = "bench";
    std::string backend = "vulkan"; // vulkan, cpu or both
    std::string device;
    bool validate = false;
    int threads = 0;
    int res = 64;            // Marschner-Lobb resolution
    std::string size = "512x512";
    int repeat = 5;          // timed renders per configuration and skipping setting (median)
    std::string volume;      // a CC volume file (and its BCC resampling); none: Marschner-Lobb only
    std::string tf;          // for the volume; default: transparent below a tenth of its range
    std::string filter = "bspline3";
    std::vector<std::string> scenes; // scene files, each rendered as it is (rows after the volumes')
};

int runSkippingBench(const SkippingBenchOptions& o);

} // namespace bccray::cli
