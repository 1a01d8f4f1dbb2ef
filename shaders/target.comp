#version 450
// target.comp - the target pass of a render (<bccray/renderer.hpp>: RenderTarget): the frame's rgba32f
// pixels into the application's storage image. Compiled once per image format with
// -DBCC_TARGET_FORMAT=BCC_TARGET_FORMAT_RGBA8 (the bytes `bccray render` writes to its PNG,
// engine/image.cpp toRgba8), _RGBA16F or _RGBA32F (the pixels as they are), shared/interface.h.
#extension GL_GOOGLE_include_directive : require

#include "shared/interface.h"

layout(local_size_x = BCC_RAYCAST_GROUP_SIZE, local_size_y = BCC_RAYCAST_GROUP_SIZE, local_size_z = 1) in;

#if BCC_TARGET_FORMAT == BCC_TARGET_FORMAT_RGBA8
layout(set = 0, binding = BCC_TARGET_BINDING_IMAGE, rgba8) uniform writeonly image2D target;
#elif BCC_TARGET_FORMAT == BCC_TARGET_FORMAT_RGBA16F
layout(set = 0, binding = BCC_TARGET_BINDING_IMAGE, rgba16f) uniform writeonly image2D target;
#elif BCC_TARGET_FORMAT == BCC_TARGET_FORMAT_RGBA32F
layout(set = 0, binding = BCC_TARGET_BINDING_IMAGE, rgba32f) uniform writeonly image2D target;
#else
#error "BCC_TARGET_FORMAT must be one of BCC_TARGET_FORMAT_* (shared/interface.h)"
#endif

layout(std430, set = 0, binding = BCC_TARGET_BINDING_PIXELS) readonly buffer ImageBuffer { vec4 pixels[]; };
layout(push_constant) uniform Extent { ivec2 size; } extent;

#if BCC_TARGET_FORMAT == BCC_TARGET_FORMAT_RGBA8
// round(clamp(x, 0, 1) * 255) as toRgba8 computes it (no contraction: precise), stored as q / 255,
// which the UNORM conversion takes back to q whichever of the two nearest values it rounds to.
float quantize(float x)
{
    precise float c = clamp(x, 0.0, 1.0);
    precise float q = floor(c * 255.0 + 0.5);
    return q / 255.0;
}
#endif

void main()
{
    const ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= extent.size.x || p.y >= extent.size.y)
        return;
    const vec4 c = pixels[p.y * extent.size.x + p.x];
#if BCC_TARGET_FORMAT == BCC_TARGET_FORMAT_RGBA8
    imageStore(target, p, vec4(quantize(c.r), quantize(c.g), quantize(c.b), 1.0));
#else
    imageStore(target, p, c);
#endif
}
