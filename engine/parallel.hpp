// parallel.hpp - the CPU loops of the volume passes (resampling, prefilters): fn(i) for every i on
// a few threads, interleaved. Every i's result depends on i alone, so the output does not depend on
// the thread count.
#pragma once

#include <algorithm>
#include <thread>
#include <vector>

namespace bccray {

// Threads for `requested` (0: every core, at most 8).
inline int threadCount(int requested)
{
    if (requested > 0)
        return requested;
    return int(std::clamp(std::thread::hardware_concurrency(), 1u, 8u));
}

// fn(i) for i in [0, count), interleaved over up to `threads` threads.
template <class F>
void parallelFor(int count, int threads, const F& fn)
{
    const int nt = std::max(1, std::min(threads, count));
    if (nt == 1) {
        for (int i = 0; i < count; ++i)
            fn(i);
        return;
    }
    std::vector<std::thread> pool;
    for (int t = 0; t < nt; ++t)
        pool.emplace_back([&fn, t, nt, count] {
            for (int i = t; i < count; i += nt)
                fn(i);
        });
    for (auto& th : pool)
        th.join();
}

} // namespace bccray
