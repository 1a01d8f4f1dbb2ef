// raymarch.h - one ray per pixel: clip to the box, march the scheme's sample positions, refine
// adaptively, classify, and composite front to back. Shared by GLSL and C++; no include guard
// (see lattice.h).
//
// The including side supplies `int activeScheme()`, `bool adaptiveEnabled()` and `int stackAxis()`
// (constants in a shader, so unused paths compile out), `float sampleWorld(vec3)` (the scheme at a
// world position; the CPU side can substitute the analytic function for ground truth), `vec4 fetchTF(int)` and the parameter block `P`, and includes lattice.h, the recon_*.h headers and schemes.h first.
//
// Sample positions are fixed in space, independent of where a ray enters the box, so that a
// skipped stretch can resume on the same positions:
//  - free-step schemes sample at t = n*step along the normalised ray from its start (the eye, or
//    for a distant camera the point where the ray crosses a plane just in front of the volume),
//    every integer n;
//  - plane-locked schemes sample where the ray crosses the planes q_A = n*h of the stack along
//    axis A (h = 1 every plane, 1/2 with intermediate planes), with q_A set exactly.
// Adaptive refinement (P.sampling.x > 0): where two consecutive samples differ by more than the
// threshold, the interval between them is bisected, recursively to P.sampling.y levels; a sample at
// level L stands for a step of step/2^L and classifies with the table for that step.

struct RayResult
{
    vec4 color;    // rgb: composited over the background, a: accumulated opacity
    uint samples;  // reconstructions evaluated
};

struct March
{
    vec3 rgb;
    float alpha;
    uint samples;
};

BCC_INLINE vec3 xyz(vec4 v)
{
    return vec3(v.x, v.y, v.z);
}

// Post-classification: the transfer-function table holds rgb and the step-corrected opacity, one
// block of P.tfDomain.z entries per refinement level.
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

BCC_INLINE March composite(March m, float value, int level)
{
    vec4 c = classify(value, level);
    precise float wgt = (1.0f - m.alpha) * c.w;
    m.rgb = m.rgb + wgt * xyz(c);
    m.alpha = m.alpha + wgt;
    return m;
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

BCC_INLINE float sampleAt(vec3 eye, vec3 dir, float t)
{
    precise vec3 p = eye + t * dir;
    return sampleWorld(p);
}

// Composites the interval (ta, tb] whose end samples are va, vb: the sample vb, or, where the
// values differ by more than the threshold, the bisected halves in front-to-back order (an
// explicit stack: shaders have no recursion).
BCC_INLINE March refine(March m, vec3 eye, vec3 dir, float ta, float va, float tb, float vb)
{
    float thr = P.sampling.x;
    int maxDepth = int(P.sampling.y);
    float st0[BCC_MAX_REFINE_DEPTH + 1];
    float sv0[BCC_MAX_REFINE_DEPTH + 1];
    float st1[BCC_MAX_REFINE_DEPTH + 1];
    float sv1[BCC_MAX_REFINE_DEPTH + 1];
    int sd[BCC_MAX_REFINE_DEPTH + 1];
    st0[0] = ta;
    sv0[0] = va;
    st1[0] = tb;
    sv1[0] = vb;
    sd[0] = 0;
    int top = 1;
    while (top > 0 && m.alpha < P.boxMax.w) {
        top -= 1;
        float a = st0[top];
        float fa = sv0[top];
        float b = st1[top];
        float fb = sv1[top];
        int d = sd[top];
        if (d < maxDepth && abs(fb - fa) > thr) {
            precise float tm = (a + b) * 0.5f;
            float fm = sampleAt(eye, dir, tm);
            m.samples += 1u;
            st0[top] = tm; sv0[top] = fm; st1[top] = b; sv1[top] = fb; sd[top] = d + 1;
            top += 1;
            st0[top] = a; sv0[top] = fa; st1[top] = tm; sv1[top] = fm; sd[top] = d + 1;
            top += 1;
        } else {
            m = composite(m, fb, d);
        }
    }
    return m;
}

BCC_INLINE RayResult castRay(int px, int py)
{
    precise vec3 eye = xyz(P.eye) + (float(px) + 0.5f) * xyz(P.startDx) + (float(py) + 0.5f) * xyz(P.startDy);
    vec3 dir = pixelRay(px, py);
    vec2 sx = slab(eye.x, dir.x, P.boxMin.x, P.boxMax.x);
    vec2 sy = slab(eye.y, dir.y, P.boxMin.y, P.boxMax.y);
    vec2 sz = slab(eye.z, dir.z, P.boxMin.z, P.boxMax.z);
    float tNear = max(max(max(sx.x, sy.x), sz.x), 0.0f);
    float tFar = min(min(sx.y, sy.y), sz.y);
    float ert = P.boxMax.w;
    bool adaptive = adaptiveEnabled();
    bool planes = schemePlaneLocked(activeScheme());
    March m;
    m.rgb = vec3(0.0f, 0.0f, 0.0f);
    m.alpha = 0.0f;
    m.samples = 0u;

    // Sample k of the ray is n = nFirst + k*nDir on the scheme's position lattice.
    float nFirst = 0.0f;
    float nDir = 1.0f;
    float count = 0.0f;
    int axis = stackAxis();
    float h = P.sampling.z;
    float qEye = 0.0f;
    float dq = 0.0f;
    if (tNear <= tFar) {
        if (planes) {
            // Lattice coordinate along the stack axis: q_A(t) = qEye + t*dq.
            qEye = (eye[axis] - P.latticeOrigin[axis]) * P.latticeScale[axis];
            dq = dir[axis] * P.latticeScale[axis];
            if (dq != 0.0f) {
                precise float qa = qEye + tNear * dq;
                precise float qb = qEye + tFar * dq;
                nDir = dq > 0.0f ? 1.0f : -1.0f;
                float lo = ceil(min(qa, qb) / h);
                float hi = floor(max(qa, qb) / h);
                nFirst = dq > 0.0f ? lo : hi;
                count = hi - lo + 1.0f;
            }
        } else {
            float dt = P.boxMin.w;
            nFirst = ceil(tNear / dt);
            count = floor(tFar / dt) - nFirst + 1.0f;
        }
    }
    int steps = int(clamp(count, 0.0f, float(P.image.z)));
    float tPrev = 0.0f;
    float vPrev = 0.0f;
    for (int k = 0; k < steps; ++k) {
        precise float n = nFirst + float(k) * nDir;
        float t;
        float value;
        if (planes) {
            precise float qa = n * h;
            t = (qa - qEye) / dq;
            precise vec3 p = eye + t * dir;
            vec3 q = worldToLattice(p);
            q[axis] = qa;
            value = reconstructScheme(activeScheme(), q);
        } else {
            t = n * P.boxMin.w;
            value = sampleAt(eye, dir, t);
        }
        m.samples += 1u;
        if (adaptive && k > 0)
            m = refine(m, eye, dir, tPrev, vPrev, t, value);
        else
            m = composite(m, value, 0);
        if (m.alpha >= ert)
            break;
        tPrev = t;
        vPrev = value;
    }
    precise vec3 rgb = m.rgb + (1.0f - m.alpha) * xyz(P.background);
    RayResult res;
    res.color = vec4(rgb.x, rgb.y, rgb.z, m.alpha);
    res.samples = m.samples;
    return res;
}
