// stress_support.hpp - what the stress suite's files share (test_stress_probe.cpp,
// test_stress_rays.cpp): the run size, a portable random generator, random volumes.
//
// Size: the default run is quick (part of every ctest run, label `stress`); BCCRAY_STRESS_LONG=1 in
// the environment, or `--long` on the command line, runs every combination and more than 10^6
// cases. A "case" is one probe point evaluated on both backends and checked, or one rendered ray
// (pixel) compared; each test case prints its counts.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>

#include "render_setup.hpp"
#include "volume.hpp"

namespace bccray::stress {

// ---------------------------------------------------------------------------------------------
// Run size.

inline bool longMode()
{
    static const bool on = [] {
        if (const char* e = std::getenv("BCCRAY_STRESS_LONG"); e && std::string(e) == "1")
            return true;
        // doctest ignores options it does not know, so `--long` reaches here through the command line.
        std::ifstream f("/proc/self/cmdline", std::ios::binary);
        const std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
        for (std::size_t pos = 0; pos < s.size();) {
            const std::size_t end = std::min(s.find('\0', pos), s.size());
            if (s.compare(pos, end - pos, "--long") == 0)
                return true;
            pos = end + 1;
        }
        return false;
    }();
    return on;
}

// Default or long size.
inline int sized(int quick, int full)
{
    return longMode() ? full : quick;
}

struct Rng
{
    std::uint64_t s;
    std::uint64_t next()
    {
        std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    double uniform() { return double(next() >> 11) * 0x1p-53; }
    int below(int n) { return int(next() % std::uint64_t(n)); }
    int sign() { return (next() & 1) ? 1 : -1; }
};

inline bool finite4(const glm::vec4& v)
{
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.w);
}

inline std::string str(glm::dvec3 v)
{
    char b[160];
    std::snprintf(b, sizeof b, "(%.9g, %.9g, %.9g)", v.x, v.y, v.z);
    return b;
}

inline std::string schemeTag(Scheme s)
{
    return std::string(gridName(schemeGrid(s))) + "-" + std::string(interpName(s));
}

inline bool interpolatingOnly(Scheme s)
{
    return s == Scheme::CCNearest || s == Scheme::BCCNearest;
}

// ---------------------------------------------------------------------------------------------
// Volumes.

// Random samples in [lo, hi] on a lattice with isotropic spacing; the rendered box is the lattice's.
inline Volume makeVolume(Grid g, glm::ivec3 dims, glm::dvec3 origin, double spacing, std::uint64_t seed, double lo = 0.0,
                  double hi = 1.0)
{
    Volume v;
    v.lattice.grid = g;
    v.lattice.dims = dims;
    v.lattice.origin = origin;
    v.lattice.spacing = glm::dvec3(spacing);
    v.allocate(VoxelType::Float32);
    Rng r{seed};
    for (float& x : v.floats())
        x = float(lo + (hi - lo) * r.uniform());
    v.boxMin = v.lattice.boundsMin();
    v.boxMax = v.lattice.boundsMax();
    v.updateRange();
    return v;
}

// The largest stored coordinate per axis in lattice units (CC voxels, BCC half cube sides).
inline glm::dvec3 latticeExtent(const Lattice& l)
{
    if (l.grid == Grid::CC)
        return glm::dvec3(l.dims - 1);
    const int odd = l.dims.z > 1 ? 1 : 0;
    return glm::dvec3(2 * (l.dims.x - 1) + odd, 2 * (l.dims.y - 1) + odd, l.dims.z - 1);
}

// The sample a scheme reads at lattice point h, the border extension included (lattice.h: every

} // namespace bccray::stress
