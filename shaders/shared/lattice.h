// lattice.h - index <-> position mapping for CC and BCC storage, shared by GLSL and C++.
//
// The including side supplies fetchVoxel() and the parameter block `P` (recon_interface.h).
//
// CC: sample (i,j,k) at world origin + (i,j,k)/latticeScale; lattice units are CC voxels.
// BCC: lattice units are half cube sides, h = a/2. The BCC points are the integer points (x,y,z)
//   with x = y = z (mod 2). They are stored as a stack of planes along z: plane k (z = k) holds
//   the points x = 2i + (k&1), y = 2j + (k&1), at linear index (k*ny + j)*nx + i. So primary
//   points (even k) sit at origin + a*(i, j, k/2), secondary points (odd k) at
//   origin + a*(i + 1/2, j + 1/2, (k-1)/2 + 1/2).
// Indices outside the lattice are clamped to it (constant extension at the border); a block of the
// lattice (params.h: storage) is read at the clamped index less its origin.
#ifndef BCCRAY_SHARED_LATTICE_H
#define BCCRAY_SHARED_LATTICE_H

#include "recon_interface.h"

// Coordinates are clamped to a few cells beyond the lattice (NaN to the low end), so that floor()
// and the int conversions of the schemes stay defined for any input; every such point reads border
// samples only.
BCC_INLINE vec3 worldToLattice(vec3 p)
{
    precise vec3 d = p - vec3(P.latticeOrigin.x, P.latticeOrigin.y, P.latticeOrigin.z);
    precise vec3 q = d * vec3(P.latticeScale.x, P.latticeScale.y, P.latticeScale.z);
    float hi = 2.0f * float(max(max(P.lattice.x, P.lattice.y), P.lattice.z)) + 8.0f;
    return vec3(clampOrLow(q.x, -8.0f, hi), clampOrLow(q.y, -8.0f, hi), clampOrLow(q.z, -8.0f, hi));
}

// Lattice coordinates of the point at t on the ray.
BCC_INLINE vec3 latticeAt(vec3 eye, vec3 dir, float t)
{
    precise vec3 p = eye + t * dir;
    return worldToLattice(p);
}

// The stored samples' first lattice index and row lengths: a block's (storedBlock()), or the
// whole lattice's, origin 0.
BCC_INLINE ivec3 storedOrigin()
{
    return storedBlock() ? ivec3(P.storageOrigin.x, P.storageOrigin.y, P.storageOrigin.z) : ivec3(0, 0, 0);
}

BCC_INLINE ivec2 storedRows()
{
    return storedBlock() ? ivec2(P.storage.x, P.storage.y) : ivec2(P.lattice.x, P.lattice.y);
}

BCC_INLINE float fetchCC(ivec3 c)
{
    ivec3 o = storedOrigin();
    ivec2 n = storedRows();
    int i = clamp(c.x, 0, P.lattice.x - 1) - o.x;
    int j = clamp(c.y, 0, P.lattice.y - 1) - o.y;
    int k = clamp(c.z, 0, P.lattice.z - 1) - o.z;
    return fetchVoxel((k * n.y + j) * n.x + i);
}

// The stored index of h, a BCC point in half-unit lattice coordinates (all three of the same
// parity), clamped to the lattice.
BCC_INLINE int bccIndex(ivec3 h)
{
    ivec3 o = storedOrigin();
    ivec2 n = storedRows();
    int k = clamp(h.z, 0, P.lattice.z - 1) - o.z;
    int i = clamp(h.x >> 1, 0, P.lattice.x - 1) - o.x;
    int j = clamp(h.y >> 1, 0, P.lattice.y - 1) - o.y;
    return (k * n.y + j) * n.x + i;
}

// bccIndex(h + 2 e_k) - bccIndex(h): two half units along axis k (one stored sample in x or y,
// two planes in z) as the clamping makes it; only that axis's clamp changes.
BCC_INLINE int bccStep(ivec3 h, int k)
{
    ivec2 n = storedRows();
    ivec3 g = ivec3(h.x >> 1, h.y >> 1, h.z);
    ivec3 last = ivec3(P.lattice.x - 1, P.lattice.y - 1, P.lattice.z - 1);
    int from = clamp(g[k], 0, last[k]);
    int to = clamp(g[k] + (k == 2 ? 2 : 1), 0, last[k]);
    return (to - from) * (k == 0 ? 1 : (k == 1 ? n.x : n.x * n.y));
}

BCC_INLINE float fetchBCC(ivec3 h)
{
    return fetchVoxel(bccIndex(h));
}

// The point whose coordinate along `axis` is `along` and along the next two axes in cyclic order
// (axis+1, axis+2 mod 3) is nextB, nextC: how the plane and shear schemes address a stack along
// any axis.
BCC_INLINE ivec3 unpermute(int axis, int along, int nextB, int nextC)
{
    ivec3 h = ivec3(0, 0, 0);
    int b = axis == 2 ? 0 : axis + 1;
    int c = axis == 0 ? 2 : axis - 1;
    h[axis] = along;
    h[b] = nextB;
    h[c] = nextC;
    return h;
}

// The BCC points h, h + 2 e_b, h + 2 e_c and h + 2 e_b + 2 e_c, where b and c are the two axes
// after `axis` in cyclic order: a 2x2 quad of a plane of the stack along `axis` (a 2D CC grid of
// spacing 2), as fetchBCC reads each, from one fetchQuad (recon_interface.h). Clamping is per
// coordinate, so the fourth index is the first plus both deltas.
BCC_INLINE vec4 fetchQuadBCC(int axis, ivec3 h)
{
    int b = axis == 2 ? 0 : axis + 1;
    int c = axis == 0 ? 2 : axis - 1;
    return fetchQuad(bccIndex(h), bccStep(h, b), bccStep(h, c));
}

#endif
