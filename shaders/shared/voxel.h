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

BCC_NAMESPACE_END
#endif
