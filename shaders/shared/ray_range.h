// ray_range.h - which samples of a ray a render takes: clipping (the clip box and planes,
// RenderSettings::clipBox, clipPlanes) and, in distributed rendering, the block's owned box.
// Part of the raymarch: shared/raymarch.h includes it where the ray (Ray, slab) and its sample
// positions (Positions, sampleIndexOf) are defined, and castRay uses it.
#ifndef BCCRAY_SHARED_RAY_RANGE_H
#define BCCRAY_SHARED_RAY_RANGE_H

// Narrows [t.x, t.y] to the kept side of the clip plane pl.
BCC_INLINE vec2 clipByPlane(vec2 t, vec4 pl, Ray r)
{
    // The plane's value along the ray: at + t * rate.
    precise float at = pl.x * r.eye.x + pl.y * r.eye.y + pl.z * r.eye.z + pl.w;
    precise float rate = pl.x * r.dir.x + pl.y * r.dir.y + pl.z * r.dir.z;
    vec2 c = t;
    if (rate > 0.0f) {
        precise float t0 = -at / rate;
        c.x = max(c.x, t0);
    } else if (rate < 0.0f) {
        precise float t1 = -at / rate;
        c.y = min(c.y, t1);
    } else if (at < 0.0f) {
        c.y = -3.0e38f; // parallel, on the clipped side
    }
    return c;
}

// The part [t0, t1] of the ray inside the clip box and on the kept side of every clip plane
// (empty: t0 > t1). Planes not in use hold (0, 0, 0, 1), which keeps everything. No branch here or
// around the call depends on the parameters alone: with branches on the clip flag and the plane
// count, lavapipe's heap grew by 0.5 MB a dispatch and each dispatch took 5-10 times as long
// (test_soak: 111 MB to 1.6 GB over 3000 cycles); as written, the heap stays flat.
BCC_INLINE vec2 clipInterval(Ray r)
{
    vec2 cx = slab(r.eye.x, r.dir.x, P.userClipMin.x, P.userClipMax.x);
    vec2 cy = slab(r.eye.y, r.dir.y, P.userClipMin.y, P.userClipMax.y);
    vec2 cz = slab(r.eye.z, r.dir.z, P.userClipMin.z, P.userClipMax.z);
    vec2 t = vec2(max(max(max(cx.x, cy.x), cz.x), r.tNear), min(min(min(cx.y, cy.y), cz.y), r.tFar));
    t = clipByPlane(t, P.clipPlane0, r);
    t = clipByPlane(t, P.clipPlane1, r);
    t = clipByPlane(t, P.clipPlane2, r);
    t = clipByPlane(t, P.clipPlane3, r);
    t = clipByPlane(t, P.clipPlane4, r);
    t = clipByPlane(t, P.clipPlane5, r);
    return t;
}

// Distributed rendering: the ray's samples whose t lies in [t0, t1), t0 and t1 where it enters and
// leaves the owned box ([min, max) per axis; a ray parallel to an axis is inside where min <= o <
// max). Blocks that share a face compute its t alike - (plane - o) / d, the same float - so a
// block's last sample and its neighbour's first are consecutive: each sample of a ray is taken by
// exactly one block of a decomposition into boxes by planes (<bccray/distributed.hpp>), however
// the ray meets their edges and corners.
BCC_INLINE vec2 ownedSlab(float o, float d, float lo, float hi)
{
    if (d == 0.0f)
        return (o >= lo && o < hi) ? vec2(-3.0e38f, 3.0e38f) : vec2(3.0e38f, -3.0e38f);
    precise float t0 = (lo - o) / d;
    precise float t1 = (hi - o) / d;
    return vec2(min(t0, t1), max(t0, t1));
}

// The index of the first sample at or past t, within 0..steps (t may be infinite).
BCC_INLINE int sampleIndexClamped(Positions s, float t)
{
    return int(clamp(sampleIndexOf(s, t), 0.0f, float(s.steps)));
}

BCC_INLINE ivec2 ownedRange(Ray r, Positions s)
{
    vec2 ox = ownedSlab(r.eye.x, r.dir.x, P.ownedMin.x, P.ownedMax.x);
    vec2 oy = ownedSlab(r.eye.y, r.dir.y, P.ownedMin.y, P.ownedMax.y);
    vec2 oz = ownedSlab(r.eye.z, r.dir.z, P.ownedMin.z, P.ownedMax.z);
    int k0 = sampleIndexClamped(s, max(max(ox.x, oy.x), oz.x));
    int k1 = sampleIndexClamped(s, min(min(ox.y, oy.y), oz.y));
    return ivec2(k0, max(k0, k1));
}

#endif
