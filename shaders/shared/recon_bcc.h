// recon_bcc.h - reconstruction on the body-centred cubic grid. Input: lattice coordinates q in
// half cube sides, where the lattice is the integer points with x = y = z (mod 2) (see
// lattice.h). Shared by GLSL and C++.
#ifndef BCCRAY_SHARED_RECON_BCC_H
#define BCCRAY_SHARED_RECON_BCC_H

#include "lattice.h"

// Nearest neighbour: the closer of the nearest primary point (even coordinates) and the nearest
// secondary point (odd coordinates), i.e. the lattice point whose Voronoi cell (a truncated
// octahedron) holds q. Ties go to the primary point.
BCC_INLINE float reconBCCNearest(vec3 q)
{
    vec3 p = 2.0f * floor(q * 0.5f + vec3(0.5f, 0.5f, 0.5f));
    vec3 s = 2.0f * floor(q * 0.5f) + vec3(1.0f, 1.0f, 1.0f);
    precise vec3 dp = q - p;
    precise vec3 ds = q - s;
    vec3 n = dot3(dp, dp) <= dot3(ds, ds) ? p : s;
    return fetchBCC(ivec3(n));
}

// Bilinear interpolation in plane m of the stack along `axis` at in-plane coordinates (qb, qc):
// plane m is a 2D CC grid of spacing 2 offset by (m & 1) in both directions.
BCC_INLINE float bccPlaneBilinear(int axis, int m, float qb, float qc)
{
    int o = m & 1;
    precise float u = (qb - float(o)) * 0.5f;
    precise float v = (qc - float(o)) * 0.5f;
    float fu = floor(u);
    float fv = floor(v);
    precise float tu = u - fu;
    precise float tv = v - fv;
    int b0 = 2 * int(fu) + o;
    int c0 = 2 * int(fv) + o;
    vec4 f = fetchQuadBCC(axis, unpermute(axis, m, b0, c0));
    return ibilerp(f.x, f.y, f.z, f.w, tu, tv);
}

// Planes of the stack along `axis` (paper section 3.1; plane spacing a/2): bilinear in the two
// planes around q, linear between them. On a plane it is that plane's bilinear interpolation
// alone (what plane-locked rays sample); halfway it is the mean of both (Wan et al.'s
// intermediate planes); elsewhere the same linear blend (adaptive refinement).
BCC_INLINE float reconBCCPlanes(vec3 q, int axis)
{
    int b = axis == 2 ? 0 : axis + 1;
    int c = axis == 0 ? 2 : axis - 1;
    float fw = floor(q[axis]);
    int m = int(fw);
    precise float tw = q[axis] - fw;
    float s0 = bccPlaneBilinear(axis, m, q[b], q[c]);
    if (tw == 0.0f)
        return s0;
    float s1 = bccPlaneBilinear(axis, m + 1, q[b], q[c]);
    precise float r = ilerp(s0, s1, tw);
    return r;
}

// A corner of the fitted cube: a lattice point, or the midpoint of the unique lattice edge of
// length a that it bisects. Such a corner has two coordinates of one parity and one of the other;
// the edge runs along that odd-one-out axis (primary-primary when the majority is even,
// secondary-secondary when it is odd).
BCC_INLINE float bccFittedCorner(ivec3 h)
{
    int px = h.x & 1;
    int py = h.y & 1;
    int pz = h.z & 1;
    // The odd-one-out axis; all zero at a lattice point, where (v + v) / 2 = v exactly. Branch-free,
    // since neighbouring invocations meet corners of different kinds.
    ivec3 e = ivec3((px ^ py) & (px ^ pz), (py ^ px) & (py ^ pz), (pz ^ px) & (pz ^ py));
    precise float s = fetchBCC(h - e) + fetchBCC(h + e);
    precise float r = s * 0.5f;
    return r;
}

// Fitted-cube trilinear (paper section 3.2): the largest cube around q free of other samples is
// the intersection of the primary and the secondary cube containing q, the half-unit cube
// [floor(q), floor(q)+1]; one of its corners is primary, the opposite one secondary, the other six
// are edge midpoints (bccFittedCorner). Trilinear in that cube: 8 distinct samples, piecewise
// cubic, continuous, exact for linear functions.
BCC_INLINE float reconBCCTrilinear(vec3 q)
{
    vec3 f = floor(q);
    ivec3 c = ivec3(f);
    precise vec3 t = q - f;
    float v000 = bccFittedCorner(c);
    float v100 = bccFittedCorner(c + ivec3(1, 0, 0));
    float v010 = bccFittedCorner(c + ivec3(0, 1, 0));
    float v110 = bccFittedCorner(c + ivec3(1, 1, 0));
    float v001 = bccFittedCorner(c + ivec3(0, 0, 1));
    float v101 = bccFittedCorner(c + ivec3(1, 0, 1));
    float v011 = bccFittedCorner(c + ivec3(0, 1, 1));
    float v111 = bccFittedCorner(c + ivec3(1, 1, 1));
    return itrilerp(v000, v100, v010, v110, v001, v101, v011, v111, t);
}

// Barycentric interpolation on the Delaunay tetrahedralization (paper section 3.3). Every
// Delaunay tetrahedron joins two secondary points a cube side apart along one axis with two
// primary points a cube side apart along a perpendicular axis. Locate q relative to S, the
// secondary point at the centre of the primary cube holding q: the octant of that cube (three sign
// comparisons), then the order of |q - S| along the axes (three comparisons), i >= j >= k. In the
// octant's frame (axes reflected by the signs sg) the tetrahedron holding q is always
//   A = S, B = S + 2 e_i, C = S + e_i + e_j + e_k, D = S + e_i + e_j - e_k,
// so all twelve tetrahedron orientations share one precomputed barycentric transform of
// u = |q - S| sorted: b = (u_i - u_j)/2, c = (u_j + u_k)/2, d = (u_j - u_k)/2, a = 1 - b - c - d.
BCC_INLINE float reconBCCBarycentric(vec3 q)
{
    vec3 sf = 2.0f * floor(q * 0.5f) + vec3(1.0f, 1.0f, 1.0f);
    precise vec3 r = q - sf;
    ivec3 sg = ivec3(r.x < 0.0f ? -1 : 1, r.y < 0.0f ? -1 : 1, r.z < 0.0f ? -1 : 1);
    vec3 u = abs(r);
    int i, j, k;
    if (u.x >= u.y) {
        if (u.y >= u.z) { i = 0; j = 1; k = 2; }
        else if (u.x >= u.z) { i = 0; j = 2; k = 1; }
        else { i = 2; j = 0; k = 1; }
    } else {
        if (u.x >= u.z) { i = 1; j = 0; k = 2; }
        else if (u.y >= u.z) { i = 1; j = 2; k = 0; }
        else { i = 2; j = 1; k = 0; }
    }
    ivec3 ei = ivec3(0, 0, 0);
    ivec3 ej = ivec3(0, 0, 0);
    ivec3 ek = ivec3(0, 0, 0);
    ei[i] = sg[i];
    ej[j] = sg[j];
    ek[k] = sg[k];
    ivec3 s = ivec3(sf);
    precise float wb = (u[i] - u[j]) * 0.5f;
    precise float wc = (u[j] + u[k]) * 0.5f;
    precise float wd = (u[j] - u[k]) * 0.5f;
    precise float wa = 1.0f - (u[i] + u[j]) * 0.5f;
    float fa = fetchBCC(s);
    float fb = fetchBCC(s + 2 * ei);
    float fc = fetchBCC(s + ei + ej + ek);
    float fd = fetchBCC(s + ei + ej - ek);
    return iweighted4(wa, fa, wb, fb, wc, fc, wd, fd);
}

// Sheared trilinear (Theussl et al. 2003, section 3.4). The BCC lattice is the image of a CC lattice
// under a shear: with stack axis A and the next two axes B, C, its points are
//   i*(2,0,0) + j*(0,2,0) + k*(sB, sC, 1)     (components ordered B, C, A; half units)
// for signs sB, sC = +-1. In the sheared coordinates u = (qB - sB*qA)/2, v = (qC - sC*qA)/2, w = qA
// every cell is a unit cube, and the scheme is trilinear interpolation there: first along the
// sheared edges (w), then bilinearly in the resulting square (u, then v). The stack axis a and the
// signs sb, sc are chosen per view so that the sheared edges are as parallel to the ray as possible.
// q in sheared coordinates: its cell (iu, iv, iw), the fractions, and where the cell's first
// corner lies in plane iw. Corner (du, dv, dw) lies at A = iw+dw, B = 2(iu+du) + sB(iw+dw),
// C = 2(iv+dv) + sC(iw+dw).
struct ShearedCell
{
    int iu;
    int iv;
    int iw;
    float tu;
    float tv;
    float tw;
    int b0;
    int c0;
};

BCC_INLINE ShearedCell shearedCell(vec3 q, int a, int sb, int sc)
{
    int b = a == 2 ? 0 : a + 1;
    int c = a == 0 ? 2 : a - 1;
    precise float w = q[a];
    precise float u = (q[b] - float(sb) * w) * 0.5f;
    precise float v = (q[c] - float(sc) * w) * 0.5f;
    float fu = floor(u);
    float fv = floor(v);
    float fw = floor(w);
    ShearedCell cell;
    cell.iu = int(fu);
    cell.iv = int(fv);
    cell.iw = int(fw);
    precise float tu = u - fu;
    precise float tv = v - fv;
    precise float tw = w - fw;
    cell.tu = tu;
    cell.tv = tv;
    cell.tw = tw;
    cell.b0 = 2 * cell.iu + sb * cell.iw;
    cell.c0 = 2 * cell.iv + sc * cell.iw;
    return cell;
}

BCC_INLINE float reconBCCSheared(vec3 q, int a, int sb, int sc)
{
    ShearedCell cell = shearedCell(q, a, sb, sc);
    int iw = cell.iw;
    float tu = cell.tu;
    float tv = cell.tv;
    float tw = cell.tw;
    int b0 = cell.b0;
    int c0 = cell.c0;
    int b1 = b0 + sb;
    int c1 = c0 + sc;
    // The two planes' quads (corners 00, 10, 01, 11 in u, v), one fetchQuadBCC each.
    vec4 p0 = fetchQuadBCC(a, unpermute(a, iw, b0, c0));
    vec4 p1 = fetchQuadBCC(a, unpermute(a, iw + 1, b1, c1));
    precise float e00 = ilerp(p0.x, p1.x, tw);
    precise float e10 = ilerp(p0.y, p1.y, tw);
    precise float e01 = ilerp(p0.z, p1.z, tw);
    precise float e11 = ilerp(p0.w, p1.w, tw);
    return ibilerp(e00, e10, e01, e11, tu, tv);
}

// The two neighbours of q one lattice unit apart along an axis off the stack axis (x: q's
// coordinate there, s: that axis's shear sign, w: q_A, i: q's cell along the sheared coordinate):
// each one's fraction along the sheared coordinate, from its own x +- 1.0, as reconBCCSheared
// computes it, and whether its cell is the next one up (columns i + 1, i + 2) or down (i - 1, i).
struct ShearedPair
{
    float tUp;
    float tDown;
    bool up;
    bool down;
};

BCC_INLINE ShearedPair shearedPair(float x, int s, float w, int i)
{
    float xUp = x + 1.0f;
    float xDown = x - 1.0f;
    precise float uUp = (xUp - float(s) * w) * 0.5f;
    precise float uDown = (xDown - float(s) * w) * 0.5f;
    float fUp = floor(uUp);
    float fDown = floor(uDown);
    precise float tUp = uUp - fUp;
    precise float tDown = uDown - fDown;
    ShearedPair p;
    p.tUp = tUp;
    p.tDown = tDown;
    p.up = int(fUp) > i;
    p.down = int(fDown) < i;
    return p;
}

// The central differences of the sheared reconstruction one lattice unit apart around q, per axis
// f(q + e_i) - f(q - e_i), where each f is what reconBCCSheared gives at q +- e_i (q's coordinate
// plus or minus 1.0, rounded), with the same corners, fractions and order of operations; but the
// four neighbours off the stack axis are computed from q's cell. Along B, q +- e_B moves u by
// about half a cell and leaves v and w as they are: each neighbour's cell is q's or the next one
// along u, so it shares q's sheared edges (the ilerps along w) and needs at most one column of
// edges more. Of the two neighbours, at most one leaves q's cell, except where u's fraction lies
// within rounding of 1/2, so one extra column (a quad per plane) serves whichever leaves. Along C
// the same with v and a row. The neighbours along the stack axis move in u, v and w together and
// share no edge; they, and where both neighbours along B (or C) leave q's cell the lower one, are
// reconstructed on their own. The six then read 10 quads (12 one by one) and take 38 linear
// interpolations (42), with fewer index computations. q's cell and the extra column and row are
// one loop of three trips, and the neighbours reconstructed on their own another of 2-4, so that a
// shader holds four quad reads here (ten written out took lavapipe 1.7x the time to build the
// pipeline; docs/design.md#speed-on-lavapipe).
BCC_INLINE vec3 bccShearedDifferences(vec3 q, int a, int sb, int sc)
{
    int b = a == 2 ? 0 : a + 1;
    int c = a == 0 ? 2 : a - 1;
    precise float w = q[a];
    ShearedCell cell = shearedCell(q, a, sb, sc);
    int iu = cell.iu;
    int iv = cell.iv;
    int iw = cell.iw;
    float tw = cell.tw;
    int b0 = cell.b0;
    int c0 = cell.c0;
    // The neighbours along B: their u, each from its own q_B +- 1.0 (v, w and tv are q's); along C
    // their v from q_C +- 1.0 (u, w and tu are q's).
    ShearedPair pb = shearedPair(q[b], sb, w, iu);
    ShearedPair pc = shearedPair(q[c], sc, w, iv);
    // q's cell (k = 0), its sheared edges at columns iu, iu + 1 and rows iv, iv + 1 as
    // reconBCCSheared reads them; the extra column (k = 1: iu + 2 where the upper neighbour along
    // B leaves q's cell, else iu - 1; column j lies at B = 2j + sB*iw in plane iw) and the extra
    // row (k = 2, the same along C). A loop of three trips, one quad per plane each, so that a
    // shader holds two quad reads here.
    int xb = pb.up ? 4 : -2;
    int yc = pc.up ? 4 : -2;
    float e00 = 0.0f;
    float e10 = 0.0f;
    float e01 = 0.0f;
    float e11 = 0.0f;
    float ex0 = 0.0f;
    float ex1 = 0.0f;
    float ey0 = 0.0f;
    float ey1 = 0.0f;
    for (int k = 0; k < 3; ++k) {
        int ob = k == 1 ? xb : 0;
        int oc = k == 2 ? yc : 0;
        vec4 r0 = fetchQuadBCC(a, unpermute(a, iw, b0 + ob, c0 + oc));
        vec4 r1 = fetchQuadBCC(a, unpermute(a, iw + 1, b0 + ob + sb, c0 + oc + sc));
        precise float g00 = ilerp(r0.x, r1.x, tw);
        precise float g10 = ilerp(r0.y, r1.y, tw);
        precise float g01 = ilerp(r0.z, r1.z, tw);
        precise float g11 = ilerp(r0.w, r1.w, tw);
        if (k == 0) {
            e00 = g00;
            e10 = g10;
            e01 = g01;
            e11 = g11;
        } else if (k == 1) {
            ex0 = g00;
            ex1 = g01;
        } else {
            ey0 = g00;
            ey1 = g10;
        }
    }
    float tu = cell.tu;
    float tv = cell.tv;
    float fbUp = ibilerp(pb.up ? e10 : e00, pb.up ? ex0 : e10, pb.up ? e11 : e01, pb.up ? ex1 : e11, pb.tUp, tv);
    float fbDown =
        ibilerp(pb.down ? ex0 : e00, pb.down ? e00 : e10, pb.down ? ex1 : e01, pb.down ? e01 : e11, pb.tDown, tv);
    float fcUp = ibilerp(pc.up ? e01 : e00, pc.up ? e11 : e10, pc.up ? ey0 : e01, pc.up ? ey1 : e11, tu, pc.tUp);
    float fcDown =
        ibilerp(pc.down ? ey0 : e00, pc.down ? ey1 : e10, pc.down ? e00 : e01, pc.down ? e10 : e11, tu, pc.tDown);
    // On their own: the two along the stack axis, then the lower one along B and along C where
    // both of a pair leave q's cell (the extra column or row is the upper one's).
    bool bBoth = pb.up && pb.down;
    bool cBoth = pc.up && pc.down;
    int trips = 2 + (bBoth ? 1 : 0) + (cBoth ? 1 : 0);
    float faUp = 0.0f;
    float faDown = 0.0f;
    for (int i = 0; i < trips; ++i) {
        int axis = i < 2 ? a : ((i == 2 && bBoth) ? b : c);
        vec3 qi = q;
        qi[axis] = qi[axis] + (i == 0 ? 1.0f : -1.0f);
        float r = reconBCCSheared(qi, a, sb, sc);
        if (i == 0)
            faUp = r;
        else if (i == 1)
            faDown = r;
        else if (axis == b)
            fbDown = r;
        else
            fcDown = r;
    }
    vec3 d = vec3(0.0f, 0.0f, 0.0f);
    precise float da = faUp - faDown;
    precise float db = fbUp - fbDown;
    precise float dc = fcUp - fcDown;
    d[a] = da;
    d[b] = db;
    d[c] = dc;
    return d;
}

// Radial cubic B-spline (beyond the paper; its section 6 proposes radially symmetric filters):
// the value at q is sum_p w_p f(p) / sum_p w_p over the lattice points p with |p - q| < 2, where
// w_p = beta(|p - q| / s), beta the 1D cubic B-spline (support [-2, 2]) and s = 1 half cube side
// (a/2): the support reaches the nearest shell (|p - q| = sqrt3 at a lattice point, weight 0.0032)
// and ends at the second (2). Dividing by the sum reproduces constants exactly (up to float
// rounding); the weights are positive, so a value never leaves its samples' range. Every point of
// space lies within sqrt5/2 < 2 of a lattice point, so the sum is at least beta(sqrt5/2) = 0.11.
// The points are enumerated deterministically: the lattice points among the integer offsets
// -1..2 from floor(q) (which hold every p with |p_i - q_i| < 2), z, then y, then x, ascending: per
// plane z the two x and two y of z's parity, 16 points; those outside the radius get weight 0 by a
// select, so no lane branches (GPU and CPU sum the same terms in the same order). Not
// interpolating, not linear-exact (a smoothing filter).
BCC_INLINE float radialBSplineWeight(float r2)
{
    precise float r = sqrt(r2);
    precise float a = (0.5f * r - 1.0f) * r2;
    precise float inner = a + 0.6666667f;
    precise float u = 2.0f - r;
    precise float outer = (u * u * u) / 6.0f;
    return r < 1.0f ? inner : outer;
}

BCC_INLINE float reconBCCRadialBSpline(vec3 q)
{
    vec3 f = floor(q);
    ivec3 c = ivec3(f);
    precise float sw = 0.0f;
    precise float sv = 0.0f;
    for (int dz = -1; dz <= 2; ++dz) {
        int z = c.z + dz;
        // The first of c - 1 .. c + 2 with z's parity along x and y; the second is 2 further.
        int x0 = c.x - 1 + ((c.x - 1 - z) & 1);
        int y0 = c.y - 1 + ((c.y - 1 - z) & 1);
        for (int dy = 0; dy <= 2; dy += 2)
            for (int dx = 0; dx <= 2; dx += 2) {
                ivec3 p = ivec3(x0 + dx, y0 + dy, z);
                precise vec3 d = vec3(float(p.x), float(p.y), float(p.z)) - q;
                precise float r2 = dot3(d, d);
                bool inside = r2 < 4.0f;
                precise float w = iweight(radialBSplineWeight(inside ? r2 : 0.0f), 1.0f);
                precise float wv = w * fetchBCC(p);
                sw = sw + (inside ? w : 0.0f);
                sv = sv + (inside ? wv : 0.0f);
            }
    }
    precise float r = sv / sw;
    return r;
}

#endif
