// bricks.glsl - the volume's samples as up to BCC_MAX_BRICKS uniform texel buffers (GLSL only; the
// CPU reads the samples from one array).
//
// A texel buffer holds at most maxTexelBufferElements samples (2^27 on lavapipe), so a larger
// volume is split by linear index into bricks of 2^kBrickShift samples each: brick b holds samples
// [b << kBrickShift, (b + 1) << kBrickShift). Brick 0 is at BCC_BINDING_VOLUME, bricks 1.. at bindings
// BCC_BRICK_BINDING + 0.. (the descriptors of unused bricks repeat brick 0). kBricks and
// kBrickShift are specialisation constants: a volume of one brick reads it without a branch, and
// so is the voxel type. The including side defines BCC_BRICK_BINDING first.
#ifndef BCCRAY_BRICKS_GLSL
#define BCCRAY_BRICKS_GLSL

#include "shared/voxel.h"

#ifndef BCC_BRICK_BINDING
#error "define BCC_BRICK_BINDING (the kernel's first binding of bricks 1..) before including bricks.glsl"
#endif

#if BCC_MAX_BRICKS != 8
#error "bricks.glsl declares 8 bricks: BCC_MAX_BRICKS (shared/interface.h) must be 8"
#endif

// BCC_VOXEL_* (P.features.w).
layout(constant_id = BCC_CONSTANT_VOXEL_TYPE) const int kVoxelType = BCC_VOXEL_FLOAT32;
layout(constant_id = BCC_CONSTANT_BRICKS) const int kBricks = 1;
layout(constant_id = BCC_CONSTANT_BRICK_SHIFT) const int kBrickShift = 30;

layout(set = 0, binding = BCC_BINDING_VOLUME) uniform usamplerBuffer brick0;
layout(set = 0, binding = BCC_BRICK_BINDING + 0) uniform usamplerBuffer brick1;
layout(set = 0, binding = BCC_BRICK_BINDING + 1) uniform usamplerBuffer brick2;
layout(set = 0, binding = BCC_BRICK_BINDING + 2) uniform usamplerBuffer brick3;
layout(set = 0, binding = BCC_BRICK_BINDING + 3) uniform usamplerBuffer brick4;
layout(set = 0, binding = BCC_BRICK_BINDING + 4) uniform usamplerBuffer brick5;
layout(set = 0, binding = BCC_BRICK_BINDING + 5) uniform usamplerBuffer brick6;
layout(set = 0, binding = BCC_BRICK_BINDING + 6) uniform usamplerBuffer brick7;

// The stored word of sample `index` (see voxel.h for its decoding).
uint fetchWord(int index)
{
    if (kBricks == 1)
        return texelFetch(brick0, index).r;
    int b = index >> kBrickShift;
    int i = index - (b << kBrickShift);
    if (b == 0)
        return texelFetch(brick0, i).r;
    if (b == 1)
        return texelFetch(brick1, i).r;
    if (b == 2)
        return texelFetch(brick2, i).r;
    if (b == 3)
        return texelFetch(brick3, i).r;
    if (b == 4)
        return texelFetch(brick4, i).r;
    if (b == 5)
        return texelFetch(brick5, i).r;
    if (b == 6)
        return texelFetch(brick6, i).r;
    return texelFetch(brick7, i).r;
}

float fetchSample(int index)
{
    return decodeVoxel(fetchWord(index), kVoxelType);
}

#endif
