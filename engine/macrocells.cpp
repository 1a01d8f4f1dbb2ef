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
// cells to infinity.
std::vector<glm::ivec2> cellSpans(int extent, int cells, int size, int below, int above)
{
    std::vector<glm::ivec2> spans(std::size_t(extent) + 1);
    for (int q = 0; q <= extent; ++q) {
        const int c0 = std::clamp(-floorDiv(above - q, size) - 1, 0, cells - 1); // ceil((q - above)/size) - 1
        const int c1 = std::clamp(floorDiv(q + below, size), 0, cells - 1);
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
    const bool bcc = l.grid == Grid::BCC;
    const glm::ivec3 n = l.dims;
    std::size_t index = 0;
    for (int k = 0; k < n.z; ++k) {
        const int odd = bcc ? (k & 1) : 0;
        const glm::ivec2 cz = sz[std::size_t(k)];
        for (int j = 0; j < n.y; ++j) {
            const glm::ivec2 cy = sy[std::size_t(bcc ? 2 * j + odd : j)];
            for (int i = 0; i < n.x; ++i, ++index) {
                const glm::ivec2 cx = sx[std::size_t(bcc ? 2 * i + odd : i)];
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
    // About 8 CC voxels either way (a BCC half cube side is 1/sqrt(2) of the equivalent CC spacing).
    return g == Grid::CC ? 8 : 12;
}

glm::ivec2 macrocellMargins(Grid g)
{
    return g == Grid::CC ? glm::ivec2(2, 3) : glm::ivec2(5, 5);
}

glm::ivec3 macrocellCount(const Lattice& l)
{
    const glm::ivec3 ext = latticeExtent(l);
    const int size = macrocellSize(l.grid);
    return glm::max(ext / size + 1, glm::ivec3(1));
}

MacrocellGrid buildMacrocells(const Volume& vol)
{
    MacrocellGrid g;
    g.cells = macrocellCount(vol.lattice);
    g.cellSize = macrocellSize(vol.lattice.grid);
    const glm::ivec2 m = macrocellMargins(vol.lattice.grid);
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
    const sh::RenderParams& P = frame.params;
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
