// recon_cc.h - reconstruction on the Cartesian cubic grid. Input: lattice coordinates q
// (CC voxels, see lattice.h). Shared by GLSL and C++; no include guard (see lattice.h).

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
    precise float x00 = lerpf(v000, v100, t.x);
    precise float x10 = lerpf(v010, v110, t.x);
    precise float x01 = lerpf(v001, v101, t.x);
    precise float x11 = lerpf(v011, v111, t.x);
    precise float y0 = lerpf(x00, x10, t.y);
    precise float y1 = lerpf(x01, x11, t.y);
    precise float r = lerpf(y0, y1, t.z);
    return r;
}
