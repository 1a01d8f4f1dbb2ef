// schemes.h - the scheme of a pipeline by number (BCC_SCHEME_*, interface.h). Shared by GLSL and
// C++. In a shader the scheme is a compile-time constant, so every branch here folds away and each
// pipeline contains its own scheme only.
//
// BCC_PIPELINE_SCHEME(s) is the scheme the functions below branch on: s itself in C++, and in a
// pipeline (GLSL, compiled with -DBCC_SCHEME) the constant BCC_SCHEME, whatever the argument. The
// branches are then constant in the SPIR-V that glslang writes, before any inlining, so that
// spirv-opt removes the other schemes' code first and inlines only this one's (CMakeLists.txt:
// BCCRAY_SPIRV_OPT_PASSES). Inlined first, every call site would carry every scheme, and the
// optimiser took 10-25 s per module instead of under one.
#ifndef BCCRAY_SHARED_SCHEMES_H
#define BCCRAY_SHARED_SCHEMES_H

#include "recon_cc.h"
#include "recon_bcc.h"
#include "recon_box.h"

#ifdef __cplusplus
#define BCC_PIPELINE_SCHEME(s) (s)
#else
#define BCC_PIPELINE_SCHEME(s) BCC_SCHEME
#endif

// Schemes that sample on the planes of a stack (interface.h: plane > 0).
BCC_INLINE bool schemePlaneLocked(int s_)
{
    const int s = BCC_PIPELINE_SCHEME(s_);
    return ((BCC_SCHEME_PLANE_MASK >> s) & 1) != 0;
}

// Reconstruction at lattice coordinates q. The stack axis of the plane schemes and the sheared
// scheme is stackAxis() (recon_interface.h), the shear signs come from P.shear.yz; both
// are chosen per view on the host.
BCC_INLINE float reconstructScheme(int s_, vec3 q)
{
    const int s = BCC_PIPELINE_SCHEME(s_);
    if (s == BCC_SCHEME_CC_NEAREST)
        return reconCCNearest(q);
    if (s == BCC_SCHEME_CC_TRILINEAR)
        return reconCCTrilinear(q);
    if (s == BCC_SCHEME_CC_BILINEAR || s == BCC_SCHEME_CC_BILINEAR_MID)
        return reconCCSlices(q, stackAxis());
    if (s == BCC_SCHEME_BCC_NEAREST)
        return reconBCCNearest(q);
    if (s == BCC_SCHEME_BCC_BILINEAR || s == BCC_SCHEME_BCC_BILINEAR_MID)
        return reconBCCPlanes(q, stackAxis());
    if (s == BCC_SCHEME_BCC_TRILINEAR)
        return reconBCCTrilinear(q);
    if (s == BCC_SCHEME_BCC_BARYCENTRIC)
        return reconBCCBarycentric(q);
    if (s == BCC_SCHEME_CC_CATMULL_ROM)
        return reconCCCatmullRom(q);
    if (s == BCC_SCHEME_CC_BSPLINE)
        return reconCCBSpline(q);
    if (s == BCC_SCHEME_BCC_RADIAL_BSPLINE)
        return reconBCCRadialBSpline(q);
    if (s == BCC_SCHEME_BCC_BOX_SPLINE || s == BCC_SCHEME_BCC_BOX_SPLINE_QI)
        return reconBCCBoxSpline(q);
    return reconBCCSheared(q, stackAxis(), P.shear.y, P.shear.z);
}

// Schemes with an analytic gradient (the box spline's derivative pieces); the others shade with
// central differences (composite.h: gradientAt).
BCC_INLINE bool schemeHasGradient(int s_)
{
    const int s = BCC_PIPELINE_SCHEME(s_);
    return ((BCC_SCHEME_BOX_MASK >> s) & 1) != 0;
}

// That gradient at lattice coordinates q, per lattice unit.
BCC_INLINE vec3 gradientScheme(int s_, vec3 q)
{
    const int s = BCC_PIPELINE_SCHEME(s_);
    if (s == BCC_SCHEME_BCC_BOX_SPLINE || s == BCC_SCHEME_BCC_BOX_SPLINE_QI)
        return gradBCCBoxSpline(q);
    return vec3(0.0f, 0.0f, 0.0f);
}

// Schemes whose central differences (composite.h: gradientAt) have a form that reads the six
// neighbours' samples together (ccTrilinearDifferences, bccShearedDifferences), with the same
// result.
BCC_INLINE bool schemeHasDifferences(int s_)
{
    const int s = BCC_PIPELINE_SCHEME(s_);
    return s == BCC_SCHEME_CC_TRILINEAR || s == BCC_SCHEME_BCC_SHEARED;
}

// Those differences at lattice coordinates q, f(q + e_i) - f(q - e_i) per axis.
BCC_INLINE vec3 differencesScheme(int s_, vec3 q)
{
    const int s = BCC_PIPELINE_SCHEME(s_);
    if (s == BCC_SCHEME_CC_TRILINEAR)
        return ccTrilinearDifferences(q);
    if (s == BCC_SCHEME_BCC_SHEARED)
        return bccShearedDifferences(q, stackAxis(), P.shear.y, P.shear.z);
    return vec3(0.0f, 0.0f, 0.0f);
}

#endif
