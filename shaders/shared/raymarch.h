// raymarch.h - one ray per pixel: clip to the box, march a fixed step lattice, classify, and
// composite front to back. Shared by GLSL and C++; no include guard (see lattice.h).
//
// The including side supplies `float sampleVolume(vec3 worldPos)` (the pipeline's scheme),
// `vec4 fetchTF(int entry)` and the parameter block `P`.
//
// Samples lie at t = n*step along the normalised ray from the eye, for every integer n with
// t inside the clipped interval: the step lattice is fixed in space, independent of where the ray
// enters the box, so a skipped stretch can later resume on the same lattice.

struct RayResult
{
    vec4 color;    // rgb: composited over the background, a: accumulated opacity
    uint samples;  // reconstructions evaluated
};

BCC_INLINE vec3 xyz(vec4 v)
{
    return vec3(v.x, v.y, v.z);
}

// Post-classification: the transfer-function table holds rgb and the step-corrected opacity.
BCC_INLINE vec4 classify(float value)
{
    float last = P.tfDomain.z - 1.0f;
    precise float x = (value - P.tfDomain.x) * P.tfDomain.y;
    x = clamp(x, 0.0f, last);
    float fx = min(floor(x), last - 1.0f);
    int i = int(fx);
    precise float t = x - fx;
    vec4 lo = fetchTF(i);
    vec4 hi = fetchTF(i + 1);
    return vec4(lerpf(lo.x, hi.x, t), lerpf(lo.y, hi.y, t), lerpf(lo.z, hi.z, t), lerpf(lo.w, hi.w, t));
}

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

BCC_INLINE RayResult castRay(int px, int py)
{
    RayResult res;
    res.samples = 0u;
    vec3 eye = xyz(P.eye);
    vec3 dir = pixelRay(px, py);
    vec2 sx = slab(eye.x, dir.x, P.boxMin.x, P.boxMax.x);
    vec2 sy = slab(eye.y, dir.y, P.boxMin.y, P.boxMax.y);
    vec2 sz = slab(eye.z, dir.z, P.boxMin.z, P.boxMax.z);
    float tNear = max(max(max(sx.x, sy.x), sz.x), 0.0f);
    float tFar = min(min(sx.y, sy.y), sz.y);
    float dt = P.boxMin.w;
    float ert = P.boxMax.w;
    precise vec3 acc = vec3(0.0f, 0.0f, 0.0f);
    precise float alpha = 0.0f;
    if (tNear <= tFar)
    {
        float nFirst = ceil(tNear / dt);
        float nLast = floor(tFar / dt);
        float steps = min(nLast - nFirst + 1.0f, float(P.image.z));
        int count = int(max(steps, 0.0f));
        for (int k = 0; k < count; ++k)
        {
            precise float t = (nFirst + float(k)) * dt;
            precise vec3 p = eye + t * dir;
            float value = sampleVolume(p);
            res.samples += 1u;
            vec4 c = classify(value);
            precise float wgt = (1.0f - alpha) * c.w;
            acc = acc + wgt * xyz(c);
            alpha = alpha + wgt;
            if (alpha >= ert)
                break;
        }
    }
    precise vec3 rgb = acc + (1.0f - alpha) * xyz(P.background);
    res.color = vec4(rgb.x, rgb.y, rgb.z, alpha);
    return res;
}
