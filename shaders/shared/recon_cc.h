// recon_cc.h - reconstruction on the Cartesian cubic grid. Input: lattice coordinates q
// (CC voxels, see lattice.h). Shared by GLSL and C++; no include guard (see lattice.h).

// Nearest neighbour: the sample whose Voronoi cell (a cube) holds q; ties round up.
BCC_INLINE float reconCCNearest(vec3 q)
{
    return fetchCC(ivec3(floor(q + vec3(0.5f, 0.5f, 0.5f))));
}

// Trilinear: the tensor product of three linear interpolations, x first, then y, then z.
BCC_INLINE float reconCCTrilinear(vec3 q)
{
    vec3 f = floor(q);
    ivec3 c = ivec3(f);
    precise vec3 t = q - f;
    float v000 = fetchCC(c);
    float v100 = fetchCC(c + ivec3(1, 0, 0));
    float v010 = fetchCC(c + ivec3(0, 1, 0));
    float v110 = fetchCC(c + ivec3(1, 1, 0));
    float v001 = fetchCC(c + ivec3(0, 0, 1));
    float v101 = fetchCC(c + ivec3(1, 0, 1));
    float v011 = fetchCC(c + ivec3(0, 1, 1));
    float v111 = fetchCC(c + ivec3(1, 1, 1));
    return itrilerp(v000, v100, v010, v110, v001, v101, v011, v111, t);
}

// Bilinear interpolation in slice m of the stack along `axis`, at in-plane coordinates (qb, qc)
// of the next two axes in cyclic order.
BCC_INLINE float ccSliceBilinear(int axis, int m, float qb, float qc)
{
    float fb = floor(qb);
    float fc = floor(qc);
    int ib = int(fb);
    int ic = int(fc);
    precise float tb = qb - fb;
    precise float tc = qc - fc;
    float v00 = fetchCC(unpermute(axis, m, ib, ic));
    float v10 = fetchCC(unpermute(axis, m, ib + 1, ic));
    float v01 = fetchCC(unpermute(axis, m, ib, ic + 1));
    float v11 = fetchCC(unpermute(axis, m, ib + 1, ic + 1));
    return ibilerp(v00, v10, v01, v11, tb, tc);
}

// Slices of the stack along `axis` (paper section 3.1): bilinear in the two slices around q,
// linear between them. On a slice it is bilinear in that slice alone (what plane-locked rays
// sample); between slices it is trilinear interpolation with the axes in another order (what
// intermediate planes and adaptive refinement sample).
BCC_INLINE float reconCCSlices(vec3 q, int axis)
{
    int b = axis == 2 ? 0 : axis + 1;
    int c = axis == 0 ? 2 : axis - 1;
    float fw = floor(q[axis]);
    int m = int(fw);
    precise float tw = q[axis] - fw;
    float s0 = ccSliceBilinear(axis, m, q[b], q[c]);
    if (tw == 0.0f)
        return s0;
    float s1 = ccSliceBilinear(axis, m + 1, q[b], q[c]);
    precise float r = ilerp(s0, s1, tw);
    return r;
}
