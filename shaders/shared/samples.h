// samples.h - a pixel's ray and its sample positions: where the ray starts, its interval in the
// rendered box, the stepping rule of the scheme (free-step or plane-locked, raymarch.h has the
// rule), the index of the first sample at or after t, and sample k's t and lattice coordinates.
// Shared by GLSL and C++; the including side supplies the functions of raymarch_interface.h and
// `P`. raymarch.h marches the samples; skipping.h checks the samples a leap would leave out.
#ifndef BCCRAY_SHARED_SAMPLES_H
#define BCCRAY_SHARED_SAMPLES_H

#include "raymarch_interface.h"
#include "lattice.h"
#include "schemes.h"

// Parametric interval [enter, leave] of the ray o + t*d inside lo <= x <= hi on one axis. A zero
// direction component is either always inside or never (no 0 * inf).
BCC_INLINE vec2 slab(float o, float d, float lo, float hi)
{
    if (d == 0.0f)
        return (o >= lo && o <= hi) ? vec2(-3.0e38f, 3.0e38f) : vec2(3.0e38f, -3.0e38f);
    precise float t0 = (lo - o) / d;
    precise float t1 = (hi - o) / d;
    return vec2(min(t0, t1), max(t0, t1));
}

BCC_INLINE vec3 pixelRay(int px, int py)
{
    precise vec3 d = xyz(P.rayOrigin) + (float(px) + 0.5f) * xyz(P.rayDx) + (float(py) + 0.5f) * xyz(P.rayDy);
    return normalize3(d);
}

// A pixel's ray: where it starts, its normalised direction, and the interval [tNear, tFar] of t
// where start + t*dir is inside the rendered box (empty where tNear > tFar).
struct Ray
{
    vec3 eye;
    vec3 dir;
    float tNear;
    float tFar;
};

BCC_INLINE Ray rayOfPixel(int px, int py)
{
    precise vec3 eye = xyz(P.eye) + (float(px) + 0.5f) * xyz(P.startDx) + (float(py) + 0.5f) * xyz(P.startDy);
    vec3 dir = pixelRay(px, py);
    vec2 sx = slab(eye.x, dir.x, P.boxMin.x, P.boxMax.x);
    vec2 sy = slab(eye.y, dir.y, P.boxMin.y, P.boxMax.y);
    vec2 sz = slab(eye.z, dir.z, P.boxMin.z, P.boxMax.z);
    Ray r;
    r.eye = eye;
    r.dir = dir;
    r.tNear = max(max(max(sx.x, sy.x), sz.x), 0.0f);
    r.tFar = min(min(sx.y, sy.y), sz.y);
    return r;
}

// The stepping rule: sample k of the ray (k = 0..steps-1) is n = nFirst + k*nDir on the scheme's
// position lattice (raymarch.h, at the top): free-step at t = (n + jit)*step; plane-locked where
// the lattice coordinate along the stack axis, q_A(t) = qEye + t*dq, crosses n*h.
struct Positions
{
    bool planes;
    int axis;
    float h;
    float qEye;
    float dq;
    float nFirst;
    float nDir;
    float jit;
    int steps; // at most P.image.z
};

BCC_INLINE Positions samplePositions(Ray r, float jit)
{
    bool planes = schemePlaneLocked(activeScheme());
    float nFirst = 0.0f;
    float nDir = 1.0f;
    // count, lo and hi are precise like the sample positions computed from them (no multiply-add
    // among them: that keeps the shader's NoContraction decorations, not a result).
    precise float count = 0.0f;
    int axis = stackAxis();
    float h = P.sampling.z;
    float qEye = 0.0f;
    float dq = 0.0f;
    if (r.tNear <= r.tFar) {
        if (planes) {
            qEye = (r.eye[axis] - P.latticeOrigin[axis]) * P.latticeScale[axis];
            dq = r.dir[axis] * P.latticeScale[axis];
            if (dq != 0.0f) {
                precise float qa = qEye + r.tNear * dq;
                precise float qb = qEye + r.tFar * dq;
                nDir = dq > 0.0f ? 1.0f : -1.0f;
                precise float lo = ceil(min(qa, qb) / h);
                precise float hi = floor(max(qa, qb) / h);
                nFirst = dq > 0.0f ? lo : hi;
                count = hi - lo + 1.0f;
            }
        } else {
            float dt = P.boxMin.w;
            precise float n0 = r.tNear / dt - jit;
            precise float n1 = r.tFar / dt - jit;
            nFirst = ceil(n0);
            count = floor(n1) - nFirst + 1.0f;
        }
    }
    Positions s;
    s.planes = planes;
    s.axis = axis;
    s.h = h;
    s.qEye = qEye;
    s.dq = dq;
    s.nFirst = nFirst;
    s.nDir = nDir;
    s.jit = jit;
    s.steps = int(clamp(count, 0.0f, float(P.image.z)));
    return s;
}

// The index of the first sample at or after t (free-step: t = (nFirst + k + jit)*step;
// plane-locked: q_A(t) crosses n*h, n = nFirst + k*sign(dq)), as a float and unbounded;
// sampleIndexAt: at most steps.
BCC_INLINE float sampleIndexOf(Positions s, float t)
{
    float k;
    if (s.planes) {
        precise float qa = s.qEye + t * s.dq;
        k = s.dq > 0.0f ? ceil(qa / s.h) - s.nFirst : s.nFirst - floor(qa / s.h);
    } else {
        precise float n = t / P.boxMin.w - s.jit;
        k = ceil(n) - s.nFirst;
    }
    return k;
}

BCC_INLINE int sampleIndexAt(Positions s, float t)
{
    return int(min(sampleIndexOf(s, t), float(s.steps)));
}

// Where sample k of the ray lies: its t (sampleOf takes it from here).
BCC_INLINE float sampleT(Positions s, int k)
{
    precise float n = s.nFirst + float(k) * s.nDir;
    if (s.planes) {
        precise float qa = n * s.h;
        float t = (qa - s.qEye) / s.dq;
        return t;
    }
    precise float tj = (n + s.jit) * P.boxMin.w;
    return tj;
}


// The lattice coordinates at which sample k is reconstructed, bit for bit as sampleOf computes
// them (free-step: latticeAt of the sample's t; plane-locked: q_A set exactly). Along the ray
// they change monotonically on each axis (every operation rounds monotonically), so the samples
// k0..k1 lie in the box their first and last span (skipping.h: a leap's check).
BCC_INLINE vec3 sampleLattice(Ray r, Positions s, int k)
{
    precise float n = s.nFirst + float(k) * s.nDir;
    if (s.planes) {
        precise float qa = n * s.h;
        float t = (qa - s.qEye) / s.dq;
        precise vec3 p = r.eye + t * r.dir;
        vec3 q = worldToLattice(p);
        q[s.axis] = qa;
        return q;
    }
    precise float tj = (n + s.jit) * P.boxMin.w;
    return latticeAt(r.eye, r.dir, tj);
}

#endif
