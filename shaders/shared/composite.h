// composite.h - what one sample adds to its ray: the normal (the gradient of the reconstruction,
// or the lattice gradients reconstructed), Blinn-Phong shading under a headlight, and the sample
// classified (post-classification, or the pre-classified channels reconstructed) and composited
// front to back. Shared by GLSL and C++; raymarch.h includes it, and the including side supplies
// the functions of raymarch_interface.h and the parameter block `P`.
#ifndef BCCRAY_SHARED_COMPOSITE_H
#define BCCRAY_SHARED_COMPOSITE_H

#include "raymarch_interface.h"
#include "classify.h"
#include "lattice.h"
#include "schemes.h"
struct March
{
    vec3 rgb;
    float alpha;
    uint samples;
};

// Gradient of the reconstruction at lattice coordinates q, in world units: the scheme's own where
// it has one (schemeGradientEnabled(), supplied by the including side: the box spline), else
// central differences one lattice unit apart (CC: one voxel; BCC: half a cube side, the spacing of
// its planes): from the scheme's joint form where it has one (schemeDifferencesEnabled()), else
// one loop over the six neighbours, so that a shader inlines the scheme once here.
BCC_INLINE vec3 gradientAt(vec3 q)
{
    if (latticeGradientsEnabled()) {
        // The gradient volume's components reconstructed like the value: the same positions and
        // weights, so that a shader's common-subexpression elimination fetches each texel once.
        vec3 g = vec3(0.0f, 0.0f, 0.0f);
        for (int c = 0; c < 3; ++c) {
            selectChannel(BCC_CHANNEL_GRADIENT + c, 0);
            g[c] = reconstructAt(q);
        }
        selectChannel(-1, 0);
        precise float lx = g.x * P.latticeScale.x;
        precise float ly = g.y * P.latticeScale.y;
        precise float lz = g.z * P.latticeScale.z;
        return vec3(lx, ly, lz);
    }
    if (schemeGradientEnabled()) {
        vec3 g = gradientScheme(activeScheme(), q);
        precise float sx = g.x * P.latticeScale.x;
        precise float sy = g.y * P.latticeScale.y;
        precise float sz = g.z * P.latticeScale.z;
        return vec3(sx, sy, sz);
    }
    if (schemeDifferencesEnabled()) {
        vec3 d = differencesScheme(activeScheme(), q);
        precise float dx = d.x * (0.5f * P.latticeScale.x);
        precise float dy = d.y * (0.5f * P.latticeScale.y);
        precise float dz = d.z * (0.5f * P.latticeScale.z);
        return vec3(dx, dy, dz);
    }
    float f[6];
    for (int i = 0; i < 6; ++i) {
        vec3 qi = q;
        qi[i >> 1] = qi[i >> 1] + ((i & 1) == 0 ? 1.0f : -1.0f);
        f[i] = reconstructAt(qi);
    }
    precise float gx = (f[0] - f[1]) * (0.5f * P.latticeScale.x);
    precise float gy = (f[2] - f[3]) * (0.5f * P.latticeScale.y);
    precise float gz = (f[4] - f[5]) * (0.5f * P.latticeScale.z);
    return vec3(gx, gy, gz);
}

// x^n for an integer n >= 0, by squaring (no pow(): its rounding differs between backends).
BCC_INLINE float powi(float x, int n)
{
    precise float r = 1.0f;
    precise float b = x;
    int e = n;
    while (e > 0) {
        if ((e & 1) != 0)
            r = r * b;
        b = b * b;
        e = e >> 1;
    }
    return r;
}

// Blinn-Phong under a headlight (light and viewer along -dir, so the half vector is the light
// direction): rgb*(ka + kd*|n.l|) + ks*|n.l|^shininess*specWeight. Where the gradient vanishes
// there is no normal and rgb is returned unshaded.
BCC_INLINE vec3 shade(vec3 rgb, float specWeight, vec3 grad, vec3 dir)
{
    float len2 = dot3(grad, grad);
    if (!(len2 > 0.0f) || !(len2 < 3.0e38f))
        return rgb;
    vec3 n = normalize3(grad);
    float ndl = min(abs(dot3(n, dir)), 1.0f);
    precise float diffuse = P.shading.x + P.shading.y * ndl;
    precise float spec = P.shading.z * powi(ndl, int(P.shading.w)) * specWeight;
    precise vec3 r = rgb * diffuse + vec3(spec, spec, spec);
    return r;
}

// Channel c (0..2: opacity-weighted colour, 3: opacity) of the pre-classified samples,
// reconstructed at q.
BCC_INLINE float reconstructChannel(vec3 q, int c, int level)
{
    selectChannel(c, level);
    float v = reconstructAt(q);
    selectChannel(-1, 0);
    return v;
}

// Composites the sample of value `value` at lattice coordinates q (a sample of refinement level
// `level`; the table and the pre-classified opacity are corrected for its step).
BCC_INLINE March composite(March m, float value, vec3 q, vec3 dir, int level)
{
    if (preclassEnabled()) {
        // Interpolated opacity-weighted colour and opacity (opacity first: no colour where it is
        // clear); one loop, so that a shader inlines the scheme once here.
        vec4 c = vec4(0.0f, 0.0f, 0.0f, 0.0f);
        for (int i = 0; i < 4; ++i) {
            int ch = (i + 3) & 3;
            c[ch] = reconstructChannel(q, ch, level);
            if (!(c.w > 0.0f))
                return m;
        }
        vec3 rgb = xyz(c);
        if (shadingEnabled())
            rgb = shade(rgb, c.w, gradientAt(q), dir);
        // Locals, so that `precise` (NoContraction) covers the multiply-adds: a driver that fuses
        // them would differ from the CPU.
        precise float w = 1.0f - m.alpha;
        precise vec3 rgbAcc = m.rgb + w * rgb;
        precise float alphaAcc = m.alpha + w * c.w;
        m.rgb = rgbAcc;
        m.alpha = alphaAcc;
        return m;
    }
    vec4 c = classify(value, level);
    if (!(c.w > 0.0f))
        return m;
    vec3 rgb = xyz(c);
    if (shadingEnabled())
        rgb = shade(rgb, 1.0f, gradientAt(q), dir);
    precise float wgt = (1.0f - m.alpha) * c.w;
    precise vec3 rgbAcc = m.rgb + wgt * rgb;
    precise float alphaAcc = m.alpha + wgt;
    m.rgb = rgbAcc;
    m.alpha = alphaAcc;
    return m;
}

#endif
