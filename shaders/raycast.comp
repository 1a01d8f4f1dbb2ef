#version 450
// raycast.comp - one invocation per pixel. Compiled once per reconstruction scheme with
// -DBCC_SCHEME=<BCC_SCHEME_*>; the raymarch body and the schemes live in shared/ and are the
// same code the CPU reference runs.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

// Features a render may not use are specialisation constants, so a pipeline without them
// compiles them out (host/renderer.cpp: variants).
layout(constant_id = 0) const bool kAdaptive = false;
layout(constant_id = 1) const int kStackAxis = 2; // = P.shear.x
layout(constant_id = 2) const bool kFetchOnly = false;
#define BCC_FETCH_ONLY_SWITCH kFetchOnly

#include "shared/prelude.h"
#include "shared/params.h"

#ifndef BCC_SCHEME
#error "BCC_SCHEME must be defined"
#endif

layout(std430, set = 0, binding = 0) readonly buffer ParamsBuffer { RenderParams P; };
// The volume as an R32_SFLOAT texel buffer: texelFetch returns the stored float exactly.
layout(set = 0, binding = 1) uniform samplerBuffer voxels;
layout(std430, set = 0, binding = 2) readonly buffer TransferBuffer { vec4 tfTable[]; };
layout(std430, set = 0, binding = 3) writeonly buffer ImageBuffer { vec4 pixels[]; };
layout(std430, set = 0, binding = 4) writeonly buffer CountBuffer { uint sampleCounts[]; };

float fetchVoxel(int index) { return texelFetch(voxels, index).r; }
vec4 fetchTF(int entry) { return tfTable[entry]; }

int activeScheme() { return BCC_SCHEME; }
bool adaptiveEnabled() { return kAdaptive; }
int stackAxis() { return kStackAxis; }

#include "shared/lattice.h"
#include "shared/recon_cc.h"
#include "shared/recon_bcc.h"
#include "shared/schemes.h"

float sampleWorld(vec3 p) { return reconstructScheme(BCC_SCHEME, worldToLattice(p)); }

#include "shared/raymarch.h"

void main()
{
    ivec2 pix = ivec2(gl_GlobalInvocationID.xy);
    if (pix.x >= P.image.x || pix.y >= P.image.y)
        return;
    RayResult r = castRay(pix.x, pix.y);
    int index = pix.y * P.image.x + pix.x;
    pixels[index] = r.color;
    sampleCounts[index] = r.samples;
}
