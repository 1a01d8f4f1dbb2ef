// raymarch.h - one ray per pixel: clip to the box, march the scheme's sample positions, and
// composite front to back (dvr, with adaptive refinement, shading and pre- or post-classification),
// take the maximum (mip), or find the first isosurface crossing (iso). Shared by GLSL and C++; no
// include guard (see lattice.h).
//
// The including side supplies `int activeScheme()`, `bool adaptiveEnabled()`, `int stackAxis()`,
// `int renderMode()`, `bool shadingEnabled()`, `bool preclassEnabled()`, `bool jitterEnabled()`,
// `bool skippingEnabled()` (constants in a shader, so unused paths compile out), `float
// cellInfo(int)` (the macrocell table, engine/macrocells.hpp), `float sampleWorld(vec3)` (the scheme at a
// world position; the CPU side can substitute the analytic function for ground truth),
// `float reconstructAt(vec3)` (the same at lattice coordinates), `void selectChannel(int, int)`
// (what fetchVoxel() returns: the value for channel -1, else channel c of the pre-classified,
// opacity-weighted sample at a refinement level; see classify.h), `vec4 fetchTF(int)` and the
// parameter block `P`, and includes classify.h, lattice.h, the recon_*.h headers and schemes.h first.
//
// Sample positions are fixed in space, independent of where a ray enters the box, so that a
// skipped stretch can resume on the same positions:
//  - free-step schemes sample at t = (n + j)*step along the normalised ray from its start (the eye,
//    or for a distant camera the point where the ray crosses a plane just in front of the volume),
//    every integer n; j = 0, or with jitter a per-pixel pseudo-random fraction in [0, 1);
//  - plane-locked schemes sample where the ray crosses the planes q_A = n*h of the stack along
//    axis A (h = 1 every plane, 1/2 with intermediate planes), with q_A set exactly.
// Adaptive refinement (P.sampling.x > 0): where two consecutive samples differ by more than the
// threshold, the interval between them is bisected, recursively to P.sampling.y levels; a sample at
// level L stands for a step of step/2^L and classifies with the table for that step.
// Shading (Blinn-Phong, headlight): the normal is the gradient of the same reconstruction by
// central differences one lattice unit apart on each axis; lighting is two-sided.
// Empty-space skipping (P.macro.w > 0): samples are marched in segments; after a segment, if the
// macrocell of its last sample is one the ray may skip, the ray leaps along the run of such cells
// (a DDA over the cell grid) and resumes on the same sample positions, one sample before the first
// one past the run (two where a sample also opens an interval: adaptive refinement and iso, which
// evaluate that one without compositing it); the next segment ends at the first sample in the next
// skippable run. The samples left out lie in skipped cells, where they contribute nothing: the
// image is unchanged.

struct RayResult
{
    vec4 color;    // rgb: composited over the background, a: accumulated opacity
    uint samples;  // sample positions evaluated along the ray (gradients and pre-classified
                   // channels are extra reconstructions at those positions)
    uint leapt;    // macrocells the ray leapt over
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

// Lattice coordinates of the point at t on the ray.
BCC_INLINE vec3 latticeAt(vec3 eye, vec3 dir, float t)
{
    precise vec3 p = eye + t * dir;
    return worldToLattice(p);
}

// Gradient of the reconstruction at lattice coordinates q, in world units: the scheme's own where
// it has one (schemeGradientEnabled(), supplied by the including side: the box spline), else
// central differences one lattice unit apart (CC: one voxel; BCC: half a cube side, the spacing of
// its planes). One loop over the six neighbours, so that a shader inlines the scheme once here.
BCC_INLINE vec3 gradientAt(vec3 q)
{
    if (schemeGradientEnabled()) {
        vec3 g = gradientScheme(activeScheme(), q);
        precise float sx = g.x * P.latticeScale.x;
        precise float sy = g.y * P.latticeScale.y;
        precise float sz = g.z * P.latticeScale.z;
        return vec3(sx, sy, sz);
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

// Per-pixel pseudo-random fraction in [0, 1) for jittered ray starts (an integer hash of the pixel
// and the seed: the same bits on every backend).
BCC_INLINE float jitterFraction(int px, int py)
{
    uint h = uint(P.jitter.y) ^ (uint(px) * 0x9E3779B1u) ^ (uint(py) * 0x85EBCA77u);
    h = h ^ (h >> 16u);
    h = h * 0x7FEB352Du;
    h = h ^ (h >> 15u);
    h = h * 0x846CA68Bu;
    h = h ^ (h >> 16u);
    return float(h >> 8u) * (1.0f / 16777216.0f);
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

// Composites the interval (ta, tb] whose end samples are va, vb (vb at lattice coordinates qb):
// the sample vb, or, where the values differ by more than the threshold and fewer than maxDepth
// bisections were made, the bisected halves in front-to-back order (an explicit stack: shaders
// have no recursion).
BCC_INLINE March refine(March m, vec3 eye, vec3 dir, float ta, float va, float tb, float vb, vec3 qb, int maxDepth)
{
    float thr = P.sampling.x;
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
            vec3 q = qb;
            if (b != tb && (shadingEnabled() || preclassEnabled()))
                q = latticeAt(eye, dir, b);
            m = composite(m, fb, q, dir, d);
        }
    }
    return m;
}

// The first crossing of the isovalue in (ta, tb], whose end samples are on either side of it:
// bisection, then the secant in the last interval. Returns (t, samples evaluated).
BCC_INLINE vec2 refineIso(vec3 eye, vec3 dir, float ta, float sa, float tb, float sb)
{
    float iso = P.surface.x;
    float a = ta;
    float fa = sa;
    float b = tb;
    float fb = sb;
    for (int i = 0; i < BCC_ISO_BISECTIONS; ++i) {
        precise float tm = (a + b) * 0.5f;
        precise float fm = sampleAt(eye, dir, tm) - iso;
        if ((fm < 0.0f) == (fa < 0.0f)) {
            a = tm;
            fa = fm;
        } else {
            b = tm;
            fb = fm;
        }
    }
    precise float t = a + (b - a) * (fa / (fa - fb));
    return vec2(clamp(t, a, b), float(BCC_ISO_BISECTIONS));
}

// The macrocell holding lattice coordinates q (the outer cells of an axis extend beyond it).
BCC_INLINE ivec3 cellOf(vec3 q)
{
    float b = float(P.macro.w);
    return ivec3(clamp(int(floor(q.x / b)), 0, P.macro.x - 1), clamp(int(floor(q.y / b)), 0, P.macro.y - 1),
                 clamp(int(floor(q.z / b)), 0, P.macro.z - 1));
}

BCC_INLINE float cellAt(ivec3 c)
{
    return cellInfo((c.z * P.macro.y + c.y) * P.macro.x + c.x);
}

// Where the ray, at lattice coordinates qe + t*dq, leaves cell c (of 0..last) along one axis
// (3e38: never).
BCC_INLINE float cellExit(int c, int last, float qe, float dq)
{
    float b = float(P.macro.w);
    if (dq > 0.0f && c < last) {
        precise float t = (float(c + 1) * b - qe) / dq;
        return t;
    }
    if (dq < 0.0f && c > 0) {
        precise float t = (float(c) * b - qe) / dq;
        return t;
    }
    return 3.0e38f;
}

// The ray's walk through the macrocells (a 3D DDA): the current cell and, per axis, the t where
// the ray enters the next cell along that axis (3e38: never).
struct Dda
{
    ivec3 cell;
    vec3 tNext;
};

BCC_INLINE Dda ddaStart(vec3 q, vec3 qe, vec3 dq)
{
    Dda d;
    d.cell = cellOf(q);
    d.tNext = vec3(cellExit(d.cell.x, P.macro.x - 1, qe.x, dq.x), cellExit(d.cell.y, P.macro.y - 1, qe.y, dq.y),
                   cellExit(d.cell.z, P.macro.z - 1, qe.z, dq.z));
    return d;
}

// Into the next cell along the ray.
BCC_INLINE Dda ddaStep(Dda d, vec3 qe, vec3 dq)
{
    float tx = minComponent(d.tNext);
    if (d.tNext.x == tx) {
        d.cell.x += dq.x > 0.0f ? 1 : -1;
        d.tNext.x = cellExit(d.cell.x, P.macro.x - 1, qe.x, dq.x);
    } else if (d.tNext.y == tx) {
        d.cell.y += dq.y > 0.0f ? 1 : -1;
        d.tNext.y = cellExit(d.cell.y, P.macro.y - 1, qe.y, dq.y);
    } else {
        d.cell.z += dq.z > 0.0f ? 1 : -1;
        d.tNext.z = cellExit(d.cell.z, P.macro.z - 1, qe.z, dq.z);
    }
    return d;
}

// The index k of the first sample at or after t on the ray's sample positions (see castRay):
// free-step t = (nFirst + k + jit)*step; plane-locked where q_A = qEye + t*dq crosses n*h,
// n = nFirst + k*sign(dq).
BCC_INLINE float sampleIndexAt(float t, bool planes, float qEye, float dq, float h, float nFirst, float jit)
{
    if (planes) {
        precise float qa = qEye + t * dq;
        return dq > 0.0f ? ceil(qa / h) - nFirst : nFirst - floor(qa / h);
    }
    precise float n = t / P.boxMin.w - jit;
    return ceil(n) - nFirst;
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
    int mode = renderMode();
    bool adaptive = adaptiveEnabled() && mode == BCC_MODE_DVR;
    bool planes = schemePlaneLocked(activeScheme());
    bool needQ = shadingEnabled() || preclassEnabled();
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
    float jit = jitterEnabled() ? jitterFraction(px, py) : 0.0f;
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
            precise float n0 = tNear / dt - jit;
            precise float n1 = tFar / dt - jit;
            nFirst = ceil(n0);
            count = floor(n1) - nFirst + 1.0f;
        }
    }
    int steps = int(clamp(count, 0.0f, float(P.image.z)));
    float tPrev = 0.0f;
    float vPrev = 0.0f;
    float vMax = -3.0e38f;
    bool hit = false;
    float tHit = 0.0f;
    // Skipping: the ray in lattice coordinates, qe + t*dq, and its walk through the cells. The
    // samples are marched in segments [k, kStop) exactly as without skipping; between segments,
    // the walk leaps over the run of skippable cells that holds the last sample, if any, and finds
    // where the next run begins, which ends the next segment. (Testing cells per sample instead
    // costs lavapipe's SIMD lanes more than it saves: a rare branch there is taken by all lanes.)
    bool skip = skippingEnabled();
    precise vec3 qe = (eye - xyz(P.latticeOrigin)) * xyz(P.latticeScale);
    precise vec3 dqs = dir * xyz(P.latticeScale);
    Dda dda;
    dda.cell = ivec3(0, 0, 0);
    dda.tNext = vec3(0.0f, 0.0f, 0.0f);
    // Each step of the walk enters a new cell, so a ray crosses at most the sum of the cell counts.
    int guard = P.macro.x + P.macro.y + P.macro.z;
    uint leapt = 0u;
    // After a leap that resumes with an interval (refinement, iso), the first sample only opens it.
    int back = (adaptive || mode == BCC_MODE_ISO) ? 2 : 1;
    bool opening = false;
    bool havePrev = false;
    bool walking = false;
    bool done = false;
    int k = 0;
    while (k < steps && !done) {
        int kStop = steps;
        if (skip && k == 0) {
            kStop = 1; // the first sample starts the walk
        } else if (skip) {
            if (!walking)
                dda = ddaStart(latticeAt(eye, dir, tPrev), qe, dqs);
            walking = true;
            for (int g = 0; g < guard && minComponent(dda.tNext) <= tPrev; ++g)
                dda = ddaStep(dda, qe, dqs);
            float thr = mode == BCC_MODE_MIP ? vMax : 0.5f;
            if (cellAt(dda.cell) < thr) {
                // The last sample is in a skippable run: leap to its end (or out of the box).
                float tEnd = tPrev;
                leapt += 1u;
                for (int g = 0; g < guard; ++g) {
                    float tx = minComponent(dda.tNext);
                    tEnd = max(tEnd, tx);
                    if (tx >= tFar)
                        break;
                    dda = ddaStep(dda, qe, dqs);
                    if (!(cellAt(dda.cell) < thr))
                        break;
                    leapt += 1u;
                }
                if (tEnd >= tFar)
                    break;
                int kNext = int(min(sampleIndexAt(tEnd, planes, qEye, dq, h, nFirst, jit), float(steps))) - back;
                if (kNext >= k) {
                    k = kNext;
                    opening = back == 2;
                }
            }
            // The run of cells the ray marches ends where it enters the next skippable cell; the
            // segment takes the samples up to the first one there, whose cell the walk then tests.
            // mip ends every segment at the next cell: its threshold rises as the ray goes.
            float tRun = tFar;
            for (int g = 0; g < guard; ++g) {
                float tx = minComponent(dda.tNext);
                if (tx >= tFar)
                    break;
                dda = ddaStep(dda, qe, dqs);
                if (mode == BCC_MODE_MIP || cellAt(dda.cell) < thr) {
                    tRun = tx;
                    break;
                }
            }
            if (tRun < tFar) {
                int kRun = int(min(sampleIndexAt(tRun, planes, qEye, dq, h, nFirst, jit), float(steps)));
                kStop = min(steps, max(k + 1, kRun + 1));
            }
        }
        for (; k < kStop; ++k) {
            precise float n = nFirst + float(k) * nDir;
            float t;
            float value;
            vec3 q = vec3(0.0f, 0.0f, 0.0f);
            if (planes) {
                precise float qa = n * h;
                t = (qa - qEye) / dq;
                precise vec3 p = eye + t * dir;
                q = worldToLattice(p);
                q[axis] = qa;
                value = reconstructScheme(activeScheme(), q);
            } else {
                precise float tj = (n + jit) * P.boxMin.w;
                t = tj;
                value = sampleAt(eye, dir, t);
                if (needQ)
                    q = latticeAt(eye, dir, t);
            }
            m.samples += 1u;
            if (opening) {
                opening = false;
            } else if (mode == BCC_MODE_MIP) {
                if (value > vMax)
                    vMax = value;
            } else if (mode == BCC_MODE_ISO) {
                precise float s = value - P.surface.x;
                precise float sPrev = vPrev - P.surface.x;
                if (havePrev && ((s < 0.0f) != (sPrev < 0.0f))) {
                    vec2 r = refineIso(eye, dir, tPrev, sPrev, t, s);
                    tHit = r.x;
                    m.samples += uint(r.y);
                    hit = true;
                    done = true;
                    break;
                }
            } else {
                // Without refinement the sample is composited directly: refine()'s stack arrays
                // would live in scratch memory on a GPU (3.5x slower on lavapipe, measured).
                if (adaptive && havePrev)
                    m = refine(m, eye, dir, tPrev, vPrev, t, value, q, int(P.sampling.y));
                else
                    m = composite(m, value, q, dir, 0);
                if (m.alpha >= ert) {
                    done = true;
                    break;
                }
            }
            tPrev = t;
            vPrev = value;
            havePrev = true;
        }
    }
    if (mode == BCC_MODE_MIP && m.samples > 0u) {
        vec4 c = classify(vMax, 0);
        m.rgb = xyz(c) * c.w;
        m.alpha = c.w;
    }
    if (mode == BCC_MODE_ISO && hit) {
        vec3 base = vec3(P.surface.y, P.surface.z, P.surface.w);
        m.rgb = shadingEnabled() ? shade(base, 1.0f, gradientAt(latticeAt(eye, dir, tHit)), dir) : base;
        m.alpha = 1.0f;
    }
    precise vec3 rgb = m.rgb + (1.0f - m.alpha) * xyz(P.background);
    RayResult res;
    res.color = vec4(rgb.x, rgb.y, rgb.z, m.alpha);
    res.samples = m.samples;
    res.leapt = leapt;
    return res;
}
