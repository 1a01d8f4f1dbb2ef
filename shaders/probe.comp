#version 450
// probe.comp - evaluates one scheme at a batch of world positions (`bccray probe`). Compiled once
// per scheme with -DBCC_SCHEME=<BCC_SCHEME_*>; the same shared code as the CPU's probeCpu(). With
// -DBCC_FETCH_FILTERED: the scheme's hardware-filtered path (filtered.glsl).
#extension GL_GOOGLE_include_directive : require

#include "shared/interface.h"

layout(local_size_x = BCC_PROBE_GROUP_SIZE, local_size_y = 1, local_size_z = 1) in;

#include "shared/params.h"
#define BCC_BRICK_BINDING BCC_PROBE_BINDING_BRICKS
#include "bricks.glsl"

#ifndef BCC_SCHEME
#error "BCC_SCHEME must be defined"
#endif

// P.image.x: points in the batch.
// The parameter block, a uniform buffer copied into a private variable (raycast.comp says why).
layout(std140, set = 0, binding = BCC_BINDING_PARAMS) uniform ParamsBuffer { RenderParams Pin; };
RenderParams P;
// BCC_BINDING_VOLUME and BCC_PROBE_BINDING_BRICKS..: the volume's bricks (bricks.glsl).
layout(std430, set = 0, binding = BCC_PROBE_BINDING_POINTS) readonly buffer PointBuffer { vec4 points[]; };
layout(std430, set = 0, binding = BCC_PROBE_BINDING_VALUES) writeonly buffer ValueBuffer { float values[]; };

// What the reconstructions need from here (prototypes), then the reconstructions.
#include "shared/recon_interface.h"
#include "shared/schemes.h"

float fetchVoxel(int index) { return fetchSample(index); }
vec4 fetchQuad(int index, int db, int dc)
{
    return vec4(fetchVoxel(index), fetchVoxel(index + db), fetchVoxel(index + dc), fetchVoxel(index + db + dc));
}
int stackAxis() { return P.shear.x; }
bool storedBlock() { return false; } // probes read whole lattices (probeParams)

#ifdef BCC_FETCH_FILTERED
#define BCC_FILTERED_BINDING BCC_PROBE_BINDING_FILTERED
#include "filtered.glsl"
float probeAt(vec3 q) { return reconFiltered(q); }
#else
float probeAt(vec3 q) { return reconstructScheme(BCC_SCHEME, q); }
#endif

void main()
{
    P = Pin;
    // Batches larger than one dispatch row wrap into y (maxComputeWorkGroupCount[0] is finite).
    uint index = gl_GlobalInvocationID.y * (gl_NumWorkGroups.x * uint(BCC_PROBE_GROUP_SIZE)) + gl_GlobalInvocationID.x;
    if (index >= uint(P.image.x))
        return;
    vec4 p = points[index];
    values[index] = probeAt(worldToLattice(vec3(p.x, p.y, p.z)));
}
