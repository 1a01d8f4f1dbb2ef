// params.h - the parameter block of one render, declared once for GLSL and C++ (std430).
//
// Every member is a 16-byte vector so that std430 offsets equal the packed C++ offsets; the C++
// side static_asserts them (host/layout_checks.cpp). Scalars ride in the .w of a vector they belong to.
#ifndef BCCRAY_SHARED_PARAMS_H
#define BCCRAY_SHARED_PARAMS_H

#include "prelude.h"

// Grids (RenderParams.lattice.w).
#define BCC_GRID_CC 0
#define BCC_GRID_BCC 1

// Reconstruction schemes: one compute pipeline each (the shader is compiled with -DBCC_SCHEME=n).
// The order is that of BCCRAY_SCHEMES in CMakeLists.txt.
#define BCC_SCHEME_CC_TRILINEAR 0
#define BCC_SCHEME_BCC_SHEARED 1
#define BCC_SCHEME_CC_NEAREST 2
#define BCC_SCHEME_CC_BILINEAR 3
#define BCC_SCHEME_CC_BILINEAR_MID 4
#define BCC_SCHEME_BCC_NEAREST 5
#define BCC_SCHEME_BCC_BILINEAR 6
#define BCC_SCHEME_BCC_BILINEAR_MID 7
#define BCC_SCHEME_BCC_TRILINEAR 8
#define BCC_SCHEME_BCC_BARYCENTRIC 9
#define BCC_SCHEME_CC_CATMULL_ROM 10
#define BCC_SCHEME_CC_BSPLINE 11
#define BCC_SCHEME_BCC_RADIAL_BSPLINE 12
#define BCC_SCHEME_BCC_BOX_SPLINE 13
#define BCC_SCHEME_BCC_BOX_SPLINE_QI 14
#define BCC_SCHEME_COUNT 15

// Voxel types (the volume's texel buffer is read as unsigned words and decoded, see voxel.h).
#define BCC_VOXEL_UINT8 0
#define BCC_VOXEL_UINT16 1
#define BCC_VOXEL_INT16 2
#define BCC_VOXEL_FLOAT32 3

// Render modes (RenderParams.features.x).
#define BCC_MODE_DVR 0
#define BCC_MODE_MIP 1
#define BCC_MODE_ISO 2

// Feature sets the render shader is compiled for: (mode, shading, pre-classification) each.
// Order = BCCRAY_FEATURE_SETS in CMakeLists.txt.
#define BCC_FEATURE_SET_COUNT 7

// Bisection steps that refine an isosurface crossing between two free-step samples.
#define BCC_ISO_BISECTIONS 10

// Deepest adaptive refinement: a sample interval is bisected at most this many times.
#define BCC_MAX_REFINE_DEPTH 4

// Outside this many steps a ray stops regardless, so that no ray loops forever.
#define BCC_MAX_STEPS_DEFAULT 1000000

// Most texel buffers a volume may be split into (bricks.glsl).
#define BCC_MAX_BRICKS 8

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
    ivec4 features;    // x: mode (BCC_MODE_*), y: shading (0/1), z: pre-classification (0/1),
                       // w: voxel type (BCC_VOXEL_*)
    ivec4 jitter;      // x: jittered ray starts (0/1), y: seed (bits), zw: unused (0)
    ivec4 macro;       // empty-space skipping (engine/macrocells.hpp): xyz: blocks along x, y, z;
                       // w: block edge in lattice units (0: no skipping)
};

BCC_NAMESPACE_END
#endif
