// scheme_oracles.hpp - brute-force geometric oracles for the paper's reconstruction schemes
// (Theussl et al. 2003, sections 3.1-3.3), shared by test_schemes.cpp and test_schemes_bcc.cpp.
//
// Written here in double from docs/reference.md#lattices and the paper; no code is shared with shaders/shared/:
//  - nearest: every candidate lattice point within 3 of q, by squared distance;
//  - planes (CC slices, BCC planes): bilinear on the plane's own grid, found from its parity;
//  - fitted cube: the primary cube intersected with the secondary cube, each missing corner
//    resolved by searching the axis directions for the lattice edge it bisects;
//  - barycentric: the Delaunay tetrahedra enumerated from their primary edges, barycentric
//    coordinates by Cramer's rule.
//
// Tolerances (M = max |sample|, L = max - min sample, u = 2^-24 = 6e-8 per float rounding):
//  - kLerpTol = 2e-6*M. A lerp a + t(b - a) of values <= M adds <= 5uM (b - a <= 2M, t(b - a),
//    the sum); the deepest schemes here are 4 lerps deep (bilinear in two planes, then between):
//    20uM = 1.2e-6 M. The fitted cube's corner means add uM; the barycentric weights carry <= 2
//    roundings each, 4*2uM + 7uM for the weighted sum. The coordinate transforms are exact at the
//    test points (all coordinates >= 2 and float or dyadic: q - 1, q - floor(q), q/2, q - odd).
//  - Nearest is exact (a stored sample is returned). kTie = 1e-9 on squared distances marks an
//    exact tie (skipped, counted). The BCC scheme compares float squared distances, each within
//    3uD (D <= 1.25, the Voronoi cell's circumradius squared), so a candidate within
//    kNearTie = 1e-6 of the best may win as well (counted).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cpu_raycaster.hpp"
#include "render_setup.hpp"
#include "volume.hpp"

namespace bccray::scheme_oracles {

constexpr double kLerpTol = 2e-6;
constexpr double kEps24 = 1.0 / 16777216.0;
constexpr double kTie = 1e-9;
constexpr double kNearTie = 1e-6;
constexpr double kInside = -1e-9;         // barycentric coordinate still "inside" (double rounding)
constexpr double kDyadic = 4096.0;        // dyadic points: multiples of 2^-12, exact in float
constexpr double kCoarse = 64.0;          // coarse points: their squared distances are exact in float
constexpr double kFaceEps = 1.0 / 8192.0; // continuity step (exact in float)
constexpr int kMargin = 3;                // random points keep this far from the stored border

inline int gUnstored = 0; // oracle look-ups of points that are not stored samples (must stay 0)

inline std::string str(glm::dvec3 v)
{
    std::ostringstream s;
    s.precision(10);
    s << "(" << v.x << ", " << v.y << ", " << v.z << ")";
    return s.str();
}

inline Volume randomVolume(Grid g, glm::ivec3 dims, std::uint64_t seed)
{
    Volume vol;
    vol.lattice.grid = g;
    vol.lattice.dims = dims;
    vol.allocate(VoxelType::Float32);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (float& v : vol.floats())
        v = float(u(rng));
    vol.updateRange();
    return vol;
}

inline double maxAbs(const Volume& vol)
{
    return std::max(std::abs(double(vol.minValue)), std::abs(double(vol.maxValue)));
}

inline bool isBCC(glm::ivec3 h) { return ((h.x ^ h.y) & 1) == 0 && ((h.y ^ h.z) & 1) == 0; }
inline bool isPrimary(glm::ivec3 h) { return ((h.x | h.y | h.z) & 1) == 0; }

// The stored sample at lattice point h: a CC voxel, or a BCC point in half units through
// The stack of planes of docs/reference.md#bcc-storage (plane k = z; x = 2i + (k & 1), y = 2j + (k & 1)).
inline double at(const Volume& vol, glm::ivec3 h)
{
    const glm::ivec3 n = vol.lattice.dims;
    glm::ivec3 idx = h;
    if (vol.lattice.grid == Grid::BCC) {
        if (!isBCC(h)) {
            ++gUnstored;
            return 0.0;
        }
        const int odd = h.z & 1;
        idx = glm::ivec3((h.x - odd) / 2, (h.y - odd) / 2, h.z);
    }
    for (int a = 0; a < 3; ++a)
        if (idx[a] < 0 || idx[a] >= n[a]) {
            ++gUnstored;
            return 0.0;
        }
    return double(
        vol.floats()[(std::size_t(idx.z) * std::size_t(n.y) + std::size_t(idx.y)) * std::size_t(n.x) + std::size_t(idx.x)]);
}

// Largest stored lattice coordinate per axis.
inline glm::dvec3 extent(const Lattice& lat)
{
    const glm::ivec3 n = lat.dims;
    return lat.grid == Grid::CC ? glm::dvec3(n - 1) : glm::dvec3(2 * n.x - 1, 2 * n.y - 1, n.z - 1);
}

enum class Kind
{
    Nearest,
    Slices,
    Fitted,
    Barycentric
};

struct Case
{
    std::string name;
    Scheme scheme;
    Grid grid;
    Kind kind;
    int axis = 2; // stack axis of the plane schemes
};

inline std::vector<Case> allCases()
{
    std::vector<Case> c{{"cc nearest", Scheme::CCNearest, Grid::CC, Kind::Nearest}};
    for (int a = 0; a < 3; ++a) {
        c.push_back({"cc bilinear axis " + std::to_string(a), Scheme::CCBilinear, Grid::CC, Kind::Slices, a});
        c.push_back({"cc bilinear-mid axis " + std::to_string(a), Scheme::CCBilinearMid, Grid::CC, Kind::Slices, a});
    }
    c.push_back({"bcc nearest", Scheme::BCCNearest, Grid::BCC, Kind::Nearest});
    for (int a = 0; a < 3; ++a) {
        c.push_back({"bcc bilinear axis " + std::to_string(a), Scheme::BCCBilinear, Grid::BCC, Kind::Slices, a});
        c.push_back({"bcc bilinear-mid axis " + std::to_string(a), Scheme::BCCBilinearMid, Grid::BCC, Kind::Slices, a});
    }
    c.push_back({"bcc trilinear (fitted cube)", Scheme::BCCTrilinear, Grid::BCC, Kind::Fitted});
    c.push_back({"bcc barycentric", Scheme::BCCBarycentric, Grid::BCC, Kind::Barycentric});
    return c;
}

// Uneven sizes, so that a mix-up of nx, ny, nz shows.
inline const Volume& volumeFor(Grid g)
{
    static const Volume cc = randomVolume(Grid::CC, glm::ivec3(13, 10, 11), 7001);
    static const Volume bcc = randomVolume(Grid::BCC, glm::ivec3(11, 9, 21), 7002);
    return g == Grid::CC ? cc : bcc;
}

inline double recon(const Volume& vol, const Case& c, glm::dvec3 q)
{
    return double(reconstructAtLattice(vol, c.scheme, glm::vec3(q), ShearFrame{c.axis, 1, 1}));
}

struct Oracle
{
    double value = 0.0;
    std::string structure;                            // non-empty: the geometric construction failed (why)
    double gap = 0.0;                                 // nearest: second best minus best squared distance
    std::vector<std::pair<double, glm::ivec3>> close; // nearest: (squared distance, point) within
                                                      // kNearTie of the best, best first
    int distinct = 0;                                 // fitted cube: distinct lattice points used
    int containing = 0;                               // barycentric: tetrahedra containing q
    double spread = 0.0;                              // barycentric: largest difference between their values
};

// Nearest: every lattice point within 3 of q per axis, by squared distance.
inline Oracle oracleNearest(const Volume& vol, glm::dvec3 q)
{
    const bool bcc = vol.lattice.grid == Grid::BCC;
    const glm::ivec3 c(glm::floor(q));
    std::vector<std::pair<double, glm::ivec3>> cand;
    for (int dz = -3; dz <= 3; ++dz)
        for (int dy = -3; dy <= 3; ++dy)
            for (int dx = -3; dx <= 3; ++dx) {
                const glm::ivec3 h = c + glm::ivec3(dx, dy, dz);
                if (bcc && !isBCC(h))
                    continue;
                const glm::dvec3 d = q - glm::dvec3(h);
                cand.push_back({glm::dot(d, d), h});
            }
    std::sort(cand.begin(), cand.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    Oracle o;
    o.gap = cand[1].first - cand[0].first;
    for (const auto& [d, h] : cand)
        if (d - cand[0].first < kNearTie)
            o.close.push_back({d, h});
    o.value = at(vol, cand[0].second);
    return o;
}

// Planes of the stack along A: plane m holds the lattice points with h_A = m; CC: all integer
// in-plane coordinates; BCC: in-plane coordinates of m's parity, spacing 2. Bilinear in the plane
// floor(q_A) and the next one, linear between.
inline Oracle oracleSlices(const Volume& vol, int A, glm::dvec3 q)
{
    const bool bcc = vol.lattice.grid == Grid::BCC;
    const int ax[2] = {(A + 1) % 3, (A + 2) % 3};
    const int step = bcc ? 2 : 1;
    Oracle o;
    const int m0 = int(std::floor(q[A]));
    const double tw = q[A] - m0;
    for (int dm = 0; dm < 2; ++dm) {
        const int m = m0 + dm;
        int lo[2];
        double t[2];
        for (int s = 0; s < 2; ++s) { // the plane's grid line at or below q
            lo[s] = int(std::floor(q[ax[s]]));
            if (bcc && ((lo[s] - m) & 1) != 0)
                --lo[s];
            t[s] = (q[ax[s]] - lo[s]) / step;
        }
        double v = 0.0;
        for (int d = 0; d < 4; ++d) {
            glm::ivec3 h;
            h[A] = m;
            h[ax[0]] = lo[0] + step * (d & 1);
            h[ax[1]] = lo[1] + step * (d >> 1);
            if (bcc && !isBCC(h))
                o.structure = "plane corner is not a lattice point";
            v += ((d & 1) ? t[0] : 1.0 - t[0]) * ((d >> 1) ? t[1] : 1.0 - t[1]) * at(vol, h);
        }
        o.value += (dm ? tw : 1.0 - tw) * v;
    }
    return o;
}

// Fitted cube (section 3.2): the primary cube [2 floor(q/2), +2]^3 intersected with the secondary
// cube [2 floor((q-1)/2) + 1, +2]^3; its lattice corners are samples, each other corner the mean of
// the lattice edge of length 2 it bisects; trilinear in the cube.
inline Oracle oracleFitted(const Volume& vol, glm::dvec3 q)
{
    Oracle o;
    glm::ivec3 lo;
    for (int a = 0; a < 3; ++a) {
        const int p = 2 * int(std::floor(q[a] / 2.0));
        const int s = 2 * int(std::floor((q[a] - 1.0) / 2.0)) + 1;
        lo[a] = std::max(p, s);
        if (std::min(p, s) + 2 - lo[a] != 1)
            o.structure = "cube side is not 1";
    }
    const glm::dvec3 t = q - glm::dvec3(lo);
    std::vector<std::array<int, 3>> used;
    int latticeCorners = 0, primaryCorners = 0, ppEdges = 0, ssEdges = 0;
    glm::ivec3 primary(0), secondary(0);
    for (int d = 0; d < 8; ++d) {
        const glm::ivec3 dd(d & 1, (d >> 1) & 1, (d >> 2) & 1);
        const glm::ivec3 h = lo + dd;
        double v = 0.0;
        if (isBCC(h)) {
            ++latticeCorners;
            (isPrimary(h) ? primary : secondary) = dd;
            primaryCorners += isPrimary(h) ? 1 : 0;
            v = at(vol, h);
            used.push_back({h.x, h.y, h.z});
        } else {
            int edges = 0;
            glm::ivec3 e(0);
            for (int a = 0; a < 3; ++a) {
                glm::ivec3 ea(0);
                ea[a] = 1;
                if (isBCC(h + ea) && isBCC(h - ea)) {
                    ++edges;
                    e = ea;
                }
            }
            if (edges != 1)
                o.structure = "a missing corner bisects " + std::to_string(edges) + " lattice edges";
            ++(isPrimary(h + e) ? ppEdges : ssEdges);
            v = 0.5 * (at(vol, h - e) + at(vol, h + e));
            used.push_back({h.x - e.x, h.y - e.y, h.z - e.z});
            used.push_back({h.x + e.x, h.y + e.y, h.z + e.z});
        }
        o.value += (dd.x ? t.x : 1.0 - t.x) * (dd.y ? t.y : 1.0 - t.y) * (dd.z ? t.z : 1.0 - t.z) * v;
    }
    if (latticeCorners != 2 || primaryCorners != 1 || primary + secondary != glm::ivec3(1))
        o.structure = "corners: not one primary and the opposite secondary";
    if (ppEdges != 3 || ssEdges != 3)
        o.structure = "edges: not 3 primary-primary and 3 secondary-secondary";
    std::sort(used.begin(), used.end());
    o.distinct = int(std::unique(used.begin(), used.end()) - used.begin());
    return o;
}

using Tet = std::array<glm::ivec3, 4>;

inline double det3(glm::dvec3 a, glm::dvec3 b, glm::dvec3 c) { return glm::dot(a, glm::cross(b, c)); }

// Delaunay tetrahedra (section 3.3, Figure 4) that may contain q: a primary edge X, X + 2e_i and,
// perpendicular to it, a secondary edge of two of the points Y = X + e_i +- e_j +- e_k (each at
// distance sqrt 3 from X and X + 2e_i) two apart along j or k. Every tetrahedron has exactly one
// primary edge, so each is listed once. A tetrahedron holding q has X_a in [q_a - 2, q_a + 1].
inline std::vector<Tet> tetsNear(glm::dvec3 q)
{
    std::vector<Tet> tets;
    const glm::ivec3 f = 2 * glm::ivec3(glm::floor(q / 2.0));
    for (int dz = -2; dz <= 2; dz += 2)
        for (int dy = -2; dy <= 2; dy += 2)
            for (int dx = -2; dx <= 2; dx += 2) {
                const glm::ivec3 X = f + glm::ivec3(dx, dy, dz);
                for (int i = 0; i < 3; ++i) {
                    glm::ivec3 X2 = X;
                    X2[i] += 2;
                    for (int spine : {(i + 1) % 3, (i + 2) % 3}) {
                        const int other = 3 - i - spine;
                        for (int so : {-1, 1}) {
                            glm::ivec3 Y = X;
                            Y[i] += 1;
                            Y[other] += so;
                            glm::ivec3 Y1 = Y, Y2 = Y;
                            Y1[spine] -= 1;
                            Y2[spine] += 1;
                            tets.push_back({X, X2, Y1, Y2});
                        }
                    }
                }
            }
    return tets;
}

// Barycentric coordinates of q in t (Cramer's rule on the edge vectors from t[0]).
inline std::array<double, 4> barycentric(const Tet& t, glm::dvec3 q)
{
    const glm::dvec3 v0(t[0]), e1 = glm::dvec3(t[1]) - v0, e2 = glm::dvec3(t[2]) - v0, e3 = glm::dvec3(t[3]) - v0;
    const glm::dvec3 d = q - v0;
    const double D = det3(e1, e2, e3);
    const double l1 = det3(d, e2, e3) / D, l2 = det3(e1, d, e3) / D, l3 = det3(e1, e2, d) / D;
    return {1.0 - l1 - l2 - l3, l1, l2, l3};
}

inline Oracle oracleBarycentric(const Volume& vol, glm::dvec3 q)
{
    Oracle o;
    for (const Tet& t : tetsNear(q)) {
        bool box = true;
        for (int a = 0; a < 3 && box; ++a) {
            const int lo = std::min({t[0][a], t[1][a], t[2][a], t[3][a]});
            const int hi = std::max({t[0][a], t[1][a], t[2][a], t[3][a]});
            box = q[a] >= lo - 1e-9 && q[a] <= hi + 1e-9;
        }
        if (!box)
            continue;
        const auto l = barycentric(t, q);
        if (*std::min_element(l.begin(), l.end()) < kInside)
            continue;
        double v = 0.0;
        for (int n = 0; n < 4; ++n)
            v += l[std::size_t(n)] * at(vol, t[std::size_t(n)]);
        if (o.containing++ == 0)
            o.value = v;
        o.spread = std::max(o.spread, std::abs(v - o.value));
    }
    if (o.containing == 0)
        o.structure = "no tetrahedron contains q";
    return o;
}

inline Oracle oracle(const Volume& vol, const Case& c, glm::dvec3 q)
{
    switch (c.kind) {
    case Kind::Nearest:
        return oracleNearest(vol, q);
    case Kind::Slices:
        return oracleSlices(vol, c.axis, q);
    case Kind::Fitted:
        return oracleFitted(vol, q);
    default:
        return oracleBarycentric(vol, q);
    }
}

inline double dyadic(double x) { return std::round(x * kDyadic) / kDyadic; }

// Rounds to float through a volatile: GCC 12.2 at -O2 folds the round trip
// glm::dvec3(glm::vec3(q)) to q (its SLP vectorizer drops double->float->double on paired lanes).
inline double toFloat(double x)
{
    volatile float f = static_cast<float>(x);
    return double(f);
}

// Uniform in [kMargin, extent - kMargin] per axis, rounded to multiples of 1/grid (grid = 0: to
// float).
inline glm::dvec3 randomPoint(const Lattice& lat, std::mt19937_64& rng, double grid = kDyadic)
{
    const glm::dvec3 hi = extent(lat) - double(kMargin);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    glm::dvec3 q;
    for (int a = 0; a < 3; ++a) {
        q[a] = kMargin + u(rng) * (hi[a] - kMargin);
        q[a] = grid > 0.0 ? std::round(q[a] * grid) / grid : toFloat(q[a]);
    }
    return q;
}

inline std::vector<glm::dvec3> randomPoints(const Lattice& lat, int count, double grid, std::uint64_t seed)
{
    std::mt19937_64 rng(seed);
    std::vector<glm::dvec3> p(static_cast<std::size_t>(count));
    for (auto& q : p)
        q = randomPoint(lat, rng, grid);
    return p;
}

// A family of planes n.q = offset + period*Z (n has entries 0, +-1).
struct Face
{
    glm::ivec3 n;
    double period, offset;
};

inline bool onFace(glm::dvec3 q, const Face& f)
{
    const double r = (glm::dot(glm::dvec3(f.n), q) - f.offset) / f.period;
    return r == std::round(r);
}

inline int lastAxis(glm::ivec3 n) { return n.z ? 2 : n.y ? 1 : 0; }

inline int idot(glm::ivec3 a, glm::ivec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

// Moves q onto the nearest plane of f along f's last nonzero axis (exact on dyadic points).
inline glm::dvec3 snap(glm::dvec3 q, const Face& f)
{
    const int along = lastAxis(f.n);
    const double s = glm::dot(glm::dvec3(f.n), q);
    const double target = f.offset + f.period * std::round((s - f.offset) / f.period);
    q[along] += (target - s) / f.n[along];
    return q;
}

// Where each scheme switches cells (its faces), or for nearest where its Voronoi cells meet.
inline std::vector<Face> facesFor(const Case& c)
{
    std::vector<Face> f;
    for (int a = 0; a < 3; ++a) {
        glm::ivec3 e(0);
        e[a] = 1;
        // CC Voronoi faces are half-integer planes; every other scheme switches at integers (BCC
        // nearest: square faces; barycentric: octant boundaries, where its case split changes).
        f.push_back({e, 1.0, c.kind == Kind::Nearest && c.grid == Grid::CC ? 0.5 : 0.0});
    }
    if (c.kind == Kind::Nearest && c.grid == Grid::BCC) // hexagonal faces: sigma.(q - p) = 1.5
        for (int sy : {-1, 1})
            for (int sz : {-1, 1})
                f.push_back({glm::ivec3(1, sy, sz), 1.0, 0.5});
    if (c.kind == Kind::Barycentric) // tetrahedron faces: the box spline's knot planes
        for (int a = 0; a < 3; ++a)
            for (int s : {-1, 1}) {
                glm::ivec3 n(0);
                n[a] = 1;
                n[(a + 1) % 3] = s;
                f.push_back({n, 2.0, 0.0});
            }
    return f;
}

// Adversarial points: lattice points, points on one or two face families, and the float
// neighbours of each (one ulp away along each axis, all axes, and mixed signs).
inline std::vector<glm::dvec3> adversarialPoints(const Volume& vol, const Case& c, std::uint64_t seed)
{
    std::mt19937_64 rng(seed);
    std::vector<glm::dvec3> base;
    for (int n = 0; n < 200; ++n) {
        const glm::dvec3 q = randomPoint(vol.lattice, rng);
        const Oracle near = oracleNearest(vol, q);
        base.push_back(glm::dvec3(near.close[0].second));
    }
    const auto faces = facesFor(c);
    for (std::size_t i = 0; i < faces.size(); ++i) {
        // Half of them on the coarse grid, where exact ties stay exact in float.
        for (int n = 0; n < 300; ++n)
            base.push_back(snap(randomPoint(vol.lattice, rng, n % 2 ? kCoarse : kDyadic), faces[i]));
        // On two families at once: a move along d = n_j |n_i|^2 - n_i (n_i.n_j) keeps n_i.q and changes
        // n_j.q by k = |n_i|^2 |n_j|^2 - (n_i.n_j)^2 per unit (exact where k is a power of two).
        for (std::size_t j = i + 1; j < faces.size(); ++j)
            for (int n = 0; n < 40; ++n) {
                const Face &fi = faces[i], &fj = faces[j];
                const glm::dvec3 q = snap(randomPoint(vol.lattice, rng, n % 2 ? kCoarse : kDyadic), fi);
                const glm::ivec3 d = fj.n * idot(fi.n, fi.n) - fi.n * idot(fi.n, fj.n);
                const int k = idot(fj.n, d);
                const double s = glm::dot(glm::dvec3(fj.n), q);
                const double target = fj.offset + fj.period * std::round((s - fj.offset) / fj.period);
                const glm::dvec3 r = q + glm::dvec3(d) * ((target - s) / k);
                if (onFace(r, fi) && onFace(r, fj))
                    base.push_back(r);
            }
    }
    std::vector<glm::dvec3> pts;
    for (const glm::dvec3& q : base) {
        pts.push_back(q);
        const glm::vec3 qf(q);
        for (float dir : {1e30f, -1e30f}) {
            glm::vec3 all = qf, mixed = qf;
            for (int a = 0; a < 3; ++a) {
                glm::vec3 one = qf;
                one[a] = all[a] = std::nextafter(qf[a], dir);
                pts.push_back(glm::dvec3(one));
            }
            mixed[0] = std::nextafter(qf[0], dir);
            mixed[1] = std::nextafter(qf[1], -dir);
            pts.push_back(glm::dvec3(all));
            pts.push_back(glm::dvec3(mixed));
        }
    }
    return pts;
}

} // namespace bccray::scheme_oracles
