// voxel.h - decoding the volume's texel words. Shared by GLSL and C++.
//
// The volume is one uniform texel buffer read through a usamplerBuffer whatever its voxel type: the
// view's format is R8_UINT, R16_UINT or R32_UINT, and texelFetch returns the stored bits zero-extended.
// Integer types convert to float exactly (|v| < 2^24); float32 words are the float's bits.
#ifndef BCCRAY_SHARED_VOXEL_H
#define BCCRAY_SHARED_VOXEL_H

#include "params.h"

BCC_NAMESPACE_BEGIN

#ifdef __cplusplus
BCC_INLINE float uintBitsToFloat(uint w)
{
    return std::bit_cast<float>(w);
}
#endif

BCC_INLINE float decodeVoxel(uint word, int type)
{
    if (type == BCC_VOXEL_FLOAT32)
        return uintBitsToFloat(word);
    if (type == BCC_VOXEL_INT16)
        return float(int(word << 16u) >> 16); // sign-extend the low 16 bits
    return float(word);
}

// Component c (0: x, 1: y, 2: z) of a lattice gradient's word (engine/gradients.hpp): three 9-bit
// two's-complement mantissas m (x in bits 0-8, y 9-17, z 18-26) and a shared exponent e (bits
// 27-31), the component m * 2^(e - 38). Exact on every backend: a 9-bit integer times a power of
// two (2^-38 .. 2^-7, normal floats), built from its bits.
BCC_INLINE float decodeGradient(uint word, int c)
{
    int m = int(word << uint(23 - 9 * c)) >> 23;
    float scale = uintBitsToFloat(((word >> 27u) + 89u) << 23u);
    return float(m) * scale;
}

BCC_NAMESPACE_END
#endif
