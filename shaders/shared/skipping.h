// skipping.h - empty-space skipping's walk through the macrocells (engine/macrocells.hpp; how a ray
// uses it: raymarch.h, at the top and nextSegment). dvr and iso leap with the distance map
// (macrocellDistances): a cell's entry vouches for a cube of cells around it, skippable or
// occupied, and one lookup takes the ray to where it leaves that cube. mip, whose threshold rises
// along the ray, walks cell by cell (a 3D DDA over the cell grid): the leap along a run of cells
// below the running maximum and the search for the next run. A leap leaves out only samples that
// lie in the cells it leaps at the coordinates their reconstruction uses (leapHolds), so the
// cells' margins hold the schemes' footprints and nothing for rounding. Shared by GLSL and C++;
// the including side supplies cellInfo() (raymarch_interface.h) and `P`.
#ifndef BCCRAY_SHARED_SKIPPING_H
#define BCCRAY_SHARED_SKIPPING_H

#include "raymarch_interface.h"
#include "lattice.h"
#include "samples.h"

// The macrocell of lattice coordinates q along one axis: c with c*b <= q < (c+1)*b, exactly
// (q/b rounds where b is not a power of two), clamped to 0..last (the outer cells of an axis extend
// beyond it).
BCC_INLINE int cellAlong(float q, int last)
{
    float b = float(P.macro.w);
    int c = int(floor(q / b));
    if (float(c) * b > q)
        c -= 1;
    else if (float(c + 1) * b <= q)
        c += 1;
    return clamp(c, 0, last);
}

BCC_INLINE ivec3 cellOf(vec3 q)
{
    return ivec3(cellAlong(q.x, P.macro.x - 1), cellAlong(q.y, P.macro.y - 1), cellAlong(q.z, P.macro.z - 1));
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

// Empty-space skipping: the ray in lattice coordinates, qe + t*dq, its walk through the macrocells,
// and the cells it leapt over. `t` is what the last leapRun or runEnd found.
struct Skip
{
    Dda dda;
    vec3 qe;
    vec3 dq;
    vec3 invDq; // 1/dq per axis (0 where dq is 0): the distance map's cube exits multiply by it
    int guard; // each step of the walk enters a new cell: at most the sum of the cell counts
    uint leapt;
    bool walking;
    float t;
    int kNext;   // after a leap: the first sample it does not leave out
    bool cut;    // the leap ended before a sample its cells do not hold (leapHolds)
    int kCutEnd; // after a cut: the end of the samples of the cube it ended at (marched instead)
};

BCC_INLINE Skip skipStart(vec3 eye, vec3 dir)
{
    // The cell grid's coordinates: the lattice's, less a stored block's origin (params.h).
    precise vec3 qe = (eye - xyz(P.latticeOrigin)) * xyz(P.latticeScale);
    if (storedBlock())
        qe = qe - xyz(P.cellShift);
    precise vec3 dqs = dir * xyz(P.latticeScale);
    Skip w;
    w.dda.cell = ivec3(0, 0, 0);
    w.dda.tNext = vec3(0.0f, 0.0f, 0.0f);
    w.qe = qe;
    w.dq = dqs;
    w.invDq = vec3(dqs.x != 0.0f ? 1.0f / dqs.x : 0.0f, dqs.y != 0.0f ? 1.0f / dqs.y : 0.0f,
                   dqs.z != 0.0f ? 1.0f / dqs.z : 0.0f);
    w.guard = P.macro.x + P.macro.y + P.macro.z;
    w.leapt = 0u;
    w.walking = false;
    w.t = 0.0f;
    w.kNext = 0;
    w.cut = false;
    w.kCutEnd = 0;
    return w;
}

// The walk into the cell that holds t (the first time, it starts there).
BCC_INLINE Skip walkTo(Skip w, vec3 eye, vec3 dir, float t)
{
    if (!w.walking)
        w.dda = ddaStart(storedBlock() ? latticeAt(eye, dir, t) - xyz(P.cellShift) : latticeAt(eye, dir, t), w.qe, w.dq);
    w.walking = true;
    for (int g = 0; g < w.guard && minComponent(w.dda.tNext) <= t; ++g)
        w.dda = ddaStep(w.dda, w.qe, w.dq);
    return w;
}

// Whether sample k, at the lattice coordinates its reconstruction uses (samples.h:
// sampleLattice), lies in the cube of cells within rad of cell c (the grid's outer cells extend
// beyond it), compared exactly: every sample such a reconstruction reads is then in the range of
// one of those cells, whose margins hold the scheme's footprint and nothing for rounding
// (engine/macrocells.cpp: macrocellMargins). (A stored block's cell grid starts at P.cellShift:
// the cube's faces are moved by it instead of q, so that no subtraction rounds.)
BCC_INLINE bool sampleInCube(Ray r, Positions s, int k, ivec3 c, int rad)
{
    vec3 q = sampleLattice(r, s, k);
    float b = float(P.macro.w);
    vec3 shift = storedBlock() ? xyz(P.cellShift) : vec3(0.0f, 0.0f, 0.0f);
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
        if (c[a] - rad > 0 && q[a] < float(c[a] - rad) * b + shift[a])
            inside = false;
        if (c[a] + rad < P.macro[a] - 1 && !(q[a] < float(c[a] + rad + 1) * b + shift[a]))
            inside = false;
    }
    return inside;
}

// Whether the samples k0 .. k1 - 1 a leap across the cube would leave out all lie in it: the
// first and the last do (their coordinates are monotonic along the ray, samples.h), or there are
// none. The walk finds the cube's exit in its own arithmetic (skipLattice), which may round a
// sample next to a face to the other side of it.
BCC_INLINE bool leapHolds(Ray r, Positions s, int k0, int k1, ivec3 c, int rad)
{
    // A loop of one or two trips, not two calls: one copy of the sample's arithmetic in the
    // pipeline (lavapipe translates each copy).
    bool holds = true;
    int k = k0;
    while (k < k1) {
        holds = holds && sampleInCube(r, s, k, c, rad);
        k = k == k1 - 1 ? k1 : k1 - 1;
    }
    return holds;
}

// From t in a skippable cell (below thr): the leap along the run of skippable cells, from sample
// k on; w.t = where the run ends (>= tFar: the ray leaves the box in it), w.kNext = the first
// sample it does not leave out. Each cell's samples are checked (leapHolds); where one is not
// in its cell, the leap ends before that cell's samples (w.cut), which the segment marches.
BCC_INLINE Skip leapRun(Skip w, float t, float tFar, float thr, Ray r, Positions s, int k)
{
    float tEnd = t;
    int kNext = k;
    for (int g = 0; g < w.guard; ++g) {
        float tx = minComponent(w.dda.tNext);
        int kB = tx >= tFar ? s.steps : sampleIndexAt(s, max(tEnd, tx));
        if (!leapHolds(r, s, kNext, kB, w.dda.cell, 0)) {
            w.cut = true;
            w.kCutEnd = kB;
            break;
        }
        kNext = max(kNext, kB);
        w.leapt += 1u;
        tEnd = max(tEnd, tx);
        if (tx >= tFar)
            break;
        w.dda = ddaStep(w.dda, w.qe, w.dq);
        if (!(cellAt(w.dda.cell) < thr))
            break;
    }
    w.t = tEnd;
    w.kNext = kNext;
    return w;
}

// The run of cells the ray marches ends where it enters the next skippable cell (mip: the next
// cell, everyCell, as its threshold rises along the ray); w.t = there, or tFar.
BCC_INLINE Skip runEnd(Skip w, float tFar, float thr, bool everyCell)
{
    float tRun = tFar;
    for (int g = 0; g < w.guard; ++g) {
        float tx = minComponent(w.dda.tNext);
        if (tx >= tFar)
            break;
        w.dda = ddaStep(w.dda, w.qe, w.dq);
        if (everyCell || cellAt(w.dda.cell) < thr) {
            tRun = tx;
            break;
        }
    }
    w.t = tRun;
    return w;
}

// ---- dvr and iso: the distance map.

// Where the ray qe + t*dq leaves the cube of cells within r of cell c on each axis (clipped to the
// grid, whose outer cells extend to infinity): t (3e38: never), the axis it leaves along, and the
// cell across that face.
struct CubeExit
{
    float t;
    int axis;
    ivec3 next;
};

BCC_INLINE CubeExit cubeExit(ivec3 c, int r, vec3 qe, vec3 dq, vec3 invDq)
{
    float b = float(P.macro.w);
    CubeExit e;
    e.t = 3.0e38f;
    e.axis = -1;
    e.next = c;
    for (int a = 0; a < 3; ++a) {
        float ta = 3.0e38f;
        if (dq[a] > 0.0f && c[a] + r < P.macro[a] - 1) {
            precise float t = (float(c[a] + r + 1) * b - qe[a]) * invDq[a];
            ta = t;
        } else if (dq[a] < 0.0f && c[a] - r > 0) {
            precise float t = (float(c[a] - r) * b - qe[a]) * invDq[a];
            ta = t;
        }
        if (ta < e.t) {
            e.t = ta;
            e.axis = a;
        }
    }
    if (e.axis >= 0)
        e.next[e.axis] = c[e.axis] + (dq[e.axis] > 0.0f ? r + 1 : -r - 1);
    return e;
}

// The ray's lattice coordinates at t, as the walk computes them (a sample's own may round
// differently: the cells' margins hold that).
BCC_INLINE vec3 skipLattice(Skip w, float t)
{
    precise vec3 q = w.qe + t * w.dq;
    return q;
}

// The cell of the ray at t, no further back on any axis than cell `from` along the ray's
// direction (a point on a face may round to the cell behind it; the walk never goes back).
BCC_INLINE ivec3 cellAhead(vec3 q, ivec3 from, vec3 dq)
{
    ivec3 c = cellOf(q);
    for (int a = 0; a < 3; ++a) {
        if (dq[a] > 0.0f)
            c[a] = max(c[a], from[a]);
        else if (dq[a] < 0.0f)
            c[a] = min(c[a], from[a]);
    }
    return c;
}

// The cell the ray enters at tEnd, where it leaves the cube around `cell` across the face of
// exit e: the cell across that face, and on the other axes where the ray is (never behind `cell`).
BCC_INLINE ivec3 cellAcross(Skip w, CubeExit e, ivec3 cell, float tEnd)
{
    ivec3 n = cellAhead(skipLattice(w, tEnd), cell, w.dq);
    n[e.axis] = e.next[e.axis];
    return n;
}

// From t in occupied cell c (entry v >= 0): across the cubes of occupied cells that the entries
// vouch for, to where the ray enters a skippable cell; w.t = there (>= tFar: the ray leaves the
// box first), w.dda.cell = that cell. It tells the segment how far to march without a break.
// Each step moves at least one cell forward along one axis and none back, so at most the sum of
// the cell counts are made.
// Short gaps: a run of occupied cells goes on through up to P.cellShift.w skippable cells in a
// row at distance 1 (engine/render_setup.cpp: as many as 16 samples span) when an occupied cell
// follows them, and the segment marches through them; where none follows, the run ends where it
// entered the first of them, as it would otherwise. Leaping such a gap saves a few samples, while
// ending the segment there makes the other rays of the SIMD row wait for this one's walk, and this
// one idle while they finish their segments (docs/design.md#empty-space-skipping). The gap's
// samples are transparent, so the image is the same.
BCC_INLINE Skip crossCubes(Skip w, ivec3 c, float v, float t, float tFar)
{
    float tEnd = t;
    ivec3 cell = c;
    float entry = v;
    // run: the short-gap cells crossed since the last occupied one; tBack, cellBack: where the
    // first of them was entered.
    int most = int(P.cellShift.w);
    int run = 0;
    float tBack = t;
    ivec3 cellBack = c;
    for (int g = 0; g < w.guard && (entry >= 0.0f || (run < most && entry >= -1.0f)); ++g) {
        if (entry < 0.0f) {
            if (run == 0) {
                tBack = tEnd;
                cellBack = cell;
            }
            run += 1;
        } else {
            run = 0;
        }
        CubeExit e = cubeExit(cell, int(abs(entry)) - 1, w.qe, w.dq, w.invDq);
        tEnd = max(tEnd, e.t);
        if (e.t >= tFar)
            break;
        cell = cellAcross(w, e, cell, tEnd);
        entry = cellAt(cell);
    }
    if (run > 0) {
        tEnd = tBack;
        cell = cellBack;
    }
    w.dda.cell = cell;
    w.t = tEnd;
    return w;
}

// From t in skippable cell c (entry v < 0): the leap across the cubes of skippable cells that the
// entries vouch for, from sample k on, to where the ray enters an occupied cell; w.t = there
// (>= tFar: the ray leaves the box first), w.dda.cell = that cell, w.kNext = the first sample
// the leap does not leave out. Each cube's samples are checked (leapHolds); where one is not in
// its cube, the leap ends before that cube's samples (w.cut), which the segment marches. Steps as
// in crossCubes; the cubes leapt count in w.leapt.
BCC_INLINE Skip leapCubes(Skip w, ivec3 c, float v, float t, float tFar, Ray r, Positions s, int k)
{
    float tEnd = t;
    int kNext = k;
    ivec3 cell = c;
    float entry = v;
    for (int g = 0; g < w.guard && entry < 0.0f; ++g) {
        int rad = int(-entry) - 1;
        CubeExit e = cubeExit(cell, rad, w.qe, w.dq, w.invDq);
        // The samples this cube leaves out: from kNext to the first at or past its exit.
        int kB = e.t >= tFar ? s.steps : sampleIndexAt(s, max(tEnd, e.t));
        if (!leapHolds(r, s, kNext, kB, cell, rad)) {
            w.cut = true;
            w.kCutEnd = kB;
            break;
        }
        kNext = max(kNext, kB);
        w.leapt += 1u;
        tEnd = max(tEnd, e.t);
        if (e.t >= tFar)
            break;
        cell = cellAcross(w, e, cell, tEnd);
        entry = cellAt(cell);
    }
    w.dda.cell = cell;
    w.t = tEnd;
    w.kNext = kNext;
    return w;
}

#endif
