// render_setup.hpp - schemes, camera and the parameter block of one render, built once here and
// handed unchanged to either backend (so both see bit-identical inputs).
#pragma once

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>
#include <string>
#include <string_view>

#include <bccray/shared/params.h>
#include <bccray/transfer_function.hpp>
#include <bccray/volume.hpp>

namespace bccray {

// The reconstruction schemes (shaders/shared/interface.h: BCC_SCHEME_LIST, their properties there);
// the value is the pipeline number BCC_SCHEME_<ID>.
enum class Scheme
{
#define BCC_SCHEME_X_ENUMERATOR(index, id, enumerator, grid, name, plane, prefilter, box) enumerator = index,
    BCC_SCHEME_LIST(BCC_SCHEME_X_ENUMERATOR)
#undef BCC_SCHEME_X_ENUMERATOR
};

inline constexpr int kSchemeCount = BCC_SCHEME_COUNT;

Grid schemeGrid(Scheme s);
std::string_view interpName(Scheme s);
// Plane-locked schemes sample only on the planes of a stack (and, for the -mid variants, halfway
// between them): their step follows from the plane spacing and the view, not from --step.
bool planeLocked(Scheme s);
// Every scheme: CC first, then BCC, each from the simplest to the most elaborate.
const std::vector<Scheme>& allSchemes();
// Schemes that interpolate a coefficient volume instead of the samples (CC bspline, BCC box-spline
// and box-spline-qi): render
// prefilterFor(vol, scheme) (<bccray/prefilter.hpp>), on either backend.
bool schemeNeedsPrefilter(Scheme s);
// The largest sum of |weight| of a scheme's reconstruction, whose weights sum to 1: 1 for convex
// combinations, 125/64 for the tensor-product Catmull-Rom (negative lobes). A reconstruction from
// samples in [c - h, c + h] lies in [c - L h, c + L h] (engine/macrocells.cpp widens ranges so).
double schemeWeightBound(Scheme s);
// "trilinear, sheared, ..." for a grid's help and error texts.
std::string schemeNames(Grid grid);
// The scheme named `interp` on `grid`, or why there is none.
Result<Scheme> findScheme(Grid grid, std::string_view interp);
// The default scheme of a grid: trilinear on CC, sheared trilinear on BCC.
Scheme defaultScheme(Grid grid);

// BCC_VOXEL_* of a voxel type (RenderParams.features.w; the shaders' kVoxelType).
int voxelCode(VoxelType t);

enum class RenderMode
{
    DVR = BCC_MODE_DVR, // direct volume rendering: composite the classified samples front to back
    MIP = BCC_MODE_MIP, // maximum intensity projection: the largest value along the ray, classified
    ISO = BCC_MODE_ISO, // the first crossing of an isovalue, refined and shaded
};
std::string_view modeName(RenderMode m); // "dvr", "mip", "iso"
std::optional<RenderMode> modeFromName(std::string_view name);

// Blinn-Phong under a headlight (the light at the eye); the normal is the gradient of the scheme's
// reconstruction: analytic for the box splines, else by central differences (one lattice unit
// apart on each axis).
// Where shading takes its normals from: the gradient of the reconstruction (central differences, six
// more reconstructions per shaded sample; the box splines' analytic gradient), or the lattice
// gradients (<bccray/gradients.hpp>: one gradient per sample, reconstructed by the scheme at the
// value's weights; faster, and within a tested bound of the default's image).
enum class Gradients
{
    Reconstruction,
    Lattice,
};
std::string_view gradientsName(Gradients g); // "reconstruction", "lattice"
std::optional<Gradients> gradientsFromName(std::string_view name);

struct Shading
{
    bool enabled = true;
    Gradients gradients = Gradients::Reconstruction;
    double ambient = 0.25;
    double diffuse = 0.65;
    double specular = 0.3;
    int shininess = 24; // an integer exponent (1..1024): powers by squaring are exact on both backends
};

struct Camera
{
    glm::dvec3 eye{0.0, -3.0, 0.0};
    glm::dvec3 center{0.0};
    glm::dvec3 up{0.0, 0.0, 1.0};
    double fovDeg = 30.0; // vertical field of view
};

// Orbit about the volume's box centre, z up: azimuth from +x towards +y, elevation from the xy
// plane towards +z, distance in multiples of the box's bounding radius.
struct OrbitView
{
    double azimuthDeg = 30.0;
    double elevationDeg = 35.0;
    double distance = 3.0;
    double fovDeg = 30.0;
};

Camera orbitCamera(const Volume& vol, const OrbitView& view);

// Shear plane and orientation for sheared trilinear (paper section 3.4): the stack axis is the
// largest |component| of the view direction (ties: the lower axis), and each of the other two axes
// is sheared with the sign of that component times the sign of the stack component (0 counts as +),
// so the sheared cell edges point as nearly along the ray as the lattice allows.
struct ShearFrame
{
    int axis = 2;
    int signB = 1; // sign for axis (axis+1)%3
    int signC = 1; // sign for axis (axis+2)%3
};

ShearFrame shearFrameFor(glm::dvec3 viewDir);

struct RenderSettings
{
    int width = 512;
    int height = 512;
    double step = 0.5;  // in equivalent CC voxels; ignored by plane-locked schemes
    // World length of one step unit, and of the slab that a transfer-function opacity refers to
    // (0: the lattice's equivalent CC spacing). Set it to compare lattices of different spacing
    // under one step and one opacity scale.
    double unitLength = 0.0;
    double ert = 0.99;  // early ray termination opacity; >= 1 disables it
    glm::dvec3 background{0.0};
    Camera camera;
    int maxSteps = BCC_MAX_STEPS_DEFAULT;
    // Forced stack/shear axis (0, 1, 2) and signs instead of the view's choice (paper Figure 8).
    std::optional<int> shearAxis;
    std::optional<glm::ivec2> shearSigns;
    // Adaptive depth sampling: bisect where consecutive samples differ by more than this (0: off),
    // at most adaptiveDepth times.
    double adaptiveThreshold = 0.0;
    int adaptiveDepth = 3;
    RenderMode mode = RenderMode::DVR;
    Shading shading;
    // dvr only: classify the lattice samples, then interpolate opacity-weighted colour and opacity
    // (instead of interpolating values, then classifying).
    bool preclassify = false;
    double isoValue = 0.5;                     // iso mode
    glm::dvec3 isoColor{0.85, 0.82, 0.75};     // iso mode: surface colour
    // Jittered ray starts: each ray's samples shift by a per-pixel pseudo-random fraction of the
    // step, the same for a seed (free-step schemes only).
    std::optional<std::uint32_t> jitterSeed;
    // Empty-space skipping (<bccray/macrocells.hpp>): rays leap over macrocells that cannot change
    // the image. The image is the same either way.
    bool skipEmpty = true;
    // Clipping, alike on both backends: a ray takes only the samples between where it enters and
    // leaves the clip box (world coordinates, min then max) and the kept side of every clip plane
    // ((a, b, c, d) keeps a x + b y + c z + d >= 0; at most BCC_MAX_CLIP_PLANES). The samples
    // taken are where they would be without clipping: inside the clipped region the image is the
    // same. Skipping honours it (rays leap to the clipped region).
    std::optional<std::pair<glm::dvec3, glm::dvec3>> clipBox;
    std::vector<glm::dvec4> clipPlanes;
};

namespace detail {
struct FrameAccess; // the library's own access to a frame's parameter block (engine/frame_access.hpp)
}

// A render prepared for one scheme (prepareFrame, prepareBlockFrame): what either backend renders.
// Its parameter block, and the scheme it was prepared for, are the library's: read them through
// the queries below.
struct Frame
{
    TfTable tf;          // adaptiveDepth + 1 levels, level L for a step of stepCC / 2^L
    double stepCC = 0.0; // the step actually used, in equivalent CC voxels (plane-locked: central ray)
    double stepWorld = 0.0;
    ShearFrame shear;
    // Vulkan backend only: render the scheme's fetch pattern without its interpolation arithmetic
    // (a benchmark reference; the image is not the scheme's).
    bool fetchBound = false;
    // Empty-space skipping: per macrocell, what the shader tests (dvr, iso: the distance map of
    // the occupancy, macrocellDistances(), negative where the cell is skipped; mip: each cell's
    // maximum, macrocellOccupancy()); empty when the frame does not skip (skipping()).
    std::vector<float> cells;

    Scheme scheme() const noexcept { return scheme_; } // the scheme it was prepared for
    int width() const noexcept { return params_.image.x; }
    int height() const noexcept { return params_.image.y; }
    RenderMode mode() const noexcept { return RenderMode(params_.features.x); }
    bool latticeGradients() const noexcept { return params_.features.y == BCC_SHADING_LATTICE; }
    // Whether rays leap over macrocells, and the macrocell grid's size along x, y, z (0 without).
    bool skipping() const noexcept { return params_.macro.w > 0; }
    glm::ivec3 macrocells() const noexcept { return skipping() ? glm::ivec3(params_.macro) : glm::ivec3(0); }

private:
    Scheme scheme_ = Scheme::CCTrilinear;
    sh::RenderParams params_{};
    friend struct detail::FrameAccess;
};

// What probing needs (probeFrame()): the volume's lattice and a shear frame; for probeCpu and
// Renderer::createProbe.
class ProbeFrame
{
public:
    ShearFrame shear() const noexcept { return {params_.shear.x, params_.shear.y, params_.shear.z}; }

private:
    sh::RenderParams params_{};
    friend struct detail::FrameAccess;
};

struct MacrocellGrid;

// The shear frame for a view direction with the settings' overrides applied: a forced axis keeps
// the signs the view would give for that axis unless signs are forced too.
ShearFrame shearFrameWithOverrides(glm::dvec3 viewDir, const RenderSettings& s);

// The frame for probing `vol` (its lattice and the shear frame; no camera or image).
ProbeFrame probeFrame(const Volume& vol, ShearFrame shear);

// Validates the settings (and the transfer function: TransferFunction::validate) against the
// volume and builds the frame for `scheme`. With skipping on,
// `cells` is the volume's macrocell grid (buildMacrocells(vol), or buildMacrocells(vol, scheme,
// axis) for the frame's stack axis, which skips more): pass it when rendering several frames of one
// volume, or leave it null and the narrowest is built here. Skipping stays off in a frame where
// no macrocell could be skipped.
Result<Frame> prepareFrame(const Volume& vol, const TransferFunction& tf, const RenderSettings& s,
                           Scheme scheme, const MacrocellGrid* cells = nullptr);

} // namespace bccray
