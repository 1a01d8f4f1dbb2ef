// recon_cc.h - reconstruction on the Cartesian cubic grid. Input: lattice coordinates q
// (CC voxels, see lattice.h). Shared by GLSL and C++.
#ifndef BCCRAY_SHARED_RECON_CC_H
#define BCCRAY_SHARED_RECON_CC_H

#include "lattice.h"

// Nearest neighbour: the sample whose Voronoi cell (a cube) holds q; ties round up.
BCC_INLINE float reconCCNearest(vec3 q)
{
    return fetchCC(ivec3(floor(q + vec3(0.5f, 0.5f, 0.5f))));
}

// Trilinear: the tensor product of three linear interpolations, x first, then y, then z. The
// corners' clamped coordinates and row offsets are computed once per axis (what fetchCC computes
// per corner: the same indices), and each plane's four corners come from one fetchQuad.
BCC_INLINE float reconCCTrilinear(vec3 q)
{
    vec3 f = floor(q);
    ivec3 c = ivec3(f);
    precise vec3 t = q - f;
    int x0 = clamp(c.x, 0, P.lattice.x - 1);
    int x1 = clamp(c.x + 1, 0, P.lattice.x - 1);
    int y0 = clamp(c.y, 0, P.lattice.y - 1);
    int y1 = clamp(c.y + 1, 0, P.lattice.y - 1);
    ivec3 o = storedOrigin();
    ivec2 n = storedRows();
    int z0 = clamp(c.z, 0, P.lattice.z - 1) - o.z;
    int z1 = clamp(c.z + 1, 0, P.lattice.z - 1) - o.z;
    int dx = x1 - x0;
    int dy = (y1 - y0) * n.x;
    vec4 a = fetchQuad((z0 * n.y + y0 - o.y) * n.x + x0 - o.x, dx, dy);
    vec4 b = fetchQuad((z1 * n.y + y0 - o.y) * n.x + x0 - o.x, dx, dy);
    return itrilerp(a.x, a.y, a.z, a.w, b.x, b.y, b.z, b.w, t);
}

// The central differences of the trilinear reconstruction one voxel apart around q, per axis
// f(q + e_i) - f(q - e_i), where each f is what reconCCTrilinear gives at q +- e_i (q's coordinate
// plus or minus 1.0, rounded) with the same corners, fractions and order of operations; but the
// six are computed together: their cubes share rows and planes with the cube around q, so that
// they read 10 quads besides its two (12 one by one) and take 32 linear interpolations (42), with
// the indices worked out once. Where q +- 1 rounds onto the next integer, because the sum enters a
// wider binade (q the float just below 1, 2, 4, 8, ... for plus; just below 0, -1, -3, -7, ... for
// minus), the neighbour's fraction is 0 and its cube starts a row or plane further: the rows it
// needs are then the value's (minus), or one row of which the fraction 0 takes all (plus; the same
// result unless a sample in the row beyond it is not finite, which six reconstructions turn into
// NaN).
BCC_INLINE vec3 ccTrilinearDifferences(vec3 q)
{
    vec3 f = floor(q);
    ivec3 c = ivec3(f);
    precise vec3 t = q - f;
    vec3 qp = vec3(q.x + 1.0f, q.y + 1.0f, q.z + 1.0f);
    vec3 qm = vec3(q.x - 1.0f, q.y - 1.0f, q.z - 1.0f);
    vec3 fp = floor(qp);
    vec3 fm = floor(qm);
    precise vec3 tp = qp - fp;
    precise vec3 tm = qm - fm;
    ivec3 o = storedOrigin();
    ivec2 n = storedRows();
    // Clamped coordinates: x0, x1; y0 - 1 .. y1 + 1; z0 - 1 .. z1 + 1 less the stored origin (as
    // reconCCTrilinear keeps them). The columns of +-x come from q.x +- 1 itself.
    ivec2 X = ivec2(clamp(c.x, 0, P.lattice.x - 1), clamp(c.x + 1, 0, P.lattice.x - 1));
    ivec4 Y = ivec4(clamp(c.y - 1, 0, P.lattice.y - 1), clamp(c.y, 0, P.lattice.y - 1),
                    clamp(c.y + 1, 0, P.lattice.y - 1), clamp(c.y + 2, 0, P.lattice.y - 1));
    ivec4 Z = ivec4(clamp(c.z - 1, 0, P.lattice.z - 1) - o.z, clamp(c.z, 0, P.lattice.z - 1) - o.z,
                    clamp(c.z + 1, 0, P.lattice.z - 1) - o.z, clamp(c.z + 2, 0, P.lattice.z - 1) - o.z);
    int dx = X.y - X.x;
    int dy = (Y.z - Y.y) * n.x;
    // The value's quads (rows y0, y1 at columns x0, x1) in planes z0 and z1: what reconCCTrilinear
    // reads at q.
    vec4 a = fetchQuad((Z.y * n.y + Y.y - o.y) * n.x + X.x - o.x, dx, dy);
    vec4 b = fetchQuad((Z.z * n.y + Y.y - o.y) * n.x + X.x - o.x, dx, dy);
    // Its rows linear along x, then its planes along y.
    precise float a0 = ilerp(a.x, a.y, t.x);
    precise float a1 = ilerp(a.z, a.w, t.x);
    precise float b0 = ilerp(b.x, b.y, t.x);
    precise float b1 = ilerp(b.z, b.w, t.x);
    precise float ya = ilerp(a0, a1, t.y);
    precise float yb = ilerp(b0, b1, t.y);
    // +-x: the same rows at columns x0 - 1, x0 and x1, x1 + 1.
    int xm0 = clamp(int(fm.x), 0, P.lattice.x - 1);
    int xm1 = clamp(int(fm.x) + 1, 0, P.lattice.x - 1);
    int xp0 = clamp(int(fp.x), 0, P.lattice.x - 1);
    int xp1 = clamp(int(fp.x) + 1, 0, P.lattice.x - 1);
    vec4 am = fetchQuad((Z.y * n.y + Y.y - o.y) * n.x + xm0 - o.x, xm1 - xm0, dy);
    vec4 bm = fetchQuad((Z.z * n.y + Y.y - o.y) * n.x + xm0 - o.x, xm1 - xm0, dy);
    vec4 ap = fetchQuad((Z.y * n.y + Y.y - o.y) * n.x + xp0 - o.x, xp1 - xp0, dy);
    vec4 bp = fetchQuad((Z.z * n.y + Y.y - o.y) * n.x + xp0 - o.x, xp1 - xp0, dy);
    float fxm = itrilerp(am.x, am.y, am.z, am.w, bm.x, bm.y, bm.z, bm.w, vec3(tm.x, t.y, t.z));
    float fxp = itrilerp(ap.x, ap.y, ap.z, ap.w, bp.x, bp.y, bp.z, bp.w, vec3(tp.x, t.y, t.z));
    // +-y: rows y0 - 1, y0 and y1, y1 + 1 (the value's y0 and y1 with one new row each).
    vec4 ayp = fetchQuad((Z.y * n.y + Y.z - o.y) * n.x + X.x - o.x, dx, (Y.w - Y.z) * n.x);
    vec4 byp = fetchQuad((Z.z * n.y + Y.z - o.y) * n.x + X.x - o.x, dx, (Y.w - Y.z) * n.x);
    vec4 aym = fetchQuad((Z.y * n.y + Y.x - o.y) * n.x + X.x - o.x, dx, (Y.y - Y.x) * n.x);
    vec4 bym = fetchQuad((Z.z * n.y + Y.x - o.y) * n.x + X.x - o.x, dx, (Y.y - Y.x) * n.x);
    precise float a2 = ilerp(ayp.z, ayp.w, t.x);
    precise float b2 = ilerp(byp.z, byp.w, t.x);
    precise float aM = ilerp(aym.x, aym.y, t.x);
    precise float bM = ilerp(bym.x, bym.y, t.x);
    bool rowAbove = fp.y == f.y + 1.0f;
    precise float yap = ilerp(rowAbove ? a1 : a2, a2, tp.y);
    precise float ybp = ilerp(rowAbove ? b1 : b2, b2, tp.y);
    bool rowBelow = fm.y == f.y - 1.0f;
    precise float yam = ilerp(rowBelow ? aM : a0, rowBelow ? a0 : a1, tm.y);
    precise float ybm = ilerp(rowBelow ? bM : b0, rowBelow ? b0 : b1, tm.y);
    precise float fyp = ilerp(yap, ybp, t.z);
    precise float fym = ilerp(yam, ybm, t.z);
    // +-z: planes z0 - 1, z0 and z1, z1 + 1 (the value's planes with one new plane each).
    vec4 cm = fetchQuad((Z.x * n.y + Y.y - o.y) * n.x + X.x - o.x, dx, dy);
    vec4 cp = fetchQuad((Z.w * n.y + Y.y - o.y) * n.x + X.x - o.x, dx, dy);
    float ym = ibilerp(cm.x, cm.y, cm.z, cm.w, t.x, t.y);
    float yp = ibilerp(cp.x, cp.y, cp.z, cp.w, t.x, t.y);
    bool planeBelow = fm.z == f.z - 1.0f;
    precise float fzm = ilerp(planeBelow ? ym : ya, planeBelow ? ya : yb, tm.z);
    precise float fzp = ilerp(fp.z == f.z + 1.0f ? yb : yp, yp, tp.z);
    precise float gx = fxp - fxm;
    precise float gy = fyp - fym;
    precise float gz = fzp - fzm;
    return vec3(gx, gy, gz);
}

// Bilinear interpolation in slice m of the stack along `axis`, at in-plane coordinates (qb, qc)
// of the next two axes in cyclic order.
BCC_INLINE float ccSliceBilinear(int axis, int m, float qb, float qc)
{
    float fb = floor(qb);
    float fc = floor(qc);
    int ib = int(fb);
    int ic = int(fc);
    precise float tb = qb - fb;
    precise float tc = qc - fc;
    float v00 = fetchCC(unpermute(axis, m, ib, ic));
    float v10 = fetchCC(unpermute(axis, m, ib + 1, ic));
    float v01 = fetchCC(unpermute(axis, m, ib, ic + 1));
    float v11 = fetchCC(unpermute(axis, m, ib + 1, ic + 1));
    return ibilerp(v00, v10, v01, v11, tb, tc);
}

// Slices of the stack along `axis` (paper section 3.1): bilinear in the two slices around q,
// linear between them. On a slice it is bilinear in that slice alone (what plane-locked rays
// sample); between slices it is trilinear interpolation with the axes in another order (what
// intermediate planes and adaptive refinement sample).
BCC_INLINE float reconCCSlices(vec3 q, int axis)
{
    int b = axis == 2 ? 0 : axis + 1;
    int c = axis == 0 ? 2 : axis - 1;
    float fw = floor(q[axis]);
    int m = int(fw);
    precise float tw = q[axis] - fw;
    float s0 = ccSliceBilinear(axis, m, q[b], q[c]);
    if (tw == 0.0f)
        return s0;
    float s1 = ccSliceBilinear(axis, m + 1, q[b], q[c]);
    precise float r = ilerp(s0, s1, tw);
    return r;
}

// --- cubic schemes (beyond the paper): 4 x 4 x 4 = 64 samples, floor(q) - 1 .. floor(q) + 2 ---
// Both are tensor products of a 1D cubic with weights w0..w3 for the samples at floor(q) - 1 ..
// floor(q) + 2 along each axis, summed x first, then y, then z, in a fixed order.

// Catmull-Rom (Keys' cubic, a = -1/2) weights at t in [0, 1): interpolating (t = 0 gives
// (0, 1, 0, 0) exactly), reproduces polynomials of degree 2 (third order). w0 and w3 are <= 0;
// the sum of |w| is 1 + t - t^2 <= 5/4 per axis, so at most 125/64 in 3D (engine/macrocells.cpp).
BCC_INLINE vec4 catmullRomWeights(float t)
{
    precise float t2 = t * t;
    precise float t3 = t2 * t;
    precise float w0 = ((2.0f * t2 - t3) - t) * 0.5f;
    precise float w1 = ((3.0f * t3 - 5.0f * t2) + 2.0f) * 0.5f;
    precise float w2 = ((4.0f * t2 - 3.0f * t3) + t) * 0.5f;
    precise float w3 = (t3 - t2) * 0.5f;
    return vec4(w0, w1, w2, w3);
}

// Uniform cubic B-spline weights at t in [0, 1) (all >= 0, summing to 1; fourth order on
// prefiltered coefficients).
BCC_INLINE vec4 bsplineWeights(float t)
{
    precise float t2 = t * t;
    precise float t3 = t2 * t;
    precise float u = 1.0f - t;
    precise float w0 = (u * u * u) / 6.0f;
    precise float w1 = ((3.0f * t3 - 6.0f * t2) + 4.0f) / 6.0f;
    precise float w2 = (((3.0f * t2 - 3.0f * t3) + 3.0f * t) + 1.0f) / 6.0f;
    precise float w3 = t3 / 6.0f;
    return vec4(w0, w1, w2, w3);
}

// Whole-sample mirror of an index into 0..n-1 (i < 0: -i; i > n-1: 2(n-1) - i), then clamped for
// points far outside: the boundary condition the B-spline prefilter assumes
// (engine/prefilter.hpp), so that the spline interpolates the samples up to the border.
BCC_INLINE int mirrorIndex1(int i, int n)
{
    int m = i < 0 ? -i : i;
    m = m > n - 1 ? 2 * (n - 1) - m : m;
    return clamp(m, 0, n - 1);
}

BCC_INLINE float fetchCCMirror(ivec3 c)
{
    return fetchCC(ivec3(mirrorIndex1(c.x, P.lattice.x), mirrorIndex1(c.y, P.lattice.y), mirrorIndex1(c.z, P.lattice.z)));
}

// The tensor-product sum of the 64 samples around floor(q) with per-axis weights wx, wy, wz:
// sum_k wz[k] * (sum_j wy[j] * (sum_i wx[i] * f)), each inner sum from i = 0 up. `mirror` selects
// fetchCCMirror (B-spline coefficients) instead of fetchCC's clamp (Catmull-Rom).
BCC_INLINE float ccTensorCubic(ivec3 c, vec4 wx, vec4 wy, vec4 wz, bool mirror)
{
    precise float acc = 0.0f;
    for (int k = 0; k < 4; ++k) {
        precise float plane = 0.0f;
        for (int j = 0; j < 4; ++j) {
            precise float row = 0.0f;
            for (int i = 0; i < 4; ++i) {
                ivec3 p = c + ivec3(i - 1, j - 1, k - 1);
                float v = mirror ? fetchCCMirror(p) : fetchCC(p);
                row = row + iweight(wx[i], 0.25f) * v;
            }
            plane = plane + iweight(wy[j], 0.25f) * row;
        }
        acc = acc + iweight(wz[k], 0.25f) * plane;
    }
    return acc;
}

// Tensor-product Catmull-Rom: interpolating, C1, third order (errors O(T^3)); constant extension
// at the border (fetchCC). Negative weights: a value may leave the range of its 64 samples.
BCC_INLINE float reconCCCatmullRom(vec3 q)
{
    vec3 f = floor(q);
    precise vec3 t = q - f;
    return ccTensorCubic(ivec3(f), catmullRomWeights(t.x), catmullRomWeights(t.y), catmullRomWeights(t.z), false);
}

// Tensor-product cubic B-spline on the coefficient volume (the samples prefiltered once on the
// CPU, engine/prefilter.hpp: cubic B-spline interpolation, mirror boundary): C2, fourth order,
// interpolates the original samples. On raw samples it is the (smoothing) B-spline approximation.
BCC_INLINE float reconCCBSpline(vec3 q)
{
    vec3 f = floor(q);
    precise vec3 t = q - f;
    return ccTensorCubic(ivec3(f), bsplineWeights(t.x), bsplineWeights(t.y), bsplineWeights(t.z), true);
}

#endif
