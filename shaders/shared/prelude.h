// prelude.h - the common subset of GLSL 4.50 and C++20 that shared code is written in.
//
// Every file under shaders/shared/ compiles both as GLSL (included by a compute shader) and as C++
// (included by engine/ code). Rules for shared code, because the two languages differ:
//  - float literals carry an `f` suffix (a bare 1.0 is a double in C++);
//  - no GLSL built-ins whose rounding differs between lavapipe and libm (exp, pow, normalize,
//    inversesqrt, mix, fract, dot); use the explicit helpers below, written in a fixed order;
//  - parity and halving of ints with `&` and `>>` (both arithmetic in GLSL and C++20), never `%`/`/`;
//  - `precise` on values whose rounding must match across backends (empty in C++, where
//    -ffp-contract=off gives the same guarantee);
//  - no recursion, pointers, references, templates or out-parameters: functions return values.
#ifndef BCCRAY_SHARED_PRELUDE_H
#define BCCRAY_SHARED_PRELUDE_H

#ifdef __cplusplus
#include <bit>
#include <cmath>
#include <cstdint>
#include <glm/glm.hpp>
#define precise
#define BCC_INLINE inline
#define BCC_NAMESPACE_BEGIN namespace bccray::sh {
#define BCC_NAMESPACE_END }
BCC_NAMESPACE_BEGIN
using glm::vec2;
using glm::vec3;
using glm::vec4;
using glm::ivec2;
using glm::ivec3;
using glm::ivec4;
using glm::uvec2;
using glm::uvec4;
using uint = std::uint32_t;
using glm::abs;
using glm::clamp;
using glm::floor;
using glm::max;
using glm::min;
using glm::ceil;
using std::sqrt;
// A float constant by its IEEE bit pattern (generated code: no decimal conversion that could round
// differently on the two sides).
#define BCC_K(bits) std::bit_cast<float>(std::uint32_t(bits))
#else
#define BCC_INLINE
#define BCC_NAMESPACE_BEGIN
#define BCC_NAMESPACE_END
#define BCC_K(bits) uintBitsToFloat(bits)
#endif

// a + t*(b - a), in this order on both backends (GLSL mix() may be lowered either way).
BCC_INLINE float lerpf(float a, float b, float t)
{
    precise float d = b - a;
    precise float r = a + t * d;
    return r;
}

// Interpolation inside a scheme. The render shader's fetch-bound variant (BCC_FETCH_ONLY_SWITCH, a
// specialisation constant there) replaces the weights by a plain mean, so that it fetches exactly
// what the scheme fetches, without the interpolation arithmetic (`bccray bench` reports it).
BCC_INLINE float ilerp(float a, float b, float t)
{
#ifdef BCC_FETCH_ONLY_SWITCH
    if (BCC_FETCH_ONLY_SWITCH)
        return (a + b) * 0.5f;
#endif
    return lerpf(a, b, t);
}

// wa*fa + wb*fb + wc*fc + wd*fd, in this order (the fetch-bound variant: the mean of f).
BCC_INLINE float iweighted4(float wa, float fa, float wb, float fb, float wc, float fc, float wd, float fd)
{
#ifdef BCC_FETCH_ONLY_SWITCH
    if (BCC_FETCH_ONLY_SWITCH)
        return ((fa + fb) + (fc + fd)) * 0.25f;
#endif
    precise float r0 = wa * fa + wb * fb;
    precise float r1 = r0 + wc * fc;
    precise float r = r1 + wd * fd;
    return r;
}

// A weight of a many-tap scheme (catmull-rom, bspline, radial-bspline); the fetch-bound variant
// replaces it by `even`, so that the scheme sums its fetches without computing weights.
BCC_INLINE float iweight(float w, float even)
{
#ifdef BCC_FETCH_ONLY_SWITCH
    if (BCC_FETCH_ONLY_SWITCH)
        return even;
#endif
#ifdef __cplusplus
    (void)even; // the CPU has no fetch-bound variant
#endif
    return w;
}

// Bilinear interpolation of a square's corners v(u, v) at t: along u first, then v.
BCC_INLINE float ibilerp(float v00, float v10, float v01, float v11, float tu, float tv)
{
    precise float x0 = ilerp(v00, v10, tu);
    precise float x1 = ilerp(v01, v11, tu);
    precise float r = ilerp(x0, x1, tv);
    return r;
}

// Trilinear interpolation of a cube's corners v(x, y, z) at t: x first, then y, then z.
BCC_INLINE float itrilerp(float v000, float v100, float v010, float v110, float v001, float v101, float v011,
                          float v111, vec3 t)
{
    precise float y0 = ibilerp(v000, v100, v010, v110, t.x, t.y);
    precise float y1 = ibilerp(v001, v101, v011, v111, t.x, t.y);
    precise float r = ilerp(y0, y1, t.z);
    return r;
}

BCC_INLINE float dot3(vec3 a, vec3 b)
{
    precise float r = (a.x * b.x + a.y * b.y) + a.z * b.z;
    return r;
}

// Correctly rounded on both sides: IEEE sqrt and division (lavapipe rounds both correctly).
BCC_INLINE vec3 normalize3(vec3 v)
{
    precise float len = sqrt(dot3(v, v));
    return vec3(v.x / len, v.y / len, v.z / len);
}

// clamp() that maps NaN to lo (GLSL's and glm's clamp pass NaN through, and a NaN converted to
// int is undefined).
BCC_INLINE float clampOrLow(float x, float lo, float hi)
{
    return x > lo ? (x < hi ? x : hi) : lo;
}

BCC_INLINE vec3 xyz(vec4 v)
{
    return vec3(v.x, v.y, v.z);
}

BCC_INLINE float maxComponent(vec3 v)
{
    return max(max(v.x, v.y), v.z);
}

BCC_INLINE float minComponent(vec3 v)
{
    return min(min(v.x, v.y), v.z);
}

BCC_NAMESPACE_END
#endif
