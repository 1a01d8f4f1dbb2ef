// recon_bcc.h - reconstruction on the body-centred cubic grid. Input: lattice coordinates q in
// half cube sides (see lattice.h). Shared by GLSL and C++; no include guard (see lattice.h).

// Builds a half-unit lattice point from its coordinate along `axis` and along the next two axes
// in cyclic order (axis+1, axis+2 mod 3).
BCC_INLINE ivec3 bccUnpermute(int axis, int along, int nextB, int nextC)
{
    ivec3 h = ivec3(0, 0, 0);
    int b = axis == 2 ? 0 : axis + 1;
    int c = axis == 0 ? 2 : axis - 1;
    h[axis] = along;
    h[b] = nextB;
    h[c] = nextC;
    return h;
}

// Sheared trilinear (Theussl et al. 2003, section 3.4). The BCC lattice is the image of a CC lattice
// under a shear: with stack axis A and the next two axes B, C, its points are
//   i*(2,0,0) + j*(0,2,0) + k*(sB, sC, 1)     (components ordered B, C, A; half units)
// for signs sB, sC = +-1. In the sheared coordinates u = (qB - sB*qA)/2, v = (qC - sC*qA)/2, w = qA
// every cell is a unit cube, and the scheme is trilinear interpolation there: first along the
// sheared edges (w), then bilinearly in the resulting square (u, then v). `shear` holds
// (A, sB, sC, -), chosen per view so that the sheared edges are as parallel to the ray as possible.
BCC_INLINE float reconBCCSheared(vec3 q, ivec4 shear)
{
    int a = shear.x;
    int b = a == 2 ? 0 : a + 1;
    int c = a == 0 ? 2 : a - 1;
    int sb = shear.y;
    int sc = shear.z;
    precise float w = q[a];
    precise float u = (q[b] - float(sb) * w) * 0.5f;
    precise float v = (q[c] - float(sc) * w) * 0.5f;
    float fu = floor(u);
    float fv = floor(v);
    float fw = floor(w);
    int iu = int(fu);
    int iv = int(fv);
    int iw = int(fw);
    precise float tu = u - fu;
    precise float tv = v - fv;
    precise float tw = w - fw;
    // Corner (du, dv, dw) lies at A = iw+dw, B = 2(iu+du) + sB(iw+dw), C = 2(iv+dv) + sC(iw+dw).
    int b0 = 2 * iu + sb * iw;
    int c0 = 2 * iv + sc * iw;
    int b1 = b0 + sb;
    int c1 = c0 + sc;
    float v000 = fetchBCC(bccUnpermute(a, iw, b0, c0));
    float v001 = fetchBCC(bccUnpermute(a, iw + 1, b1, c1));
    float v100 = fetchBCC(bccUnpermute(a, iw, b0 + 2, c0));
    float v101 = fetchBCC(bccUnpermute(a, iw + 1, b1 + 2, c1));
    float v010 = fetchBCC(bccUnpermute(a, iw, b0, c0 + 2));
    float v011 = fetchBCC(bccUnpermute(a, iw + 1, b1, c1 + 2));
    float v110 = fetchBCC(bccUnpermute(a, iw, b0 + 2, c0 + 2));
    float v111 = fetchBCC(bccUnpermute(a, iw + 1, b1 + 2, c1 + 2));
    precise float e00 = lerpf(v000, v001, tw);
    precise float e10 = lerpf(v100, v101, tw);
    precise float e01 = lerpf(v010, v011, tw);
    precise float e11 = lerpf(v110, v111, tw);
    precise float s0 = lerpf(e00, e10, tu);
    precise float s1 = lerpf(e01, e11, tu);
    precise float r = lerpf(s0, s1, tv);
    return r;
}
