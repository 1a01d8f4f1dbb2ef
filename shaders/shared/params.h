// params.h - the parameter block of one render, declared once for GLSL and C++ (std430).
//
// Every member is a 16-byte vector so that std430 offsets equal the packed C++ offsets; the C++
// side static_asserts them (engine/render_setup.cpp, after kSchemes). Scalars ride in the .w of a
// vector they belong to. The codes the members hold (BCC_GRID_*, BCC_MODE_*, BCC_VOXEL_*) are in
// interface.h.
#ifndef BCCRAY_SHARED_PARAMS_H
#define BCCRAY_SHARED_PARAMS_H

#include "prelude.h"
#include "interface.h"

// Bisection steps that refine an isosurface crossing between two free-step samples.
#define BCC_ISO_BISECTIONS 10

// Deepest adaptive refinement: a sample interval is bisected at most this many times.
#define BCC_MAX_REFINE_DEPTH 4

// Clip planes a render may have (RenderSettings::clipPlanes).
#define BCC_MAX_CLIP_PLANES 6

// Outside this many steps a ray stops regardless, so that no ray loops forever.
#define BCC_MAX_STEPS_DEFAULT 1000000

BCC_NAMESPACE_BEGIN

struct RenderParams
{
    vec4 eye;          // xyz: where the ray through the corner of pixel (0,0) starts (world), w: unused
    vec4 startDx;      // xyz: start increment per pixel in x, w: unused (0)
    vec4 startDy;      // xyz: start increment per pixel in y, w: unused (0)
                       // Rays start on a plane just in front of the volume (the eye itself when it
                       // is near), so that a distant camera loses no precision in float.
    vec4 rayOrigin;    // xyz: unnormalised direction through the corner of pixel (0,0), w: unused (0)
    vec4 rayDx;        // xyz: direction increment per pixel in x, w: unused (0)
    vec4 rayDy;        // xyz: direction increment per pixel in y, w: unused (0)
    vec4 boxMin;       // xyz: rendered region (world AABB), w: step (world units)
    vec4 boxMax;       // xyz: rendered region, w: early-termination opacity (> 1 disables)
    vec4 latticeOrigin;   // xyz: world position of sample index (0,0,0), w: unused (0)
    vec4 latticeScale;    // xyz: world -> lattice units factor (1/T for CC, 2/a for BCC), w: unused (0)
    ivec4 lattice;     // xyz: stored dimensions nx, ny, nz; w: grid (BCC_GRID_*)
    ivec4 shear;       // x: shear / stack axis (0,1,2), y, z: shear signs (+1/-1) of the next
                       // two axes (cyclic order), w: unused (0)
    vec4 background;   // rgb: background colour, a: unused (1)
    vec4 tfDomain;     // x: value at table entry 0, y: entries per data unit, z: entries per
                       // refinement level (levels are stored one after another), w: unused (0)
    vec4 sampling;     // x: adaptive threshold (0: off), y: refinement depth, z: plane step of
                       // plane-locked schemes in lattice units (1 or 1/2), w: unused (0)
    ivec4 image;       // x: width, y: height, z: maximum steps per ray, w: unused (0)
    vec4 shading;      // Blinn-Phong with a headlight: x: ambient, y: diffuse, z: specular,
                       // w: shininess (an integer, 1..1024)
    vec4 surface;      // x: isovalue (iso mode), yzw: surface colour (iso mode)
    ivec4 features;    // x: mode (BCC_MODE_*), y: shading (BCC_SHADING_*), z: pre-classification (0/1),
                       // w: voxel type (BCC_VOXEL_*)
    ivec4 jitter;      // x: jittered ray starts (0/1), y: seed (bits), zw: unused (0)
    ivec4 macro;       // empty-space skipping (engine/macrocells.hpp): xyz: blocks along x, y, z;
                       // w: block edge in lattice units (0: no skipping)
    vec4 clipMin;      // xyz: with skipping, the world box of the occupied macrocells (rays march
    vec4 clipMax;      // only inside it; without skipping or in mip, the rendered region);
                       // clipMin.w: 1 where no cell is occupied (no ray marches), else 0;
                       // clipMax.w: unused (0)
    vec4 userClipMin;  // clipping (RenderSettings::clipBox, clipPlanes): xyz: the clip box (world;
    vec4 userClipMax;  // the rendered region when there is none); userClipMin.w: the number of
                       // clip planes; userClipMax.w: 1 when clipping is on, else 0
    vec4 clipPlane0;   // the clip planes (BCC_MAX_CLIP_PLANES; those not in use (0, 0, 0, 1)):
    vec4 clipPlane1;   // (a, b, c, d) keeps the points where a x + b y + c z + d >= 0; each is
    vec4 clipPlane2;   // applied, in use or not, so that no branch depends on the parameters
                       // alone (shared/raymarch.h: clipInterval says why).
    vec4 clipPlane3;
    vec4 clipPlane4;
    vec4 clipPlane5;
    // The stored samples: the whole lattice, or in distributed rendering one block of it with its
    // ghost samples (<bccray/distributed.hpp>). Indices are clamped to the whole lattice (`lattice`),
    // then read at (index - storageOrigin) in the stored block of `storage` dimensions; positions
    // stay the whole lattice's, so that a block reconstructs bit for bit what the whole would.
    ivec4 storage;       // xyz: the stored samples' dimensions (= lattice.xyz for a whole lattice); w: 0
    ivec4 storageOrigin; // xyz: the lattice index of stored sample 0 (0 for a whole lattice); w: 0
    vec4 cellShift;      // xyz: the macrocell grid's origin in lattice units (the stored block's
                         // first sample; 0 for a whole lattice); w: the most skippable cells in a
                         // row that a segment marches through (short gaps: skipping.h, crossCubes)
    vec4 ownedMin;       // distributed rendering: the world box whose samples this render takes
    vec4 ownedMax;       // (shared/raymarch.h: ownedRange; +-3e38 where unbounded); ownedMin.w: 1
                         // when on, else 0 (then mip writes its maximum, not its colour);
                         // ownedMax.w: 1 on a dvr restart pass (each pixel's early-termination
                         // opacity follows the macrocells in the cell table), else 0
};

BCC_NAMESPACE_END
#endif
