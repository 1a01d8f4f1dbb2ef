#version 450
// raycast.comp - one invocation per pixel. Compiled once per reconstruction scheme and feature set
// with -DBCC_SCHEME=<BCC_SCHEME_*> -DBCC_MODE=<BCC_MODE_*> -DBCC_SHADING=0|1 -DBCC_PRECLASS=0|1
// (and optimised by glslang -Os, which inlines and drops the code a feature set does not use:
// lavapipe then builds a pipeline in a fraction of the time); the raymarch body and the schemes
// live in shared/ and are the same code the CPU reference runs.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

// Features that change little code are specialisation constants (host/renderer.cpp: Variant),
// those that add reconstructions are compile-time feature sets.
layout(constant_id = 0) const bool kAdaptive = false;
layout(constant_id = 1) const int kStackAxis = 2; // = P.shear.x
layout(constant_id = 2) const bool kFetchOnly = false;
layout(constant_id = 3) const int kVoxelType = 3;  // BCC_VOXEL_* = P.features.w
layout(constant_id = 7) const bool kJitter = false;   // P.jitter.x

#if !defined(BCC_MODE) || !defined(BCC_SHADING) || !defined(BCC_PRECLASS)
#error "BCC_MODE, BCC_SHADING and BCC_PRECLASS must be defined"
#endif
const int kMode = BCC_MODE;                 // = P.features.x
const bool kShading = BCC_SHADING != 0;     // = P.features.y
const bool kPreclass = BCC_PRECLASS != 0;   // = P.features.z
#define BCC_FETCH_ONLY_SWITCH kFetchOnly

#include "shared/prelude.h"
#include "shared/params.h"
#include "shared/voxel.h"

#ifndef BCC_SCHEME
#error "BCC_SCHEME must be defined"
#endif

layout(std430, set = 0, binding = 0) readonly buffer ParamsBuffer { RenderParams P; };
// The volume as an unsigned-integer texel buffer of its voxel type's width (see shared/voxel.h).
layout(set = 0, binding = 1) uniform usamplerBuffer voxels;
layout(std430, set = 0, binding = 2) readonly buffer TransferBuffer { vec4 tfTable[]; };
layout(std430, set = 0, binding = 3) writeonly buffer ImageBuffer { vec4 pixels[]; };
layout(std430, set = 0, binding = 4) writeonly buffer CountBuffer { uint sampleCounts[]; };

vec4 fetchTF(int entry) { return tfTable[entry]; }

#include "shared/classify.h"

// Pre-classification: what fetchVoxel() returns (shared/raymarch.h: reconstructChannel).
int gChannel = -1;
int gChannelLevel = 0;
void selectChannel(int c, int level)
{
    gChannel = c;
    gChannelLevel = level;
}

float fetchVoxel(int index)
{
    float v = decodeVoxel(texelFetch(voxels, index).r, kVoxelType);
    if (kPreclass && gChannel >= 0)
        return classifiedChannel(v, gChannel, gChannelLevel);
    return v;
}

int activeScheme() { return BCC_SCHEME; }
bool adaptiveEnabled() { return kAdaptive; }
int stackAxis() { return kStackAxis; }
int renderMode() { return kMode; }
bool shadingEnabled() { return kShading; }
bool preclassEnabled() { return kPreclass; }
bool jitterEnabled() { return kJitter; }

#include "shared/lattice.h"
#include "shared/recon_cc.h"
#include "shared/recon_bcc.h"
#include "shared/schemes.h"

float reconstructAt(vec3 q) { return reconstructScheme(BCC_SCHEME, q); }
float sampleWorld(vec3 p) { return reconstructAt(worldToLattice(p)); }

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
