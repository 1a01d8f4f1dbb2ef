// filtered.glsl - hardware filtering (`--fetch hardware`, VolumeUpload::hardwareFiltering): CC
// trilinear as one linearly filtered fetch of a 3D image, BCC sheared trilinear as one bilinear
// fetch from each of the two cosets' 3D images and a linear interpolation between them. GLSL only,
// compiled into their own modules (-DBCC_FETCH_FILTERED, CMakeLists.txt): the filter weights are
// the device's fixed point (subTexelPrecisionBits), so the values are not the CPU's bit for bit;
// their error bound is derived in docs/design.md#hardware-filtering and tested
// (tests/test_filtered.cpp). The including side defines BCC_FILTERED_BINDING (two bindings:
// the image of CC, or of BCC's primary coset, then BCC's secondary coset) and provides `P`.
//
// The images hold the samples in their own type, normalised by the format (R8_UNORM, R16_UNORM,
// R32_SFLOAT; host/upload.cpp), with CLAMP_TO_EDGE addressing: the constant extension at the
// border of every scheme.
//   CC: the lattice as it is stored, nx x ny x nz.
//   BCC: the planes of the storage (lattice.h) by coset, nx x ny each: the primary image holds the
//   even planes 0, 2, 4, ... and, where nz is even, plane nz-1 once more on top; the secondary
//   image holds plane 0, then the odd planes 1, 3, 5, ..., and, where nz is odd, plane nz-1 on
//   top. A point beyond the first or last plane then reads, clamped within its coset's image, the
//   plane that lattice.h's clamp of the plane index reads (of the other coset there), so that the
//   border is the exact path's.
#ifndef BCCRAY_FILTERED_GLSL
#define BCCRAY_FILTERED_GLSL

#ifndef BCC_FILTERED_BINDING
#error "define BCC_FILTERED_BINDING before including filtered.glsl"
#endif

layout(set = 0, binding = BCC_FILTERED_BINDING + 0) uniform sampler3D filtered0;
layout(set = 0, binding = BCC_FILTERED_BINDING + 1) uniform sampler3D filtered1;

// The normalised texel back to the sample's value (voxel.h converts the stored word exactly).
float filteredScale()
{
    return kVoxelType == BCC_VOXEL_UINT8 ? 255.0f : (kVoxelType == BCC_VOXEL_UINT16 ? 65535.0f : 1.0f);
}

float reconFilteredCC(vec3 q)
{
    // Texel centres at integer lattice coordinates: the filter's floor(u - 1/2) is floor(q).
    vec3 n = vec3(float(P.lattice.x), float(P.lattice.y), float(P.lattice.z));
    return textureLod(filtered0, (q + 0.5f) / n, 0.0f).r * filteredScale();
}

// The slices of the two coset images (the layout above).
ivec2 filteredCosetSlices()
{
    int nz = P.lattice.z;
    return ivec2((nz + 1) / 2 + ((nz & 1) == 0 ? 1 : 0), nz / 2 + 1 + ((nz & 1) == 1 ? 1 : 0));
}

// Normalised coordinates in coset p's image of the point h (half units: h[a] the plane, an integer
// of parity p; the other two anywhere in the plane). Along the plane's own axis the coordinate is
// a texel centre plus 2^-10 of a texel: rounding then cannot carry it below the centre, where the
// filter would take the neighbouring plane nearly whole, and the weight it gives that plane's
// neighbour is at most 2^-10 and a step of the weights (0 where they have at most 8 bits: it is
// under half a step).
vec3 filteredCosetCoord(vec3 h, int a, int p, int slices)
{
    float fp = float(p);
    vec3 t = (h - vec3(fp, fp, fp)) * 0.5f + vec3(0.5f, 0.5f, 0.5f);
    t.z += fp; // the secondary image begins with plane 0
    t[a] += 1.0f / 1024.0f;
    return t / vec3(float(P.lattice.x), float(P.lattice.y), float(slices));
}

// Sheared trilinear (recon_bcc.h: reconBCCSheared): the bilinear interpolations of planes iw and
// iw + 1 at the ends of q's sheared edge, which lie in different cosets, then the linear
// interpolation along it.
float reconFilteredSheared(vec3 q, int a, int sb, int sc)
{
    int b = a == 2 ? 0 : a + 1;
    int c = a == 0 ? 2 : a - 1;
    ShearedCell cell = shearedCell(q, a, sb, sc);
    precise float B0 = float(cell.b0) + 2.0f * cell.tu;
    precise float C0 = float(cell.c0) + 2.0f * cell.tv;
    vec3 h0 = vec3(0.0f, 0.0f, 0.0f);
    h0[a] = float(cell.iw);
    h0[b] = B0;
    h0[c] = C0;
    vec3 h1 = h0;
    h1[a] = float(cell.iw + 1);
    h1[b] = B0 + float(sb);
    h1[c] = C0 + float(sc);
    bool lowPrimary = (cell.iw & 1) == 0;
    ivec2 slices = filteredCosetSlices();
    float vp = textureLod(filtered0, filteredCosetCoord(lowPrimary ? h0 : h1, a, 0, slices.x), 0.0f).r;
    float vs = textureLod(filtered1, filteredCosetCoord(lowPrimary ? h1 : h0, a, 1, slices.y), 0.0f).r;
    float s = filteredScale();
    return lowPrimary ? ilerp(vp * s, vs * s, cell.tw) : ilerp(vs * s, vp * s, cell.tw);
}

// The module's scheme (a constant: the other branch folds away; BCC_SCHEME_FILTERED lists the two).
float reconFiltered(vec3 q)
{
    if (BCC_SCHEME == BCC_SCHEME_CC_TRILINEAR)
        return reconFilteredCC(q);
    return reconFilteredSheared(q, stackAxis(), P.shear.y, P.shear.z);
}

#endif
