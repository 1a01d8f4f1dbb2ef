// raymarch.h - one ray per pixel: clip to the box, march the scheme's sample positions, and
// composite front to back (dvr, with adaptive refinement, shading and pre- or post-classification),
// take the maximum (mip), or find the first isosurface crossing (iso). Shared by GLSL and C++.
//
// The including side supplies the functions of raymarch_interface.h and the parameter block `P`.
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
// central differences one lattice unit apart on each axis, or the lattice gradients (a gradient per
// sample, engine/gradients.hpp) reconstructed by the scheme; lighting is two-sided.
// Empty-space skipping (P.macro.w > 0; shared/skipping.h): samples are marched in segments; after a
// segment, if the macrocell of its last sample is one the ray may skip, the ray leaps over the
// skippable cells (dvr, iso: across the cubes the distance map vouches for; mip: a DDA over the
// cells below its running maximum) and resumes on the same sample positions, at the first one past
// the leap (one before where a sample also opens an interval: adaptive refinement and iso, which
// evaluate that one without compositing it); the next segment ends at the first sample in the next
// skippable cell (dvr, iso: found across the cubes of occupied cells the distance map vouches for). dvr and iso march only where the
// ray crosses the box of the occupied cells. The samples left out lie in skipped cells, where they
// contribute nothing: the image is unchanged.
#ifndef BCCRAY_SHARED_RAYMARCH_H
#define BCCRAY_SHARED_RAYMARCH_H

#include "raymarch_interface.h"
#include "classify.h"
#include "lattice.h"
#include "schemes.h"
#include "samples.h"
#include "skipping.h"

struct RayResult
{
    vec4 color;    // rgb: composited over the background, a: accumulated opacity
    uint samples;  // sample positions evaluated along the ray (gradients and pre-classified
                   // channels are extra reconstructions at those positions)
    uint leapt;    // macrocells the ray leapt over
};

#include "composite.h"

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

// ---- castRay in parts: the ray and its sample positions (samples.h), the march of one sample,
// the skipping segments (skipping.h: the walk), the result. Each part keeps its arithmetic
// together with the `precise` values computed from it: glslang marks NoContraction within a
// function only.

// Sample k of the ray: its t, its value, and its lattice coordinates (plane-locked: always, with
// q_A set exactly; free-step: where shading or pre-classification needs them, needQ).
struct Sample
{
    float t;
    float value;
    vec3 q;
};

BCC_INLINE Sample sampleOf(Ray r, Positions s, int k, bool needQ)
{
    Sample x;
    x.t = sampleT(s, k);
    x.q = vec3(0.0f, 0.0f, 0.0f);
    if (s.planes) {
        x.q = sampleLattice(r, s, k);
        x.value = reconstructScheme(activeScheme(), x.q);
    } else {
        x.value = sampleAt(r.eye, r.dir, x.t);
        if (needQ)
            x.q = latticeAt(r.eye, r.dir, x.t);
    }
    return x;
}

// What the march has gathered, and the sample before the current one.
struct Trace
{
    March m;
    float tPrev;
    float vPrev;
    bool havePrev;
    float vMax;   // mip: the largest value so far
    bool hit;     // iso: the crossing was found, at tHit
    float tHit;
    bool opening; // the next sample only opens an interval (after a leap; skipping)
    bool done;    // early ray termination, or the crossing found
};

BCC_INLINE Trace traceStart()
{
    Trace tr;
    tr.m.rgb = vec3(0.0f, 0.0f, 0.0f);
    tr.m.alpha = 0.0f;
    tr.m.samples = 0u;
    tr.tPrev = 0.0f;
    tr.vPrev = 0.0f;
    tr.havePrev = false;
    tr.vMax = -3.0e38f;
    tr.hit = false;
    tr.tHit = 0.0f;
    tr.opening = false;
    tr.done = false;
    return tr;
}

// mip: the running maximum.
BCC_INLINE Trace mipSample(Trace tr, Sample x)
{
    if (x.value > tr.vMax)
        tr.vMax = x.value;
    return tr;
}

// iso: where value - isovalue changes sign since the previous sample, the crossing is refined
// between the two and the march ends.
BCC_INLINE Trace isoSample(Trace tr, Ray r, Sample x)
{
    precise float s = x.value - P.surface.x;
    precise float sPrev = tr.vPrev - P.surface.x;
    if (tr.havePrev && ((s < 0.0f) != (sPrev < 0.0f))) {
        vec2 c = refineIso(r.eye, r.dir, tr.tPrev, sPrev, x.t, s);
        tr.tHit = c.x;
        tr.m.samples += uint(c.y);
        tr.hit = true;
        tr.done = true;
    }
    return tr;
}

// dvr: the sample composited, or with adaptive refinement the interval it closes; the march ends
// at the early-termination opacity ert. (Without refinement the sample is composited directly:
// refine()'s stack arrays would live in scratch memory on a GPU, 3.5x slower on lavapipe, measured.)
BCC_INLINE Trace dvrSample(Trace tr, Ray r, Sample x, bool adaptive, float ert)
{
    if (adaptive && tr.havePrev)
        tr.m = refine(tr.m, r.eye, r.dir, tr.tPrev, tr.vPrev, x.t, x.value, x.q, int(P.sampling.y));
    else
        tr.m = composite(tr.m, x.value, x.q, r.dir, 0);
    if (tr.m.alpha >= ert)
        tr.done = true;
    return tr;
}

// One sample of the march: counted, taken by the render mode unless it only opens an interval,
// and then the previous sample.
BCC_INLINE Trace takeSample(Trace tr, Ray r, Sample x, int mode, bool adaptive, float ert)
{
    tr.m.samples += 1u;
    if (tr.opening) {
        tr.opening = false;
    } else if (mode == BCC_MODE_MIP) {
        tr = mipSample(tr, x);
    } else if (mode == BCC_MODE_ISO) {
        tr = isoSample(tr, r, x);
    } else {
        tr = dvrSample(tr, r, x, adaptive, ert);
    }
    if (!tr.done) {
        tr.tPrev = x.t;
        tr.vPrev = x.value;
        tr.havePrev = true;
    }
    return tr;
}

// The segment of samples [k, kStop) marched next (see the top of this file), and the walk.
struct Segment
{
    Skip walk;
    int k;
    int kStop;
    bool opening; // its first sample only opens an interval
    bool leave;   // the ray leapt out of the box: nothing is left to march
};

// After a leap (w): the ray leaves the box (w.t >= tFar, every sample left checked), or the segment
// resumes `back` samples before the first sample the leap did not leave out, w.kNext (never before
// sample k; the sample it resumes at only opens an interval where back > 0).
BCC_INLINE Segment resumeAfterLeap(Segment seg, Skip w, Ray r, int k, int back)
{
    if (!w.cut && w.t >= r.tFar) {
        seg.leave = true;
        return seg;
    }
    int kNext = w.kNext - back;
    if (kNext >= k) {
        seg.k = kNext;
        seg.opening = back > 0;
    }
    return seg;
}

// The segment after sample k - 1 (at tr.tPrev): if that sample's cell is skippable, the leap over
// the skippable cells resumes `back` samples before the first one past them. dvr and iso leap with
// the distance map, and the segment ends at the first sample in the next skippable cell, found
// across the cubes of occupied cells; mip walks cell by cell, skipping cells below its running
// maximum, and its segment ends at the next cell. Where a sample the leap would leave out is not
// in its cells (rounding, next to a face: skipping.h, leapHolds), the segment is the samples of
// that cube, and the next walk starts after them. (One sample per segment instead would walk
// after every sample of a ray that runs along a face within rounding of it.) (Testing cells per sample instead costs lavapipe's SIMD lanes
// more than it saves: a rare branch there is taken by all lanes.)
BCC_INLINE Segment nextSegment(Skip w, Ray r, Positions s, int k, Trace tr, int back, int mode)
{
    Segment seg;
    seg.k = k;
    seg.kStop = s.steps;
    seg.opening = tr.opening;
    seg.leave = false;
    w.cut = false;
    if (mode == BCC_MODE_MIP) {
        w = walkTo(w, r.eye, r.dir, tr.tPrev);
        float thr = tr.vMax;
        if (cellAt(w.dda.cell) < thr) {
            w = leapRun(w, tr.tPrev, r.tFar, thr, r, s, k);
            seg = resumeAfterLeap(seg, w, r, k, back);
        }
        if (!seg.leave && !w.cut)
            w = runEnd(w, r.tFar, thr, true);
    } else {
        ivec3 c = cellOf(skipLattice(w, tr.tPrev));
        float v = cellAt(c);
        float tFrom = tr.tPrev;
        if (v < 0.0f) {
            w = leapCubes(w, c, v, tr.tPrev, r.tFar, r, s, k);
            seg = resumeAfterLeap(seg, w, r, k, back);
            c = w.dda.cell;
            tFrom = w.t;
        }
        if (!seg.leave && !w.cut)
            w = crossCubes(w, c, cellAt(c), tFrom, r.tFar);
    }
    if (w.cut)
        seg.kStop = min(s.steps, w.kCutEnd);
    else if (!seg.leave && w.t < r.tFar)
        seg.kStop = min(s.steps, max(seg.k + 1, sampleIndexAt(s, w.t) + 1));
    seg.walk = w;
    return seg;
}

// The pixel: mip classifies its maximum, iso shades its crossing, dvr has composited; then over
// the background.
BCC_INLINE RayResult finishRay(Trace tr, Ray r, int mode, uint leapt)
{
    March m = tr.m;
    if (mode == BCC_MODE_MIP && m.samples > 0u && storedBlock() && P.ownedMin.w > 0.0f) {
        // A block of a distributed render: its maximum, for the compositing to classify.
        RayResult seg;
        seg.color = vec4(tr.vMax, 0.0f, 0.0f, 1.0f);
        seg.samples = m.samples;
        seg.leapt = leapt;
        return seg;
    }
    if (mode == BCC_MODE_MIP && m.samples > 0u) {
        vec4 c = classify(tr.vMax, 0);
        m.rgb = xyz(c) * c.w;
        m.alpha = c.w;
    }
    if (mode == BCC_MODE_ISO && tr.hit) {
        vec3 base = vec3(P.surface.y, P.surface.z, P.surface.w);
        m.rgb = shadingEnabled() ? shade(base, 1.0f, gradientAt(latticeAt(r.eye, r.dir, tr.tHit)), r.dir) : base;
        m.alpha = 1.0f;
    }
    precise vec3 rgb = m.rgb + (1.0f - m.alpha) * xyz(P.background);
    RayResult res;
    res.color = vec4(rgb.x, rgb.y, rgb.z, m.alpha);
    res.samples = m.samples;
    res.leapt = leapt;
    return res;
}

#include "ray_range.h"

// The ray of pixel (px, py), marched in segments: one segment of all its samples, or with
// skipping, segments between the skippable runs (the walk starts where the first sample lies;
// taking that sample alone first cost Colin27 4-6% unshaded). With skipping, dvr and iso march
// only where the ray crosses the box of the occupied cells (P.clipMin, P.clipMax), from `back`
// samples before it to the first sample past it: every sample outside lies in a skippable cell.
BCC_INLINE RayResult castRay(int px, int py)
{
    float ert = P.boxMax.w;
    if (storedBlock() && P.ownedMax.w > 0.0f) {
        // The restart pass of a distributed dvr render (<bccray/distributed.hpp>: restartFrame):
        // the pixel's own early-termination opacity, after the macrocells in the frame's table;
        // a pixel that is not rendered again (a negative one) is done before its ray is set up.
        int cellCount = skippingEnabled() ? P.macro.x * P.macro.y * P.macro.z : 0;
        ert = cellInfo(cellCount + py * P.image.x + px);
        if (ert < 0.0f) {
            RayResult none;
            none.color = vec4(0.0f, 0.0f, 0.0f, 0.0f);
            none.samples = 0u;
            none.leapt = 0u;
            return none;
        }
    }
    Ray r = rayOfPixel(px, py);
    int mode = renderMode();
    bool adaptive = adaptiveEnabled() && mode == BCC_MODE_DVR;
    bool needQ = shadingEnabled() || preclassEnabled();
    Positions s = samplePositions(r, jitterEnabled() ? jitterFraction(px, py) : 0.0f);
    Trace tr = traceStart();
    bool skip = skippingEnabled();
    Skip w = skipStart(r.eye, r.dir);
    // After a leap the march resumes at the first sample past it, or where a sample also opens an
    // interval (refinement, iso), at the sample before, which only opens it. (A sample that rounding
    // puts just past the leap's end lies within a unit of the skipped cells: inside their margins.)
    int back = (adaptive || mode == BCC_MODE_ISO) ? 1 : 0;
    int k = 0;
    int kEnd = s.steps;
    if (P.userClipMax.w > 0.0f && r.tNear <= r.tFar) {
        // Clipping: the samples from the first at or past where the ray enters the clipped
        // region to the last before it leaves.
        vec2 c = clipInterval(r);
        if (c.x > c.y) {
            kEnd = 0;
        } else {
            k = max(0, sampleIndexAt(s, c.x));
            kEnd = min(s.steps, sampleIndexAt(s, c.y));
        }
    }
    if (storedBlock() && P.ownedMin.w > 0.0f && r.tNear <= r.tFar) {
        // Distributed rendering: the owned samples; where the first is not the ray's first, the
        // one before it only opens its interval (iso, refinement), as in the whole ray's march.
        // A ray that takes none of them evaluates nothing (the sample before an empty range may lie
        // anywhere, outside the stored samples).
        ivec2 o = ownedRange(r, s);
        if (o.y <= max(o.x, k)) {
            kEnd = k;
        } else {
            if (o.x > k) {
                k = o.x - back;
                tr.opening = back > 0;
            }
            kEnd = min(kEnd, o.y);
        }
    }
    if (skip && mode != BCC_MODE_MIP && kEnd > k) {
        vec2 cx = slab(r.eye.x, r.dir.x, P.clipMin.x, P.clipMax.x);
        vec2 cy = slab(r.eye.y, r.dir.y, P.clipMin.y, P.clipMax.y);
        vec2 cz = slab(r.eye.z, r.dir.z, P.clipMin.z, P.clipMax.z);
        float tc0 = max(max(max(cx.x, cy.x), cz.x), r.tNear);
        float tc1 = min(min(min(cx.y, cy.y), cz.y), r.tFar);
        if (tc0 > tc1 || P.clipMin.w > 0.0f) {
            kEnd = 0;
        } else {
            int k0 = sampleIndexAt(s, tc0) - back;
            if (k0 > k) {
                k = k0;
                tr.opening = back > 0;
            }
            kEnd = min(kEnd, sampleIndexAt(s, tc1) + 1);
        }
    }
    bool first = true;
    while (k < kEnd && !tr.done) {
        int kStop = kEnd;
        if (skip) {
            // The walk starts at the first sample's position, as if a sample before it lay there.
            Trace at = tr;
            if (first)
                at.tPrev = sampleT(s, k);
            first = false;
            Segment seg = nextSegment(w, r, s, k, at, back, mode);
            w = seg.walk;
            if (seg.leave)
                break;
            k = seg.k;
            kStop = min(seg.kStop, kEnd);
            tr.opening = seg.opening;
        }
        for (; k < kStop; ++k) {
            tr = takeSample(tr, r, sampleOf(r, s, k, needQ), mode, adaptive, ert);
            if (tr.done)
                break;
        }
    }
    return finishRay(tr, r, mode, w.leapt);
}
#endif
