#include "frame_access.hpp"
#include "macrocells.hpp"
#include "parallel.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <variant>

#include "render_setup.hpp"

namespace bccray {

namespace {

// floor(a / b) for b > 0.
int floorDiv(int a, int b)
{
    return a >= 0 ? a / b : -((-a + b - 1) / b);
}

// Largest lattice coordinate of a stored sample along each axis.
glm::ivec3 latticeExtent(const Lattice& l)
{
    const glm::ivec3 n = l.dims;
    if (l.grid == Grid::CC)
        return n - 1;
    // BCC: x = 2i + (k & 1), y = 2j + (k & 1), z = k (shaders/shared/lattice.h).
    const int odd = n.z > 1 ? 1 : 0;
    return {2 * (n.x - 1) + odd, 2 * (n.y - 1) + odd, n.z - 1};
}

// For every lattice coordinate 0..extent along one axis, the first and last cell whose range the
// sample there belongs to: cell c reaches from c*size - below to (c+1)*size + above, the outer
// cells to infinity. The last cell also holds every sample from extent - 1 - above on: a scheme
// that mirrors the lattice at its border (CC bspline's coefficients, recon_cc.h: fetchCCMirror)
// reads from a point up to a unit past the last sample (the volume's box ends there, and rounding
// stays well within a unit) as far back below it as its footprint reaches beyond it. (The first
// cell reaches to size + above, past the mirror of anything a point down to -1 reads.)
std::vector<glm::ivec2> cellSpans(int extent, int cells, int size, int below, int above)
{
    std::vector<glm::ivec2> spans(std::size_t(extent) + 1);
    for (int q = 0; q <= extent; ++q) {
        const int c0 = std::clamp(-floorDiv(above - q, size) - 1, 0, cells - 1); // ceil((q - above)/size) - 1
        int c1 = std::clamp(floorDiv(q + below, size), 0, cells - 1);
        if (q >= extent - 1 - above)
            c1 = cells - 1;
        spans[std::size_t(q)] = {c0, c1};
    }
    return spans;
}

template <class T>
void accumulate(const std::vector<T>& data, const Lattice& l, MacrocellGrid& g)
{
    const glm::ivec3 ext = latticeExtent(l);
    const glm::ivec3 mb = g.margins.below, ma = g.margins.above;
    const auto sx = cellSpans(ext.x, g.cells.x, g.cellSize, mb.x, ma.x);
    const auto sy = cellSpans(ext.y, g.cells.y, g.cellSize, mb.y, ma.y);
    const auto sz = cellSpans(ext.z, g.cells.z, g.cellSize, mb.z, ma.z);
    // BCC: a point beyond the first or last plane is read from that plane, whose parity may differ:
    // the sample lies a unit off in x and y (shared/lattice.h), so those planes' samples reach a
    // unit further along x and y.
    const auto sxEdge = cellSpans(ext.x, g.cells.x, g.cellSize, mb.x + 1, ma.x + 1);
    const auto syEdge = cellSpans(ext.y, g.cells.y, g.cellSize, mb.y + 1, ma.y + 1);
    const bool bcc = l.grid == Grid::BCC;
    const glm::ivec3 n = l.dims;
    std::size_t index = 0;
    for (int k = 0; k < n.z; ++k) {
        const int odd = bcc ? (k & 1) : 0;
        const glm::ivec2 cz = sz[std::size_t(k)];
        const bool edge = bcc && (k == 0 || k == n.z - 1);
        const auto& spansX = edge ? sxEdge : sx;
        const auto& spansY = edge ? syEdge : sy;
        for (int j = 0; j < n.y; ++j) {
            const glm::ivec2 cy = spansY[std::size_t(bcc ? 2 * j + odd : j)];
            for (int i = 0; i < n.x; ++i, ++index) {
                const glm::ivec2 cx = spansX[std::size_t(bcc ? 2 * i + odd : i)];
                const float v = float(data[index]);
                for (int c = cz.x; c <= cz.y; ++c)
                    for (int b = cy.x; b <= cy.y; ++b) {
                        const std::size_t row = (std::size_t(c) * std::size_t(g.cells.y) + std::size_t(b)) *
                                                std::size_t(g.cells.x);
                        for (int a = cx.x; a <= cx.y; ++a) {
                            float& lo = g.lo[row + std::size_t(a)];
                            float& hi = g.hi[row + std::size_t(a)];
                            if (!std::isfinite(v)) {
                                // A NaN or infinite sample: interpolation next to it gives NaN,
                                // which classifies as the table's first entry, so the cell can hold
                                // anything.
                                lo = -std::numeric_limits<float>::infinity();
                                hi = std::numeric_limits<float>::infinity();
                            } else {
                                lo = std::min(lo, v);
                                hi = std::max(hi, v);
                            }
                        }
                    }
            }
        }
    }
}

} // namespace

int macrocellSize(Grid g)
{
    // 3 lattice units on both grids: CC voxels, and BCC half cube sides (about 2.1 CC voxels: a
    // half cube side is 1/sqrt(2) of the equivalent CC spacing), finer because BCC's schemes read
    // further (sheared: 3 units off its stack axis). docs/design.md#empty-space-skipping has the
    // measurements that chose them.
    static_cast<void>(g);
    return 3;
}

namespace {

// The reach of the scheme's footprint from a point q of the block, c*size <= q < (c+1)*size, and
// no more: a leap leaves out only samples whose own coordinates lie in the blocks leapt
// (shared/skipping.h: leapHolds), so rounding needs no margin. Off the stack axis for the schemes
// with one (x: below, y: above).
glm::ivec2 footprintMargins(Scheme s)
{
    switch (s) {
    case Scheme::CCNearest:                     // round(q): c*size .. (c+1)*size
    case Scheme::CCTrilinear:                   // floor(q) .. floor(q) + 1
    case Scheme::CCBilinear:
    case Scheme::CCBilinearMid: return {0, 0};
    case Scheme::CCCatmullRom:
    case Scheme::CCBSpline: return {1, 1};       // floor(q) - 1 .. floor(q) + 2
    case Scheme::BCCNearest:                     // within 1 of q
    case Scheme::BCCBilinear:                    // in-plane spacing 2: within 2 of q (strictly below)
    case Scheme::BCCBilinearMid:
    case Scheme::BCCTrilinear:                   // floor(q) - 1 .. floor(q) + 2 (the fitted cube's
                                                 // corners averaged from their neighbours)
    case Scheme::BCCBarycentric:                 // within 2 of q (strictly below)
    case Scheme::BCCRadialBSpline: return {1, 1}; // floor(q) - 1 .. floor(q) + 2
    case Scheme::BCCSheared: return {2, 2};      // off the stack axis within 3 of q (strictly below)
    case Scheme::BCCBoxSpline:
    case Scheme::BCCBoxSplineQI: return {3, 3};  // |p_i - q_i| + |p_j - q_j| < 4
    }
    return {4, 4};
}

// Whether the scheme interpolates between the planes of a stack along the frame's shear axis:
// along that axis it reads the planes floor(q_A) and floor(q_A) + 1 only (recon_bcc.h:
// reconBCCPlanes, reconBCCSheared), the margins of CC trilinear.
bool stacked(Scheme s)
{
    return s == Scheme::BCCSheared || s == Scheme::BCCBilinear || s == Scheme::BCCBilinearMid;
}

} // namespace

MacrocellMargins macrocellMargins(Scheme s, int stackAxis)
{
    const glm::ivec2 m = footprintMargins(s);
    MacrocellMargins r{glm::ivec3(m.x), glm::ivec3(m.y)};
    if (stacked(s) && stackAxis >= 0 && stackAxis < 3) {
        r.below[stackAxis] = 0;
        r.above[stackAxis] = 0;
    }
    return r;
}

MacrocellMargins macrocellMargins(Grid g)
{
    MacrocellMargins m;
    for (Scheme s : allSchemes())
        if (schemeGrid(s) == g) {
            const MacrocellMargins own = macrocellMargins(s);
            m.below = glm::max(m.below, own.below);
            m.above = glm::max(m.above, own.above);
        }
    return m;
}

glm::ivec3 macrocellCount(const Lattice& l)
{
    const glm::ivec3 ext = latticeExtent(l);
    const int size = macrocellSize(l.grid);
    return glm::max(ext / size + 1, glm::ivec3(1));
}

namespace {

MacrocellGrid build(const Volume& vol, const MacrocellMargins& m)
{
    MacrocellGrid g;
    g.cells = macrocellCount(vol.lattice);
    g.cellSize = macrocellSize(vol.lattice.grid);
    g.margins = m;
    const std::size_t n = std::size_t(g.cells.x) * std::size_t(g.cells.y) * std::size_t(g.cells.z);
    g.lo.assign(n, std::numeric_limits<float>::infinity());
    g.hi.assign(n, -std::numeric_limits<float>::infinity());
    std::visit([&](const auto& data) { accumulate(data, vol.lattice, g); }, vol.samples);
    for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(g.lo[i]) || !std::isfinite(g.hi[i]))
            continue;
        // Interpolation rounds: a reconstructed value may lie a few ulps outside its samples' range.
        const float w = 1e-5f * std::max(std::abs(g.lo[i]), std::abs(g.hi[i])) + 1e-30f;
        g.lo[i] -= w;
        g.hi[i] += w;
    }
    return g;
}

} // namespace

MacrocellGrid buildMacrocells(const Volume& vol)
{
    return build(vol, macrocellMargins(vol.lattice.grid));
}

MacrocellGrid buildMacrocells(const Volume& vol, Scheme scheme, int stackAxis)
{
    return build(vol, macrocellMargins(scheme, stackAxis));
}

glm::vec2 macrocellRange(const MacrocellGrid& grid, std::size_t cell, Scheme scheme)
{
    const float lo = grid.lo[cell], hi = grid.hi[cell];
    const double L = schemeWeightBound(scheme);
    if (L <= 1.0 || !std::isfinite(lo) || !std::isfinite(hi))
        return {lo, hi};
    // v = sum w_i v_i with sum w_i = 1: v - c = sum w_i (v_i - c), |v - c| <= (sum |w_i|) h.
    const double c = 0.5 * (double(lo) + double(hi)), h = 0.5 * (double(hi) - double(lo));
    const double slack = 1e-5 * std::max(std::abs(double(lo)), std::abs(double(hi))) + 1e-30;
    const double wlo = c - L * h - slack, whi = c + L * h + slack;
    // Rounded outwards to float.
    float flo = float(wlo), fhi = float(whi);
    if (double(flo) > wlo)
        flo = std::nextafter(flo, -std::numeric_limits<float>::infinity());
    if (double(fhi) < whi)
        fhi = std::nextafter(fhi, std::numeric_limits<float>::infinity());
    return {flo, fhi};
}

std::vector<float> macrocellOccupancy(const MacrocellGrid& grid, const Frame& frame, Scheme scheme)
{
    const sh::RenderParams& P = detail::paramsOf(frame);
    std::vector<float> info(grid.count());
    if (P.features.x == BCC_MODE_MIP) {
        for (std::size_t i = 0; i < info.size(); ++i)
            info[i] = macrocellRange(grid, i, scheme).y;
        return info;
    }
    if (P.features.x == BCC_MODE_ISO) {
        const float iso = P.surface.x;
        for (std::size_t i = 0; i < info.size(); ++i) {
            const glm::vec2 r = macrocellRange(grid, i, scheme);
            info[i] = r.x <= iso && iso <= r.y ? 1.0f : 0.0f;
        }
        return info;
    }
    // dvr: classify() reads entries floor(x) and floor(x) + 1 of a level, x = (v - start)*perUnit
    // clamped to the table; one entry more on either side covers the rounding of x. `positive`
    // counts the entries of non-zero opacity at any level up to each entry.
    const int perLevel = int(P.tfDomain.z);
    if (perLevel < 2) { // prepareFrame tabulates 4096; anything less has nothing to interpolate
        std::fill(info.begin(), info.end(), 1.0f);
        return info;
    }
    const int levels = int(frame.tf.entries.size()) / perLevel;
    std::vector<int> positive(std::size_t(perLevel) + 1, 0);
    for (int e = 0; e < perLevel; ++e) {
        bool any = false;
        for (int l = 0; l < levels; ++l)
            any = any || !(frame.tf.entries[std::size_t(l * perLevel + e)].w <= 0.0f);
        positive[std::size_t(e) + 1] = positive[std::size_t(e)] + (any ? 1 : 0);
    }
    const double last = double(perLevel - 1);
    const double start = double(P.tfDomain.x), perUnit = double(P.tfDomain.y);
    auto entry = [&](float v) {
        // floor(x) clamped to the table, +-inf to its ends: clamped first, so that truncation is
        // the floor (and no libm call).
        const double x = (double(v) - start) * perUnit;
        return int(!(x > 0.0) ? 0.0 : x < last ? x : last);
    };
    // Pre-classified, a scheme interpolates the classified samples: zero opacity at every sample
    // it reads gives zero whatever the signs of its weights, so the samples' own range decides.
    // Otherwise the scheme's range is the samples' own unless its weights can be negative.
    const bool own = P.features.z != 0 || schemeWeightBound(scheme) <= 1.0;
    // Plane by plane on the cores (each cell's entry depends on the cell alone).
    const std::size_t plane = std::size_t(grid.cells.x) * std::size_t(grid.cells.y);
    parallelFor(grid.cells.z, threadCount(0), [&](int z) {
        const std::size_t end = std::min(info.size(), (std::size_t(z) + 1) * plane);
        for (std::size_t i = std::size_t(z) * plane; i < end; ++i) {
            const glm::vec2 r = own ? glm::vec2(grid.lo[i], grid.hi[i]) : macrocellRange(grid, i, scheme);
            const int e0 = std::max(entry(r.x) - 1, 0);
            const int e1 = std::min(entry(r.y) + 2, perLevel - 1);
            info[i] = positive[std::size_t(e1) + 1] - positive[std::size_t(e0)] > 0 ? 1.0f : 0.0f;
        }
    });
    return info;
}

} // namespace bccray

namespace bccray {

namespace {

// r[x] = min(r[x], n[x] + 1) along a row: n is a row of the padded grid at least a row away, so the
// two do not overlap.
void relaxRow(std::uint8_t* __restrict r, const std::uint8_t* __restrict n, int count)
{
    for (int x = 0; x < count; ++x)
        r[x] = std::min(r[x], std::uint8_t(n[x] + 1));
}

} // namespace

std::vector<float> macrocellDistances(const std::vector<float>& occupancy, glm::ivec3 cells)
{
    const std::size_t n = std::size_t(cells.x) * std::size_t(cells.y) * std::size_t(cells.z);
    if (occupancy.size() != n || n == 0)
        return {};
    // Two chamfer passes with unit steps to all 26 neighbours give the exact Chebyshev distance
    // (it is the length of the shortest 26-connected path): forward over the 13 neighbours that
    // come earlier in raster order, backward over the other 13. The grid is padded by one cell of
    // "far" on every side, so that no neighbour needs a bounds check. Both maps in one sweep: to
    // the nearest occupied cell (for the skippable ones) and to the nearest skippable cell. The
    // distances are bytes, capped at kMacrocellDistanceCap, so that a row's minima run 32 to a
    // vector instead of 8 (a capped distance vouches for fewer cells than it could: still true).
    using D = std::uint8_t;
    const int px = cells.x + 2, py = cells.y + 2, pz = cells.z + 2;
    const std::size_t padded = std::size_t(px) * std::size_t(py) * std::size_t(pz);
    const D far = D(std::min(std::max({cells.x, cells.y, cells.z}), kMacrocellDistanceCap));
    std::vector<D> toOccupied(padded, far), toEmpty(padded, far);
    auto at = [&](int x, int y, int z) { return (std::size_t(z) * std::size_t(py) + std::size_t(y)) * std::size_t(px) + std::size_t(x); };
    for (int z = 0; z < cells.z; ++z)
        for (int y = 0; y < cells.y; ++y) {
            const float* o =
                occupancy.data() + (std::size_t(z) * std::size_t(cells.y) + std::size_t(y)) * std::size_t(cells.x);
            D* ra = toOccupied.data() + at(1, y + 1, z + 1);
            D* rb = toEmpty.data() + at(1, y + 1, z + 1);
            for (int x = 0; x < cells.x; ++x) {
                const bool occupied = o[x] > 0.5f;
                ra[x] = occupied ? D(0) : far;
                rb[x] = occupied ? far : D(0);
            }
        }
    // Offsets of the 12 neighbours before a cell in raster order outside its own row (the row
    // before in its plane, the plane before); the 13th, the cell before in the row, is the scan
    // along the row that follows. Row by row, so that the 12 vectorise along the row: the same
    // minima as cell by cell, in another order. Every value stays at or below far, so + 1 does not
    // wrap.
    std::ptrdiff_t before[12];
    int m = 0;
    for (int dz = -1; dz <= 0; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                const std::ptrdiff_t o = (std::ptrdiff_t(dz) * py + dy) * px + dx;
                if (o < 0 && (dz != 0 || dy != 0))
                    before[m++] = o;
            }
    // One map's two passes; the two maps are independent, one per thread.
    auto chamfer = [&](D* a) {
        auto sweepRow = [&](std::size_t row, int sign) {
            // (These read finished rows only, so their order along x does not matter.)
            D* r = a + row + 1;
            for (std::ptrdiff_t o : before)
                relaxRow(r, r + sign * o, cells.x);
            // The 13th: the scan along the row, its last value in a register. (Every value is at
            // most far, so min(a[i], prev + 1) is too.)
            D* first = a + row + (sign > 0 ? 1 : std::size_t(cells.x));
            D prev = first[-sign];
            for (int x = 0; x < cells.x; ++x) {
                D& v = first[std::ptrdiff_t(sign) * x];
                v = std::min(v, D(prev + 1));
                prev = v;
            }
        };
        for (int z = 1; z <= cells.z; ++z)
            for (int y = 1; y <= cells.y; ++y)
                sweepRow(at(0, y, z), 1);
        for (int z = cells.z; z >= 1; --z)
            for (int y = cells.y; y >= 1; --y)
                sweepRow(at(0, y, z), -1);
    };
    parallelFor(2, threadCount(0), [&](int i) { chamfer(i == 0 ? toOccupied.data() : toEmpty.data()); });
    std::vector<float> table(n);
    std::size_t c = 0;
    for (int z = 1; z <= cells.z; ++z)
        for (int y = 1; y <= cells.y; ++y) {
            const D* ra = toOccupied.data() + at(1, y, z);
            const D* rb = toEmpty.data() + at(1, y, z);
            for (int x = 0; x < cells.x; ++x, ++c)
                table[c] = ra[x] == 0 ? float(rb[x]) : -float(ra[x]);
        }
    return table;
}

MacrocellBounds macrocellBounds(const std::vector<float>& occupancy, const MacrocellGrid& grid)
{
    MacrocellBounds b;
    glm::ivec3 lo(std::numeric_limits<int>::max()), hi(std::numeric_limits<int>::min());
    if (occupancy.size() != std::size_t(std::max(grid.cells.x, 0)) * std::size_t(std::max(grid.cells.y, 0)) *
                                std::size_t(std::max(grid.cells.z, 0)))
        return b; // not one entry per cell: nothing known to be occupied
    // Row by row: the first and the last occupied cell of each row, found from either end.
    const float* row = occupancy.data();
    for (int z = 0; z < grid.cells.z; ++z)
        for (int y = 0; y < grid.cells.y; ++y, row += grid.cells.x) {
            int first = 0;
            while (first < grid.cells.x && !(row[first] > 0.5f))
                ++first;
            if (first == grid.cells.x)
                continue;
            int last = grid.cells.x - 1;
            while (!(row[last] > 0.5f))
                --last;
            lo = glm::min(lo, glm::ivec3(first, y, z));
            hi = glm::max(hi, glm::ivec3(last, y, z));
        }
    if (lo.x > hi.x)
        return b; // nothing occupied
    b.empty = false;
    const float inf = std::numeric_limits<float>::infinity();
    for (int a = 0; a < 3; ++a) {
        b.lo[a] = lo[a] == 0 ? -inf : float(lo[a] * grid.cellSize);
        b.hi[a] = hi[a] == grid.cells[a] - 1 ? inf : float((hi[a] + 1) * grid.cellSize);
    }
    return b;
}

} // namespace bccray
