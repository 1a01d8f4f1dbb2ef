// recon_box.h - the quintic 8-direction box spline on the BCC grid (beyond the paper; Entezari,
// Van De Ville and Moeller 2008): f(q) = sum_k c_k phi(q - k) over the lattice points k, phi the
// box spline on the four nearest-neighbour directions, each twice (engine/box_spline.hpp: C^2,
// degree 5, support the rhombic dodecahedron |x_i| + |x_j| < 4 half units), c_k the coefficients
// of the samples (engine/prefilter.hpp: interpolation for box-spline, quasi-interpolation for
// box-spline-qi). Shared by GLSL and C++.
//
// Evaluation, in piecewise-polynomial form (no recurrence at run time): phi is symmetric under the
// 48 signed permutations of the axes and the lattice too, so q is reflected about its nearest
// lattice point p into one wedge of the Voronoi cell, q - p = S r (S: three sign tests and three
// comparisons; r1 >= r2 >= r3 >= 0). Over that wedge exactly 32 lattice offsets d carry phi's
// support, and each term phi(r - d) is a single polynomial of degree 5 in r (one piece of phi, one
// signed permutation throughout): box_spline_tables.h, generated and checked against the
// recurrence by tools/box_spline_tables.cpp, holds the 32 polynomials and their gradients as
// straight-line Horner code, and the offsets d (data only; the sums are below). The sample of d is
// p + S d. Every term is evaluated (none is zero over the wedge), so no lane idles; the weights are
// non-negative and sum to one.
#ifndef BCCRAY_SHARED_RECON_BOX_H
#define BCCRAY_SHARED_RECON_BOX_H

#include "lattice.h"

// A pipeline of another scheme never calls the box spline (its scheme is a compile-time constant),
// so it is spared the parsing of the generated tables (120 KB; they doubled every module's compile
// time): the stubs at the end keep the dispatch in schemes.h compiling. The CPU has every scheme.
#if !defined(BCC_SCHEME) || ((BCC_SCHEME_BOX_MASK >> BCC_SCHEME) & 1) != 0
#include "box_spline_tables.h"

// q's frame: its nearest lattice point p, and q - p = S r with r sorted and non-negative (S: the
// axis order o, largest first, and the signs sg).
struct BoxFrame
{
    ivec3 p;
    ivec3 o;
    ivec3 sg;
    vec3 r;
};

BCC_INLINE BoxFrame boxFrame(vec3 q)
{
    // The nearest lattice point (as reconBCCNearest).
    vec3 pp = 2.0f * floor(q * 0.5f + vec3(0.5f, 0.5f, 0.5f));
    vec3 ps = 2.0f * floor(q * 0.5f) + vec3(1.0f, 1.0f, 1.0f);
    precise vec3 dp = q - pp;
    precise vec3 ds = q - ps;
    bool primary = dot3(dp, dp) <= dot3(ds, ds);
    vec3 rq = primary ? dp : ds;
    vec3 a = abs(rq);
    BoxFrame f;
    f.p = ivec3(primary ? pp : ps);
    f.sg = ivec3(rq.x < 0.0f ? -1 : 1, rq.y < 0.0f ? -1 : 1, rq.z < 0.0f ? -1 : 1);
    // The axis order of |q - p|, largest first (as reconBCCBarycentric).
    if (a.x >= a.y) {
        if (a.y >= a.z)
            f.o = ivec3(0, 1, 2);
        else if (a.x >= a.z)
            f.o = ivec3(0, 2, 1);
        else
            f.o = ivec3(2, 0, 1);
    } else {
        if (a.x >= a.z)
            f.o = ivec3(1, 0, 2);
        else if (a.y >= a.z)
            f.o = ivec3(1, 2, 0);
        else
            f.o = ivec3(2, 1, 0);
    }
    f.r = vec3(a[f.o.x], a[f.o.y], a[f.o.z]);
    return f;
}

// The lattice point p + S d: component m of the offset goes to axis o[m] with sign sg[o[m]].
BCC_INLINE ivec3 boxSamplePoint(BoxFrame f, ivec3 d)
{
    ivec3 k = f.p;
    k[f.o.x] = k[f.o.x] + f.sg[f.o.x] * d.x;
    k[f.o.y] = k[f.o.y] + f.sg[f.o.y] * d.y;
    k[f.o.z] = k[f.o.z] + f.sg[f.o.z] * d.z;
    return k;
}

// The polynomials' variable of r.
BCC_INLINE vec3 boxLocal(vec3 r)
{
    precise vec3 u = r - BCC_BOX_ORIGIN;
    return u;
}

// sum_t c_t phi(r - d_t), c_t the coefficient at p + S d_t, in the order of t (the fetch-bound
// variant: the mean of the 32).
#define BCC_BOX_X_VALUE(t, dx, dy, dz) \
    s = s + iweight(boxValue##t(u), 0.03125f) * fetchBCC(boxSamplePoint(f, ivec3(dx, dy, dz)));
BCC_INLINE float boxSum(BoxFrame f)
{
    vec3 u = boxLocal(f.r);
    precise float s = 0.0f;
    BCC_BOX_TERMS(BCC_BOX_X_VALUE)
    return s;
}
#undef BCC_BOX_X_VALUE

// sum_t c_t grad phi(r - d_t), in the wedge frame of r.
#define BCC_BOX_X_GRADIENT(t, dx, dy, dz) g = g + fetchBCC(boxSamplePoint(f, ivec3(dx, dy, dz))) * boxGradient##t(u);
BCC_INLINE vec3 boxGradientSum(BoxFrame f)
{
    vec3 u = boxLocal(f.r);
    precise vec3 g = vec3(0.0f, 0.0f, 0.0f);
    BCC_BOX_TERMS(BCC_BOX_X_GRADIENT)
    return g;
}
#undef BCC_BOX_X_GRADIENT

BCC_INLINE float reconBCCBoxSpline(vec3 q)
{
    return boxSum(boxFrame(q));
}

// The gradient of the reconstruction at q, per lattice unit (half units): the 32 coefficients
// times the terms' gradient polynomials, mapped back from the wedge frame (component m belongs to
// axis o[m], with sign sg[o[m]]).
BCC_INLINE vec3 gradBCCBoxSpline(vec3 q)
{
    BoxFrame f = boxFrame(q);
    vec3 g = boxGradientSum(f);
    vec3 lattice = vec3(0.0f, 0.0f, 0.0f);
    lattice[f.o.x] = float(f.sg[f.o.x]) * g.x;
    lattice[f.o.y] = float(f.sg[f.o.y]) * g.y;
    lattice[f.o.z] = float(f.sg[f.o.z]) * g.z;
    return lattice;
}
#else
BCC_INLINE float reconBCCBoxSpline(vec3 q)
{
    return q.x * 0.0f;
}

BCC_INLINE vec3 gradBCCBoxSpline(vec3 q)
{
    return q * 0.0f;
}
#endif

#endif
