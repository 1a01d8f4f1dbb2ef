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
#define BCC_SCHEME_CC_TRILINEAR 0
#define BCC_SCHEME_BCC_SHEARED 1
#define BCC_SCHEME_COUNT 2

// Outside this many steps a ray stops regardless, so that no ray loops forever.
#define BCC_MAX_STEPS_DEFAULT 1000000

BCC_NAMESPACE_BEGIN

struct RenderParams
{
    vec4 eye;          // xyz: camera position (world)
    vec4 rayOrigin;    // xyz: unnormalised direction through the corner of pixel (0,0), w: unused (0)
    vec4 rayDx;        // xyz: direction increment per pixel in x, w: unused (0)
    vec4 rayDy;        // xyz: direction increment per pixel in y, w: unused (0)
    vec4 boxMin;       // xyz: rendered region (world AABB), w: step (world units)
    vec4 boxMax;       // xyz: rendered region, w: early-termination opacity (> 1 disables)
    vec4 latticeOrigin;   // xyz: world position of sample index (0,0,0), w: unused (0)
    vec4 latticeScale;    // xyz: world -> lattice units factor (1/T for CC, 2/a for BCC), w: unused (0)
    ivec4 lattice;     // xyz: stored dimensions nx, ny, nz; w: grid (BCC_GRID_*)
    ivec4 shear;       // x: shear axis (0,1,2), y, z: shear signs (+1/-1) of the next two axes
                       // (cyclic order), w: unused (0)
    vec4 background;   // rgb: background colour, a: unused (1)
    vec4 tfDomain;     // x: value at table entry 0, y: entries per data unit, z: entry count, w: unused
    ivec4 image;       // x: width, y: height, z: maximum steps per ray, w: unused (0)
};

BCC_NAMESPACE_END
#endif
