#include "frame_access.hpp"
#include "macrocells.hpp"

#include <algorithm>
#include <cmath>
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
    const auto sx = cellSpans(ext.x, g.cells.x, g.cellSize, g.marginBelow, g.marginAbove);
    const auto sy = cellSpans(ext.y, g.cells.y, g.cellSize, g.marginBelow, g.marginAbove);
    const auto sz = cellSpans(ext.z, g.cells.z, g.cellSize, g.marginBelow, g.marginAbove);
    // BCC: a point beyond the first or last plane is read from that plane, whose parity may differ:
    // the sample lies a unit off in x and y (shared/lattice.h), so those planes' samples reach a
    // unit further along x and y.
    const auto sxEdge = cellSpans(ext.x, g.cells.x, g.cellSize, g.marginBelow + 1, g.marginAbove + 1);
    const auto syEdge = cellSpans(ext.y, g.cells.y, g.cellSize, g.marginBelow + 1, g.marginAbove + 1);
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
    // 3 CC voxels; BCC 6 half cube sides, about 4.2 CC voxels (a half cube side is 1/sqrt(2) of
    // the equivalent CC spacing). docs/design.md#empty-space-skipping has the measurements that
    // chose them.
    return g == Grid::CC ? 3 : 6;
}

glm::ivec2 macrocellMargins(Scheme s)
{
    // The reach of the scheme's footprint from a point q of the block, c*size <= q < (c+1)*size,
    // and no more: a leap leaves out only samples whose own coordinates lie in the blocks leapt
    // (shared/skipping.h: leapHolds), so rounding needs no margin.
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

glm::ivec2 macrocellMargins(Grid g)
{
    glm::ivec2 m(0);
    for (Scheme s : allSchemes())
        if (schemeGrid(s) == g)
            m = glm::max(m, macrocellMargins(s));
    return m;
}

glm::ivec3 macrocellCount(const Lattice& l)
{
    const glm::ivec3 ext = latticeExtent(l);
    const int size = macrocellSize(l.grid);
    return glm::max(ext / size + 1, glm::ivec3(1));
}

namespace {

MacrocellGrid build(const Volume& vol, glm::ivec2 m)
{
    MacrocellGrid g;
    g.cells = macrocellCount(vol.lattice);
    g.cellSize = macrocellSize(vol.lattice.grid);
    g.marginBelow = m.x;
    g.marginAbove = m.y;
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

MacrocellGrid buildMacrocells(const Volume& vol, Scheme scheme)
{
    return build(vol, macrocellMargins(scheme));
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
    auto entry = [&](float v) {
        const double x = (double(v) - double(P.tfDomain.x)) * double(P.tfDomain.y);
        return int(std::clamp(std::floor(x), 0.0, last)); // +-inf clamp to the ends
    };
    // Pre-classified, a scheme interpolates the classified samples: zero opacity at every sample
    // it reads gives zero whatever the signs of its weights, so the samples' own range decides.
    const bool pre = P.features.z != 0;
    for (std::size_t i = 0; i < info.size(); ++i) {
        const glm::vec2 r = pre ? glm::vec2(grid.lo[i], grid.hi[i]) : macrocellRange(grid, i, scheme);
        const int e0 = std::max(entry(r.x) - 1, 0);
        const int e1 = std::min(entry(r.y) + 2, perLevel - 1);
        info[i] = positive[std::size_t(e1) + 1] - positive[std::size_t(e0)] > 0 ? 1.0f : 0.0f;
    }
    return info;
}

} // namespace bccray

namespace bccray {

std::vector<float> macrocellDistances(const std::vector<float>& occupancy, glm::ivec3 cells)
{
    const std::size_t n = std::size_t(cells.x) * std::size_t(cells.y) * std::size_t(cells.z);
    if (occupancy.size() != n || n == 0)
        return {};
    // Two chamfer passes with unit steps to all 26 neighbours give the exact Chebyshev distance
    // (it is the length of the shortest 26-connected path): forward over the 13 neighbours that
    // come earlier in raster order, backward over the other 13. The grid is padded by one cell of
    // "far" on every side, so that no neighbour needs a bounds check. Both maps in one sweep: to
    // the nearest occupied cell (for the skippable ones) and to the nearest skippable cell.
    const int px = cells.x + 2, py = cells.y + 2, pz = cells.z + 2;
    const std::size_t padded = std::size_t(px) * std::size_t(py) * std::size_t(pz);
    const int far = std::max({cells.x, cells.y, cells.z});
    std::vector<int> toOccupied(padded, far), toEmpty(padded, far);
    auto at = [&](int x, int y, int z) { return (std::size_t(z) * std::size_t(py) + std::size_t(y)) * std::size_t(px) + std::size_t(x); };
    for (int z = 0; z < cells.z; ++z)
        for (int y = 0; y < cells.y; ++y)
            for (int x = 0; x < cells.x; ++x) {
                const bool occupied = occupancy[(std::size_t(z) * std::size_t(cells.y) + std::size_t(y)) * std::size_t(cells.x) + std::size_t(x)] > 0.5f;
                const std::size_t i = at(x + 1, y + 1, z + 1);
                toOccupied[i] = occupied ? 0 : far;
                toEmpty[i] = occupied ? far : 0;
            }
    // Offsets of the 12 neighbours before a cell in raster order outside its own row (the row
    // before in its plane, the plane before); the 13th, the cell before in the row, is the scan
    // along the row that follows. Row by row, so that the 12 vectorise along the row: the same
    // minima as cell by cell, in another order.
    std::ptrdiff_t before[12];
    int m = 0;
    for (int dz = -1; dz <= 0; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                const std::ptrdiff_t o = (std::ptrdiff_t(dz) * py + dy) * px + dx;
                if (o < 0 && (dz != 0 || dy != 0))
                    before[m++] = o;
            }
    auto sweepRow = [&](std::size_t row, int sign) {
        int* a = toOccupied.data();
        int* b = toEmpty.data();
        // (These read finished rows only, so their order along x does not matter.)
        int* ra = a + row + 1;
        int* rb = b + row + 1;
        for (std::ptrdiff_t o : before) {
            const int* na = ra + sign * o;
            const int* nb = rb + sign * o;
            for (int x = 0; x < cells.x; ++x) {
                ra[x] = std::min(ra[x], na[x] + 1);
                rb[x] = std::min(rb[x], nb[x] + 1);
            }
        }
        for (int x = 1; x <= cells.x; ++x) {
            const std::size_t i = row + std::size_t(sign > 0 ? x : cells.x + 1 - x);
            const std::size_t j = std::size_t(std::ptrdiff_t(i) - sign);
            a[i] = std::min(std::min(a[i], a[j] + 1), far);
            b[i] = std::min(std::min(b[i], b[j] + 1), far);
        }
    };
    for (int z = 1; z <= cells.z; ++z)
        for (int y = 1; y <= cells.y; ++y)
            sweepRow(at(0, y, z), 1);
    for (int z = cells.z; z >= 1; --z)
        for (int y = cells.y; y >= 1; --y)
            sweepRow(at(0, y, z), -1);
    std::vector<float> table(n);
    std::size_t c = 0;
    for (int z = 1; z <= cells.z; ++z)
        for (int y = 1; y <= cells.y; ++y)
            for (int x = 1; x <= cells.x; ++x, ++c) {
                const std::size_t i = at(x, y, z);
                table[c] = toOccupied[i] == 0 ? float(toEmpty[i]) : -float(toOccupied[i]);
            }
    return table;
}

MacrocellBounds macrocellBounds(const std::vector<float>& occupancy, const MacrocellGrid& grid)
{
    MacrocellBounds b;
    glm::ivec3 lo(std::numeric_limits<int>::max()), hi(std::numeric_limits<int>::min());
    std::size_t i = 0;
    for (int z = 0; z < grid.cells.z; ++z)
        for (int y = 0; y < grid.cells.y; ++y)
            for (int x = 0; x < grid.cells.x; ++x, ++i)
                if (i < occupancy.size() && occupancy[i] > 0.5f) {
                    lo = glm::min(lo, glm::ivec3(x, y, z));
                    hi = glm::max(hi, glm::ivec3(x, y, z));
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
