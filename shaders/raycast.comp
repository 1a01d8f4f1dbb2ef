#version 450
// raycast.comp - one invocation per pixel. Compiled once per reconstruction scheme and feature set
// with -DBCC_SCHEME=<BCC_SCHEME_*> -DBCC_MODE=<BCC_MODE_*> -DBCC_SHADING=0|1 -DBCC_PRECLASS=0|1
// (and optimised by spirv-opt, CMakeLists.txt: BCCRAY_SPIRV_OPT_PASSES, which drops the code a
// feature set does not use and inlines the rest: lavapipe then builds a pipeline in a fraction of
// the time); the raymarch body and the schemes live in shared/ and are the same code the CPU
// reference runs.
#extension GL_GOOGLE_include_directive : require

#include "shared/interface.h"

layout(local_size_x = BCC_RAYCAST_GROUP_SIZE, local_size_y = BCC_RAYCAST_GROUP_SIZE, local_size_z = 1) in;

// Features that change little code are specialisation constants (host/pipelines.hpp: Variant),
// those that add reconstructions are compile-time feature sets (shared/interface.h).
layout(constant_id = BCC_CONSTANT_ADAPTIVE) const bool kAdaptive = false;
layout(constant_id = BCC_CONSTANT_STACK_AXIS) const int kStackAxis = 2; // = P.shear.x
layout(constant_id = BCC_CONSTANT_FETCH_ONLY) const bool kFetchOnly = false;
layout(constant_id = BCC_CONSTANT_JITTER) const bool kJitter = false;   // P.jitter.x
layout(constant_id = BCC_CONSTANT_SKIP) const bool kSkip = false;     // P.macro.w > 0
layout(constant_id = BCC_CONSTANT_LATTICE_GRADIENTS) const bool kLatticeGradients = false; // P.features.y == 2
layout(constant_id = BCC_CONSTANT_PACKED) const bool kPacked = false;   // the volume's packed neighbours
layout(constant_id = BCC_CONSTANT_BLOCK) const bool kBlock = false;     // a block of the lattice (P.storage, P.ownedMin)
// BCC_CONSTANT_VOXEL_TYPE, BCC_CONSTANT_BRICKS, BCC_CONSTANT_BRICK_SHIFT: the volume (bricks.glsl).

#if !defined(BCC_MODE) || !defined(BCC_SHADING) || !defined(BCC_PRECLASS)
#error "BCC_MODE, BCC_SHADING and BCC_PRECLASS must be defined"
#endif
const int kMode = BCC_MODE;                 // = P.features.x
const bool kShading = BCC_SHADING != 0;     // = P.features.y
const bool kPreclass = BCC_PRECLASS != 0;   // = P.features.z
#define BCC_FETCH_ONLY_SWITCH kFetchOnly

#include "shared/params.h"
#define BCC_BRICK_BINDING BCC_RAYCAST_BINDING_BRICKS
#include "bricks.glsl"

#ifndef BCC_SCHEME
#error "BCC_SCHEME must be defined"
#endif

// The parameter block: a uniform buffer (every member is a 16-byte vector, so std140 offsets equal
// std430's), copied into a private variable once per invocation. Read in place, lavapipe loads a
// storage-buffer member lane by lane with a bounds check at every use in the ray loop, and a
// uniform-buffer member at every use too; the private copy stays in registers (measured:
// docs/design.md#speed-on-lavapipe).
layout(std140, set = 0, binding = BCC_BINDING_PARAMS) uniform ParamsBuffer { RenderParams Pin; };
RenderParams P;
// BCC_BINDING_VOLUME and BCC_RAYCAST_BINDING_BRICKS..: the volume's bricks (bricks.glsl).
// The transfer-function table: RGBA32F texels (a texel fetch; lavapipe reads a storage buffer at a
// per-lane index lane by lane).
layout(set = 0, binding = BCC_RAYCAST_BINDING_TF) uniform samplerBuffer tfTable;
layout(std430, set = 0, binding = BCC_RAYCAST_BINDING_PIXELS) writeonly buffer ImageBuffer { vec4 pixels[]; };
// Per pixel: samples evaluated (first width*height entries), then blocks leapt over.
layout(std430, set = 0, binding = BCC_RAYCAST_BINDING_COUNTS) writeonly buffer CountBuffer { uint counts[]; };
// Per macrocell: what empty-space skipping tests (engine/macrocells.hpp).
layout(std430, set = 0, binding = BCC_RAYCAST_BINDING_CELLS) readonly buffer CellBuffer { float cells[]; };
// Per lattice sample: its gradient, xyz in one word (engine/gradients.hpp; voxel.h: decodeGradient),
// R32_UINT texels: lavapipe reads a 32-bit texel of 8 lanes with one gather, an RGBA16F texel lane
// by lane.
layout(set = 0, binding = BCC_RAYCAST_BINDING_GRADIENTS) uniform usamplerBuffer gradients;
// Packed neighbours (VolumeUpload::packedNeighbours): per stored sample the words of the quad that
// fetchQuad reads from it, each neighbour clamped to the stored samples; RGBA8, RGBA16 or RGBA32
// UINT as the voxel type. CC: (x, y), (x+1, y), (x, y+1), (x+1, y+1) in plane z. BCC: the copy for
// the view's stack axis, the next points of the sample's coset along the two axes after it
// (lattice.h: fetchQuadBCC), after a plane for the points below the lattice. One texel fetch
// instead of four per quad.
layout(set = 0, binding = BCC_RAYCAST_BINDING_PACKED) uniform usamplerBuffer packed;

// What the shared code needs from here (prototypes: a missing or mis-typed definition below fails
// the compile), then the shared code.
#include "shared/raymarch_interface.h"
#include "shared/raymarch.h"

vec4 fetchTF(int entry) { return texelFetch(tfTable, entry); }
float cellInfo(int index) { return cells[index]; }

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
    if (kLatticeGradients && gChannel >= BCC_CHANNEL_GRADIENT)
        return decodeGradient(texelFetch(gradients, index).x, gChannel - BCC_CHANNEL_GRADIENT);
    float v = fetchSample(index);
    if (kPreclass && gChannel >= 0)
        return classifiedChannel(v, gChannel, gChannelLevel);
    return v;
}

// BCC: where the packed copy of the view's stack axis begins (a copy per axis; set in main).
int gPackedBase = 0;
const bool kPackedCC = BCC_SCHEME == BCC_SCHEME_CC_TRILINEAR;

vec4 fetchQuad(int index, int db, int dc)
{
    if (kPacked && gChannel < 0) {
        int at = index;
        if (!kPackedCC) {
            // Each BCC copy begins with one plane below the lattice (host/upload.cpp:
            // packNeighbourQuads), so that the quads of the points just below it, whose step of two
            // planes along z the border cuts short (plane 0 and plane 1), have a texel too: a quad
            // from plane 0 whose z step is one plane is that plane's.
            ivec2 n = storedRows();
            int plane = n.x * n.y;
            int zStep = kStackAxis == 0 ? dc : (kStackAxis == 1 ? db : 0);
            at = gPackedBase + index + ((zStep == plane && index < plane) ? 0 : plane);
        }
        // The texel holds the neighbours wherever they exist; a corner clamped onto its own
        // sample (db or dc 0) takes that sample's word.
        uvec4 w = texelFetch(packed, at);
        float f00 = decodeVoxel(w.x, kVoxelType);
        float f10 = db == 0 ? f00 : decodeVoxel(w.y, kVoxelType);
        float f01 = dc == 0 ? f00 : decodeVoxel(w.z, kVoxelType);
        float f11 = db == 0 ? f01 : (dc == 0 ? f10 : decodeVoxel(w.w, kVoxelType));
        return vec4(f00, f10, f01, f11);
    }
    // The four texels by a loop, so that the pipeline's code holds fetchVoxel (and the brick
    // selection of fetchSample) once per quad: lavapipe translates and inlines this path before
    // kPacked removes it, and four copies per quad took most of a packed pipeline's build time
    // (CC trilinear shaded 327 -> 215 ms). It unrolls it where the path is live, and renders as
    // fast as with the four calls written out.
    vec4 r;
    for (int i = 0; i < 4; ++i)
        r[i] = fetchVoxel(index + (i & 1) * db + (i >> 1) * dc);
    return r;
}

int activeScheme() { return BCC_SCHEME; }
bool adaptiveEnabled() { return kAdaptive; }
int stackAxis() { return kStackAxis; }
bool storedBlock() { return kBlock; }
int renderMode() { return kMode; }
bool shadingEnabled() { return kShading; }
bool preclassEnabled() { return kPreclass; }
bool jitterEnabled() { return kJitter; }
bool skippingEnabled() { return kSkip; }
bool latticeGradientsEnabled() { return kShading && kLatticeGradients; }
bool schemeGradientEnabled() { return schemeHasGradient(BCC_SCHEME); }
#ifdef BCC_FETCH_FILTERED
// Hardware filtering (filtered.glsl): the value and its central differences (six filtered
// fetches) through the images; the lattice gradients' channels stay exact (their texel buffer).
#define BCC_FILTERED_BINDING BCC_RAYCAST_BINDING_FILTERED
#include "filtered.glsl"
bool schemeDifferencesEnabled() { return false; }
float reconstructAt(vec3 q) { return gChannel < 0 ? reconFiltered(q) : reconstructScheme(BCC_SCHEME, q); }
#else
bool schemeDifferencesEnabled() { return schemeHasDifferences(BCC_SCHEME); }
float reconstructAt(vec3 q) { return reconstructScheme(BCC_SCHEME, q); }
#endif
float sampleWorld(vec3 p) { return reconstructAt(worldToLattice(p)); }

void main()
{
    P = Pin;
    if (kPacked && !kPackedCC)
        gPackedBase = kStackAxis * (P.storage.x * P.storage.y * (P.storage.z + 1));
#if BCC_RAYCAST_GROUP_SIZE != 8
#error "the pixel order below is for 8x8 workgroups"
#endif
    // The workgroup's 8x8 pixels, each run of 8 invocations (one SIMD row on lavapipe) a 4x2 block:
    // rays close together stay in step (their lengths, leaps and terminations agree more than
    // along a row of 8); 0.91-0.93x on Colin27, 0.93-1.0x on ML (docs/design.md#speed-on-lavapipe).
    uint run = gl_LocalInvocationIndex >> 3u;
    uint lane = gl_LocalInvocationIndex & 7u;
    ivec2 pix = ivec2(gl_WorkGroupID.xy) * BCC_RAYCAST_GROUP_SIZE +
                ivec2(int((run & 1u) * 4u + (lane & 3u)), int((run >> 1u) * 2u + (lane >> 2u)));
    if (pix.x >= P.image.x || pix.y >= P.image.y)
        return;
    RayResult r = castRay(pix.x, pix.y);
    int index = pix.y * P.image.x + pix.x;
    pixels[index] = r.color;
    counts[index] = r.samples;
    counts[P.image.x * P.image.y + index] = r.leapt;
}
