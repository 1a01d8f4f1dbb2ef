// classify.h - transfer-function lookup, for post-classification (interpolate, then classify) and
// for the pre-classified samples that fetchVoxel() returns under pre-classification (classify
// the lattice samples, then interpolate colour and opacity). Shared by GLSL and C++. The including
// side supplies fetchTF() (raymarch_interface.h) and `P`.
#ifndef BCCRAY_SHARED_CLASSIFY_H
#define BCCRAY_SHARED_CLASSIFY_H

#include "raymarch_interface.h"

// The transfer-function table holds rgb and the step-corrected opacity, one block of
// P.tfDomain.z entries per refinement level; entries are linearly interpolated.
BCC_INLINE vec4 classify(float value, int level)
{
    float last = P.tfDomain.z - 1.0f;
    precise float x = (value - P.tfDomain.x) * P.tfDomain.y;
    x = clampOrLow(x, 0.0f, last); // NaN classifies as the first entry (no out-of-range read)
    float fx = min(floor(x), last - 1.0f);
    int i = int(fx) + level * int(P.tfDomain.z);
    precise float t = x - fx;
    vec4 lo = fetchTF(i);
    vec4 hi = fetchTF(i + 1);
    return vec4(lerpf(lo.x, hi.x, t), lerpf(lo.y, hi.y, t), lerpf(lo.z, hi.z, t), lerpf(lo.w, hi.w, t));
}

// Channel c of a pre-classified sample: 0..2 the colour weighted by opacity, 3 the opacity.
BCC_INLINE float classifiedChannel(float value, int c, int level)
{
    vec4 k = classify(value, level);
    if (c == 3)
        return k.w;
    precise float r = k[c] * k.w;
    return r;
}

#endif
