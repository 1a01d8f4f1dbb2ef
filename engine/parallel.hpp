// parallel.hpp - the CPU loops of the volume passes (resampling, prefilters, the macrocells): fn(i) for
// every i on a few threads, interleaved. Every i's result depends on i alone, so the output does not
// depend on the thread count.
#pragma once

#include <algorithm>
#include <exception>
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

// fn(i) for i in [0, count), interleaved over up to `threads` threads. Where the system refuses a
// thread, the calling thread runs that thread's share (a thread that cannot start must not end the
// host: a std::thread left unjoined would).
template <class F>
void parallelFor(int count, int threads, const F& fn)
{
    const int nt = std::max(1, std::min(threads, count));
    auto share = [&fn, nt, count](int t) {
        for (int i = t; i < count; i += nt)
            fn(i);
    };
    if (nt == 1) {
        share(0);
        return;
    }
    std::vector<std::thread> pool;
    int started = 1; // share 0 is the calling thread's
    try {
        pool.reserve(std::size_t(nt - 1));
        for (; started < nt; ++started)
            pool.emplace_back(share, started);
    } catch (const std::exception&) { // std::system_error (no thread), std::bad_alloc
    }
    for (int t = started; t < nt; ++t)
        share(t);
    share(0);
    for (auto& th : pool)
        th.join();
}

} // namespace bccray
