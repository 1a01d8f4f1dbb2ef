// interface.h - what the host and the shaders must agree on, declared once for GLSL, C++ and CMake:
// the codes of grids, voxel types and render modes, the reconstruction schemes and the render
// shader's feature sets (the pipelines that are compiled), descriptor bindings, specialisation
// constant ids and workgroup sizes. docs/shaders.md describes the whole interface.
//
// CMakeLists.txt reads the scheme and feature-set lists below at configure time (their entries,
// with numbers and names as written here, and the BCC_MODE_* and BCC_TARGET_FORMAT_* defines),
// and compiles one render module per scheme and feature set from them.
#ifndef BCCRAY_SHARED_INTERFACE_H
#define BCCRAY_SHARED_INTERFACE_H

// Grids (RenderParams.lattice.w; engine/lattice.hpp: Grid in this order).
#define BCC_GRID_CC 0
#define BCC_GRID_BCC 1

// Voxel types (RenderParams.features.w, the constant BCC_CONSTANT_VOXEL_TYPE): the volume's texel
// buffer is read as unsigned words and decoded, see voxel.h.
#define BCC_VOXEL_UINT8 0
#define BCC_VOXEL_UINT16 1
#define BCC_VOXEL_INT16 2
#define BCC_VOXEL_FLOAT32 3

// Shading (RenderParams.features.y): off, Blinn-Phong with the gradient of the reconstruction
// (composite.h: gradientAt), or with the gradient volume (the lattice gradients, engine/gradients.hpp)
// reconstructed by the scheme.
#define BCC_SHADING_NONE 0
#define BCC_SHADING_RECONSTRUCTION 1
#define BCC_SHADING_LATTICE 2

// selectChannel(c, level) channels (raymarch_interface.h): 0..3 the pre-classified colour and
// opacity, BCC_CHANNEL_GRADIENT + 0..2 the gradient volume's x, y, z.
#define BCC_CHANNEL_GRADIENT 4

// Render modes (RenderParams.features.x).
#define BCC_MODE_DVR 0
#define BCC_MODE_MIP 1
#define BCC_MODE_ISO 2

// The reconstruction schemes, in the order the command lists them (CC first, then BCC, each from
// the simplest to the most elaborate). Per scheme:
//  - index: its pipeline number (shaders are compiled with -DBCC_SCHEME=index), the value of
//    BCC_SCHEME_<ID> and of engine/render_setup.hpp's Scheme::<Enumerator>; 0..BCC_SCHEME_COUNT-1;
//  - ID: BCC_SCHEME_<ID>, and in lower case the name of its SPIR-V modules and of
//    -DBCCRAY_SPIRV_ONLY;
//  - the grid it reconstructs, and its name there (`bccray render --interp`);
//  - plane: plane-locked schemes sample only on the planes of a stack along the stack axis, every
//    `plane` lattice units (1, or 1/2 for the -mid variants); 0: free steps (--step);
//  - prefilter: 1 when it interpolates a coefficient volume instead of the samples
//    (engine/prefilter.hpp);
//  - box: 1 for the box splines, the schemes with an analytic gradient (recon_box.h; the only
//    modules that compile the generated tables).
// clang-format off
//        index ID                   Enumerator        grid          name              plane prefilter box
#define BCC_SCHEME_LIST(X_SCHEME) \
    X_SCHEME( 2, CC_NEAREST,         CCNearest,        BCC_GRID_CC,  "nearest",        0.0,  0,        0) \
    X_SCHEME( 0, CC_TRILINEAR,       CCTrilinear,      BCC_GRID_CC,  "trilinear",      0.0,  0,        0) \
    X_SCHEME( 3, CC_BILINEAR,        CCBilinear,       BCC_GRID_CC,  "bilinear",       1.0,  0,        0) \
    X_SCHEME( 4, CC_BILINEAR_MID,    CCBilinearMid,    BCC_GRID_CC,  "bilinear-mid",   0.5,  0,        0) \
    X_SCHEME(10, CC_CATMULL_ROM,     CCCatmullRom,     BCC_GRID_CC,  "catmull-rom",    0.0,  0,        0) \
    X_SCHEME(11, CC_BSPLINE,         CCBSpline,        BCC_GRID_CC,  "bspline",        0.0,  1,        0) \
    X_SCHEME( 5, BCC_NEAREST,        BCCNearest,       BCC_GRID_BCC, "nearest",        0.0,  0,        0) \
    X_SCHEME( 6, BCC_BILINEAR,       BCCBilinear,      BCC_GRID_BCC, "bilinear",       1.0,  0,        0) \
    X_SCHEME( 7, BCC_BILINEAR_MID,   BCCBilinearMid,   BCC_GRID_BCC, "bilinear-mid",   0.5,  0,        0) \
    X_SCHEME( 8, BCC_TRILINEAR,      BCCTrilinear,     BCC_GRID_BCC, "trilinear",      0.0,  0,        0) \
    X_SCHEME( 9, BCC_BARYCENTRIC,    BCCBarycentric,   BCC_GRID_BCC, "barycentric",    0.0,  0,        0) \
    X_SCHEME( 1, BCC_SHEARED,        BCCSheared,       BCC_GRID_BCC, "sheared",        0.0,  0,        0) \
    X_SCHEME(12, BCC_RADIAL_BSPLINE, BCCRadialBSpline, BCC_GRID_BCC, "radial-bspline", 0.0,  0,        0) \
    X_SCHEME(13, BCC_BOX_SPLINE,     BCCBoxSpline,     BCC_GRID_BCC, "box-spline",     0.0,  1,        1) \
    X_SCHEME(14, BCC_BOX_SPLINE_QI,  BCCBoxSplineQI,   BCC_GRID_BCC, "box-spline-qi",  0.0,  1,        1)
// clang-format on

// BCC_SCHEME_<ID> = index: constants (const int in GLSL, where a scheme's branches fold away).
#ifdef __cplusplus
#define BCC_SCHEME_X_CONSTANT(index, id, enumerator, grid, name, plane, prefilter, box) \
    inline constexpr int BCC_SCHEME_##id = index;
#else
#define BCC_SCHEME_X_CONSTANT(index, id, enumerator, grid, name, plane, prefilter, box) \
    const int BCC_SCHEME_##id = index;
#endif
BCC_SCHEME_LIST(BCC_SCHEME_X_CONSTANT)
#undef BCC_SCHEME_X_CONSTANT

#define BCC_SCHEME_X_ONE(index, id, enumerator, grid, name, plane, prefilter, box) +1
#define BCC_SCHEME_COUNT (0 BCC_SCHEME_LIST(BCC_SCHEME_X_ONE))

// Bit `index` set for each scheme whose property is nonzero, folded to one constant: a scheme's
// predicate is `((mask >> s) & 1) != 0`, constant where s is (BCC_SCHEME_BOX_MASK also in #if).
#define BCC_SCHEME_X_PLANE_BIT(index, id, enumerator, grid, name, plane, prefilter, box) | ((plane > 0.0 ? 1 : 0) << index)
#define BCC_SCHEME_X_BOX_BIT(index, id, enumerator, grid, name, plane, prefilter, box) | (box << index)
#define BCC_SCHEME_PLANE_MASK (0 BCC_SCHEME_LIST(BCC_SCHEME_X_PLANE_BIT))
#define BCC_SCHEME_BOX_MASK (0 BCC_SCHEME_LIST(BCC_SCHEME_X_BOX_BIT))

// The feature sets the render shader is compiled for, each a module per scheme (-DBCC_MODE=mode
// -DBCC_SHADING=shading -DBCC_PRECLASS=preclass): features that add reconstructions are
// compile-time, the others specialisation constants. Index: the module's number (host/spirv.hpp:
// raycastSpirv); combinations not listed have no module (mip is never shaded, pre-classification
// is dvr only).
// clang-format off
//          index mode          shading preclass
#define BCC_FEATURE_SET_LIST(X_FEATURES) \
    X_FEATURES(0, BCC_MODE_DVR, 0,      0) \
    X_FEATURES(1, BCC_MODE_DVR, 1,      0) \
    X_FEATURES(2, BCC_MODE_DVR, 0,      1) \
    X_FEATURES(3, BCC_MODE_DVR, 1,      1) \
    X_FEATURES(4, BCC_MODE_MIP, 0,      0) \
    X_FEATURES(5, BCC_MODE_ISO, 0,      0) \
    X_FEATURES(6, BCC_MODE_ISO, 1,      0)
// clang-format on

#define BCC_FEATURE_SET_X_ONE(index, mode, shading, preclass) +1
#define BCC_FEATURE_SET_COUNT (0 BCC_FEATURE_SET_LIST(BCC_FEATURE_SET_X_ONE))

// Descriptor bindings (set 0). The volume's samples are up to BCC_MAX_BRICKS uniform texel
// buffers (bricks.glsl): brick 0 at BCC_BINDING_VOLUME, bricks 1.. at the kernel's *_BRICKS
// binding onwards, after its other bindings.
#define BCC_BINDING_PARAMS 0  // RenderParams (params.h), render and probe
#define BCC_BINDING_VOLUME 1  // brick 0, render and probe
// shaders/raycast.comp
#define BCC_RAYCAST_BINDING_TF 2      // the transfer-function table, vec4 per entry
#define BCC_RAYCAST_BINDING_PIXELS 3  // vec4 per pixel
#define BCC_RAYCAST_BINDING_COUNTS 4  // uint per pixel: samples, then (after all pixels) cells leapt
#define BCC_RAYCAST_BINDING_CELLS 5   // float per macrocell (engine/macrocells.hpp)
#define BCC_RAYCAST_BINDING_GRADIENTS 6 // the lattice gradients, R32_UINT texels (engine/gradients.hpp)
#define BCC_RAYCAST_BINDING_PACKED 7  // packed neighbours: each sample's 2x2 quad of a plane, RGBA texels (raycast.comp)
#define BCC_RAYCAST_BINDING_BRICKS 8  // bricks 1..BCC_MAX_BRICKS-1
// shaders/probe.comp
#define BCC_PROBE_BINDING_POINTS 2  // vec4 per point (world xyz)
#define BCC_PROBE_BINDING_VALUES 3  // float per point
#define BCC_PROBE_BINDING_BRICKS 4  // bricks 1..BCC_MAX_BRICKS-1
// Hardware filtering (shaders/filtered.glsl): two sampler3D bindings after the bricks, read only by
// the filtered modules (a volume without the images leaves them unwritten).
#define BCC_RAYCAST_BINDING_FILTERED (BCC_RAYCAST_BINDING_BRICKS + BCC_MAX_BRICKS - 1)
#define BCC_PROBE_BINDING_FILTERED (BCC_PROBE_BINDING_BRICKS + BCC_MAX_BRICKS - 1)
#define BCC_FILTERED_IMAGES 2
// shaders/target.comp
#define BCC_TARGET_BINDING_PIXELS 0  // the render's pixels, vec4 each
#define BCC_TARGET_BINDING_IMAGE 1   // the application's storage image

// The schemes with a hardware-filtered path (shaders/filtered.glsl; CMakeLists.txt compiles their
// modules with -DBCC_FETCH_FILTERED for the feature sets without pre-classification).
#define BCC_SCHEME_FILTERED(s) ((s) == BCC_SCHEME_CC_TRILINEAR || (s) == BCC_SCHEME_BCC_SHEARED)

// Most texel buffers a volume may be split into (bricks.glsl declares this many bindings).
#define BCC_MAX_BRICKS 8

// Specialisation constant ids (layout(constant_id = ...); the host's VkSpecializationMapEntry
// constantID). One id space for all kernels; a kernel ignores the ids it does not declare.
#define BCC_CONSTANT_ADAPTIVE 0     // bool: adaptive refinement (P.sampling.x > 0), raycast
#define BCC_CONSTANT_STACK_AXIS 1   // int 0..2: the stack / shear axis (P.shear.x), raycast
#define BCC_CONSTANT_FETCH_ONLY 2   // bool: the fetch-bound variant (prelude.h: ilerp), raycast
#define BCC_CONSTANT_VOXEL_TYPE 3   // int BCC_VOXEL_* (P.features.w), raycast and probe
// 4..6: retired (mode, shading and pre-classification are feature sets); the host still fills them.
#define BCC_CONSTANT_JITTER 7       // bool: jittered ray starts (P.jitter.x), raycast
#define BCC_CONSTANT_SKIP 8         // bool: empty-space skipping (P.macro.w > 0), raycast
#define BCC_CONSTANT_BRICKS 9       // int 1..BCC_MAX_BRICKS: the volume's bricks, raycast and probe
#define BCC_CONSTANT_BRICK_SHIFT 10 // int: log2 of the samples per brick, raycast and probe
#define BCC_CONSTANT_LATTICE_GRADIENTS 11 // bool: shading from the lattice gradients (features.y == 2), raycast
#define BCC_CONSTANT_PACKED 12      // bool: the scheme reads the packed neighbours (VolumeUpload::packedNeighbours), raycast
#define BCC_CONSTANT_BLOCK 13       // bool: a block of the lattice (distributed rendering: P.storage, P.ownedMin), raycast
#define BCC_CONSTANT_COUNT 14       // ids 0..BCC_CONSTANT_COUNT-1

// Workgroup sizes (local_size_x/y; the host divides the dispatch by them).
#define BCC_RAYCAST_GROUP_SIZE 8  // raycast.comp and target.comp: 8x8 pixels
#define BCC_PROBE_GROUP_SIZE 64   // probe.comp: 64 points

// The storage-image formats of the target pass (shaders/target.comp, -DBCC_TARGET_FORMAT=n; the
// module is target_<name in lower case>).
#define BCC_TARGET_FORMAT_RGBA8 0
#define BCC_TARGET_FORMAT_RGBA16F 1
#define BCC_TARGET_FORMAT_RGBA32F 2

#ifdef __cplusplus
namespace bccray::sh {

// The feature set compiled for (mode, shading, pre-classification), -1 if none is.
constexpr int featureSetOf(int mode, bool shading, bool preclass)
{
#define BCC_FEATURE_SET_X_MATCH(index, m, s, p) \
    if (mode == m && int(shading) == s && int(preclass) == p) \
        return index;
    BCC_FEATURE_SET_LIST(BCC_FEATURE_SET_X_MATCH)
#undef BCC_FEATURE_SET_X_MATCH
    return -1;
}

// The lists are well formed: indices 0..count-1, each once.
constexpr int kSchemeListCount = BCC_SCHEME_COUNT; // (not expandable inside the list)
constexpr bool schemeIndicesDense()
{
    bool seen[kSchemeListCount] = {};
#define BCC_SCHEME_X_SEEN(index, id, enumerator, grid, name, plane, prefilter, box) \
    if (index < 0 || index >= kSchemeListCount || seen[index]) \
        return false; \
    seen[index] = true;
    BCC_SCHEME_LIST(BCC_SCHEME_X_SEEN)
#undef BCC_SCHEME_X_SEEN
    return true;
}
static_assert(schemeIndicesDense(), "BCC_SCHEME_LIST: every index 0..BCC_SCHEME_COUNT-1 exactly once");

constexpr bool featureSetIndicesInOrder()
{
    int next = 0;
#define BCC_FEATURE_SET_X_NEXT(index, m, s, p) \
    if (index != next++ || featureSetOf(m, s != 0, p != 0) != index) \
        return false;
    BCC_FEATURE_SET_LIST(BCC_FEATURE_SET_X_NEXT)
#undef BCC_FEATURE_SET_X_NEXT
    return true;
}
static_assert(featureSetIndicesInOrder(), "BCC_FEATURE_SET_LIST: indices 0, 1, ... in order, no combination twice");
// host/spirv.cpp.in numbers a render module scheme * 16 + feature set.
static_assert(BCC_FEATURE_SET_COUNT <= 16);

} // namespace bccray::sh
#endif

#endif
