// teem.hpp - Teem, for the NRRD reader and writer (internal to bccray_io): one user at a time, quiet
// while used, its errors as one line, and its objects owned.
#pragma once

#include <memory>
#include <mutex>
#include <string>

#include <teem/nrrd.h>

namespace bccray::io_detail {

// biff keeps errors in process-wide state and Teem has global settings: one Teem user at a time.
std::mutex& teemMutex();

// Teem's quieter while we use it (nrrdStateVerboseIO 1 prints notes on stderr); restored after.
struct TeemQuiet
{
    int saved = nrrdStateVerboseIO;
    TeemQuiet() { nrrdStateVerboseIO = 0; }
    ~TeemQuiet() { nrrdStateVerboseIO = saved; }
};

// biff's report is a multi-line stack of "[nrrd] function: message", outermost first; the root
// cause is the innermost informative line.
std::string biffMessage();

struct NrrdNuker
{
    void operator()(Nrrd* n) const { nrrdNuke(n); }
};
using NrrdPtr = std::unique_ptr<Nrrd, NrrdNuker>;

struct NrrdNixer // for a Nrrd that wraps memory it does not own
{
    void operator()(Nrrd* n) const { nrrdNix(n); }
};
using NrrdWrapPtr = std::unique_ptr<Nrrd, NrrdNixer>;

struct NioNixer
{
    void operator()(NrrdIoState* nio) const { nrrdIoStateNix(nio); }
};
using NioPtr = std::unique_ptr<NrrdIoState, NioNixer>;

} // namespace bccray::io_detail
