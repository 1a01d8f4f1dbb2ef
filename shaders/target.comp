#version 450
// target.comp - the target pass of a render (host/renderer.hpp: RenderTarget): the frame's rgba32f
// pixels into the application's storage image. Compiled once per image format with
// -DBCC_TARGET_FORMAT=0 (rgba8: the bytes `bccray render` writes to its PNG, engine/image.cpp
// toRgba8), 1 (rgba16f) or 2 (rgba32f: the pixels as they are).

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#if BCC_TARGET_FORMAT == 0
layout(set = 0, binding = 1, rgba8) uniform writeonly image2D target;
#elif BCC_TARGET_FORMAT == 1
layout(set = 0, binding = 1, rgba16f) uniform writeonly image2D target;
#elif BCC_TARGET_FORMAT == 2
layout(set = 0, binding = 1, rgba32f) uniform writeonly image2D target;
#else
#error "BCC_TARGET_FORMAT must be 0, 1 or 2"
#endif

layout(std430, set = 0, binding = 0) readonly buffer ImageBuffer { vec4 pixels[]; };
layout(push_constant) uniform Extent { ivec2 size; } extent;

#if BCC_TARGET_FORMAT == 0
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
#if BCC_TARGET_FORMAT == 0
    imageStore(target, p, vec4(quantize(c.r), quantize(c.g), quantize(c.b), 1.0));
#else
    imageStore(target, p, c);
#endif
}
