#include "frame_access.hpp"
#include "render_setup.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <cmath>
#include <numbers>

#include "macrocells.hpp"

namespace bccray {

namespace {

// The schemes in the order of BCC_SCHEME_LIST (shaders/shared/interface.h), the command's order.
struct SchemeEntry
{
    Scheme scheme;
    Grid grid;
    std::string_view name;
    double planeStep; // plane-locked: lattice units between samples along the stack axis; else 0
    bool prefilter;
};
constexpr SchemeEntry kSchemes[] = {
#define BCC_SCHEME_X_ENTRY(index, id, enumerator, grid, name, plane, prefilter, box) \
    {Scheme::enumerator, grid == BCC_GRID_CC ? Grid::CC : Grid::BCC, name, plane, prefilter != 0},
    BCC_SCHEME_LIST(BCC_SCHEME_X_ENTRY)
#undef BCC_SCHEME_X_ENTRY
};
static_assert(std::size(kSchemes) == BCC_SCHEME_COUNT);

// A scheme's entry; an unknown value (an int cast to Scheme) gets "?" on CC, no plane step.
const SchemeEntry& entryOf(Scheme s)
{
    static constexpr SchemeEntry kUnknown{Scheme(-1), Grid::CC, "?", 0.0, false};
    for (const auto& e : kSchemes)
        if (e.scheme == s)
            return e;
    return kUnknown;
}

// std430 layout of the parameter block as the shaders see it: 16-byte members, no padding.
#define BCC_CHECK_OFFSET(member, index) static_assert(offsetof(sh::RenderParams, member) == 16 * (index))
BCC_CHECK_OFFSET(eye, 0);
BCC_CHECK_OFFSET(startDx, 1);
BCC_CHECK_OFFSET(startDy, 2);
BCC_CHECK_OFFSET(rayOrigin, 3);
BCC_CHECK_OFFSET(rayDx, 4);
BCC_CHECK_OFFSET(rayDy, 5);
BCC_CHECK_OFFSET(boxMin, 6);
BCC_CHECK_OFFSET(boxMax, 7);
BCC_CHECK_OFFSET(latticeOrigin, 8);
BCC_CHECK_OFFSET(latticeScale, 9);
BCC_CHECK_OFFSET(lattice, 10);
BCC_CHECK_OFFSET(shear, 11);
BCC_CHECK_OFFSET(background, 12);
BCC_CHECK_OFFSET(tfDomain, 13);
BCC_CHECK_OFFSET(sampling, 14);
BCC_CHECK_OFFSET(image, 15);
BCC_CHECK_OFFSET(shading, 16);
BCC_CHECK_OFFSET(surface, 17);
BCC_CHECK_OFFSET(features, 18);
BCC_CHECK_OFFSET(jitter, 19);
BCC_CHECK_OFFSET(macro, 20);
BCC_CHECK_OFFSET(clipMin, 21);
BCC_CHECK_OFFSET(clipMax, 22);
BCC_CHECK_OFFSET(userClipMin, 23);
BCC_CHECK_OFFSET(userClipMax, 24);
BCC_CHECK_OFFSET(clipPlane0, 25);
BCC_CHECK_OFFSET(clipPlane5, 30);
BCC_CHECK_OFFSET(storage, 31);
BCC_CHECK_OFFSET(storageOrigin, 32);
BCC_CHECK_OFFSET(cellShift, 33);
BCC_CHECK_OFFSET(ownedMin, 34);
BCC_CHECK_OFFSET(ownedMax, 35);
#undef BCC_CHECK_OFFSET
static_assert(sizeof(sh::RenderParams) == 16 * (30 + BCC_MAX_CLIP_PLANES));

constexpr std::string_view kModeNames[] = {"dvr", "mip", "iso"};

double planeStepOf(Scheme s)
{
    return entryOf(s).planeStep;
}

glm::vec4 v4(glm::dvec3 v, double w = 0.0)
{
    return glm::vec4(float(v.x), float(v.y), float(v.z), float(w));
}

bool finite3(glm::dvec3 v)
{
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

} // namespace

int voxelCode(VoxelType t)
{
    switch (t) {
    case VoxelType::UInt8: return BCC_VOXEL_UINT8;
    case VoxelType::UInt16: return BCC_VOXEL_UINT16;
    case VoxelType::Int16: return BCC_VOXEL_INT16;
    case VoxelType::Float32: return BCC_VOXEL_FLOAT32;
    }
    return BCC_VOXEL_FLOAT32;
}

std::string_view modeName(RenderMode m)
{
    const int i = int(m);
    return i >= 0 && i < 3 ? kModeNames[i] : "?";
}

std::optional<RenderMode> modeFromName(std::string_view name)
{
    for (int i = 0; i < 3; ++i)
        if (kModeNames[i] == name)
            return RenderMode(i);
    return std::nullopt;
}

std::string_view gradientsName(Gradients g)
{
    return g == Gradients::Lattice ? "lattice" : "reconstruction";
}

std::optional<Gradients> gradientsFromName(std::string_view name)
{
    if (name == "reconstruction")
        return Gradients::Reconstruction;
    if (name == "lattice")
        return Gradients::Lattice;
    return std::nullopt;
}

Grid schemeGrid(Scheme s)
{
    return entryOf(s).grid;
}

std::string_view interpName(Scheme s)
{
    return entryOf(s).name;
}

bool planeLocked(Scheme s)
{
    return planeStepOf(s) > 0.0;
}

const std::vector<Scheme>& allSchemes()
{
    static const std::vector<Scheme> all = [] {
        std::vector<Scheme> v;
        for (const auto& e : kSchemes)
            v.push_back(e.scheme);
        return v;
    }();
    return all;
}

bool schemeNeedsPrefilter(Scheme s)
{
    return entryOf(s).prefilter;
}

double schemeWeightBound(Scheme s)
{
    // Per axis: 1 - 2 (w0 + w3) = 1 + t - t^2 <= 5/4 at t = 1/2 (shaders/shared/recon_cc.h).
    return s == Scheme::CCCatmullRom ? 125.0 / 64.0 : 1.0;
}

std::string schemeNames(Grid grid)
{
    std::string names;
    for (const auto& e : kSchemes)
        if (e.grid == grid)
            names += (names.empty() ? "" : ", ") + std::string(e.name);
    return names;
}

Result<Scheme> findScheme(Grid grid, std::string_view interp)
{
    for (const auto& e : kSchemes)
        if (e.grid == grid && e.name == interp)
            return e.scheme;
    return fail("interp '" + std::string(interp) + "' is not available on grid " +
                std::string(gridName(grid)) + " (available: " + schemeNames(grid) + ")");
}

Scheme defaultScheme(Grid grid)
{
    return grid == Grid::CC ? Scheme::CCTrilinear : Scheme::BCCSheared;
}

Camera orbitCamera(const Volume& vol, const OrbitView& view)
{
    constexpr double deg = std::numbers::pi / 180.0;
    const double az = view.azimuthDeg * deg, el = view.elevationDeg * deg;
    const glm::dvec3 dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    Camera cam;
    cam.center = vol.boxCenter();
    cam.eye = cam.center + dir * (view.distance * vol.boundingRadius());
    // Looking straight down or up, z cannot be "up": use the direction of azimuth + 90 degrees.
    cam.up = std::abs(std::cos(el)) < 1e-9 ? glm::dvec3(-std::sin(az), std::cos(az), 0.0)
                                           : glm::dvec3(0.0, 0.0, 1.0);
    cam.fovDeg = view.fovDeg;
    return cam;
}

ShearFrame shearFrameFor(glm::dvec3 d)
{
    const glm::dvec3 a = glm::abs(d);
    ShearFrame f;
    f.axis = (a.x >= a.y && a.x >= a.z) ? 0 : (a.y >= a.z ? 1 : 2);
    const int b = (f.axis + 1) % 3, c = (f.axis + 2) % 3;
    const double sA = d[f.axis] < 0.0 ? -1.0 : 1.0;
    f.signB = d[b] * sA < 0.0 ? -1 : 1;
    f.signC = d[c] * sA < 0.0 ? -1 : 1;
    return f;
}

ShearFrame shearFrameWithOverrides(glm::dvec3 d, const RenderSettings& s)
{
    ShearFrame f = shearFrameFor(d);
    if (s.shearAxis) {
        f.axis = *s.shearAxis;
        const int b = (f.axis + 1) % 3, c = (f.axis + 2) % 3;
        const double sA = d[f.axis] < 0.0 ? -1.0 : 1.0;
        f.signB = d[b] * sA < 0.0 ? -1 : 1;
        f.signC = d[c] * sA < 0.0 ? -1 : 1;
    }
    if (s.shearSigns) {
        f.signB = s.shearSigns->x;
        f.signC = s.shearSigns->y;
    }
    return f;
}

ProbeFrame probeFrame(const Volume& vol, ShearFrame shear)
{
    ProbeFrame at;
    sh::RenderParams& P = detail::paramsOf(at);
    P.latticeOrigin = v4(vol.lattice.origin);
    P.latticeScale = v4(vol.lattice.latticeScale());
    P.lattice = glm::ivec4(vol.lattice.dims, vol.lattice.grid == Grid::CC ? BCC_GRID_CC : BCC_GRID_BCC);
    P.storage = glm::ivec4(vol.lattice.dims, 0); // the whole lattice (a block: distributed.cpp)
    P.shear = glm::ivec4(shear.axis, shear.signB, shear.signC, 0);
    return at;
}

// dvr and iso skip only where at least one macrocell in this many can be skipped.
constexpr std::size_t kMinSkippable = 20;
// dvr and iso march through gaps of skippable cells between occupied ones that are at most this
// many samples wide (shared/skipping.h: crossCubes; docs/design.md#empty-space-skipping).
constexpr double kShortGapSamples = 16.0;

Result<Frame> prepareFrame(const Volume& vol, const TransferFunction& tf, const RenderSettings& s,
                           Scheme scheme, const MacrocellGrid* cells)
{
    if (schemeGrid(scheme) != vol.lattice.grid)
        return fail("scheme '" + std::string(interpName(scheme)) + "' needs a " +
                    std::string(gridName(schemeGrid(scheme))) + " volume");
    if (vol.sampleCount() != vol.lattice.sampleCount() || vol.sampleCount() == 0)
        return fail("volume data does not match its lattice");
    if (auto e = tf.validate(); !e)
        return e.failure();
    const Shading& sh = s.shading;
    if (s.mode != RenderMode::DVR && s.mode != RenderMode::MIP && s.mode != RenderMode::ISO)
        return fail("unknown render mode");
    for (double k : {sh.ambient, sh.diffuse, sh.specular})
        if (!(std::isfinite(k) && k >= 0.0 && k <= 10.0))
            return fail("ambient, diffuse and specular coefficients must lie in [0, 10]");
    if (sh.shininess < 1 || sh.shininess > 1024)
        return fail("shininess must be an integer in 1..1024");
    if (s.preclassify && s.mode != RenderMode::DVR)
        return fail("pre-classification applies to dvr mode only");
    if (s.adaptiveThreshold > 0.0 && s.mode != RenderMode::DVR)
        return fail("adaptive sampling applies to dvr mode only");
    if (s.mode == RenderMode::ISO && !(std::isfinite(s.isoValue) && std::abs(s.isoValue) < 1e30))
        return fail("isovalue must be a finite number");
    for (int c = 0; c < 3; ++c)
        if (!(s.isoColor[c] >= 0.0 && s.isoColor[c] <= 1.0))
            return fail("surface colour components must lie in [0, 1]");
    if (s.jitterSeed && planeLocked(scheme))
        return fail("jitter applies to free-step schemes only: '" + std::string(interpName(scheme)) +
                    "' samples on the lattice's planes");
    if (s.width < 1 || s.height < 1 || s.width > 16384 || s.height > 16384)
        return fail("image size must be between 1x1 and 16384x16384");
    if (std::int64_t(s.width) * s.height > (std::int64_t(1) << 26))
        return fail("image of " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                    " exceeds the limit of 2^26 pixels (8192x8192)");
    if (!(std::isfinite(s.step) && s.step >= 1e-3 && s.step <= 1e3))
        return fail("step must lie between 0.001 and 1000 equivalent CC voxels");
    if (!(s.ert > 0.0) || !std::isfinite(s.ert))
        return fail("ert must be a positive number (1 disables early ray termination)");
    if (s.maxSteps < 1)
        return fail("maximum step count must be positive");
    if (s.shearAxis && (*s.shearAxis < 0 || *s.shearAxis > 2))
        return fail("shear axis must be x, y or z");
    if (s.shearSigns && (std::abs(s.shearSigns->x) != 1 || std::abs(s.shearSigns->y) != 1))
        return fail("shear signs must be +1 or -1");
    if (!(std::isfinite(s.adaptiveThreshold) && s.adaptiveThreshold >= 0.0))
        return fail("adaptive threshold must be a non-negative number");
    if (s.adaptiveDepth < 1 || s.adaptiveDepth > BCC_MAX_REFINE_DEPTH)
        return fail("adaptive depth must lie in 1.." + std::to_string(BCC_MAX_REFINE_DEPTH));
    for (int c = 0; c < 3; ++c)
        if (!(s.background[c] >= 0.0 && s.background[c] <= 1.0))
            return fail("background components must lie in [0, 1]");
    if (s.clipBox) {
        const auto& [lo, hi] = *s.clipBox;
        if (!finite3(lo) || !finite3(hi) || !(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z) ||
            std::max(glm::length(lo), glm::length(hi)) > 1e30)
            return fail("the clip box must be finite, within 1e30, with each minimum below its maximum");
    }
    if (s.clipPlanes.size() > BCC_MAX_CLIP_PLANES)
        return fail("at most " + std::to_string(BCC_MAX_CLIP_PLANES) + " clip planes, got " +
                    std::to_string(s.clipPlanes.size()));
    for (std::size_t i = 0; i < s.clipPlanes.size(); ++i) {
        const glm::dvec4& pl = s.clipPlanes[i];
        const double n = glm::length(glm::dvec3(pl));
        if (!finite3(glm::dvec3(pl)) || !std::isfinite(pl.w) || !(n > 1e-12) || n > 1e30 || std::abs(pl.w) > 1e30)
            return fail("clip plane " + std::to_string(i + 1) + " must be finite (within 1e30) with a non-zero normal");
    }
    const Camera& cam = s.camera;
    if (!finite3(cam.eye) || !finite3(cam.center) || !finite3(cam.up))
        return fail("camera position, centre and up must be finite");
    if (!(cam.fovDeg > 0.0 && cam.fovDeg < 180.0))
        return fail("field of view must lie strictly between 0 and 180 degrees");
    const glm::dvec3 view = cam.center - cam.eye;
    if (glm::length(view) == 0.0)
        return fail("camera eye and centre coincide");
    if (!std::isfinite(glm::length(view)) || glm::length(view) > 1e7 * std::max(1.0, vol.boundingRadius()))
        return fail("camera is too far from the volume (more than 1e7 bounding radii)");
    const glm::dvec3 f = glm::normalize(view);
    const glm::dvec3 side = glm::cross(f, cam.up);
    if (glm::length(side) < 1e-9 * glm::length(cam.up) || glm::length(cam.up) == 0.0)
        return fail("camera up vector is parallel to the view direction");
    const glm::dvec3 r = glm::normalize(side);
    const glm::dvec3 u = glm::cross(r, f);
    const double hh = std::tan(0.5 * cam.fovDeg * std::numbers::pi / 180.0);
    const double hw = hh * double(s.width) / double(s.height);

    const glm::dvec3 eq = vol.lattice.ccEquivalentSpacing();
    if (!(std::isfinite(s.unitLength) && s.unitLength >= 0.0))
        return fail("unit length must be a non-negative number");
    const double eqMin = s.unitLength > 0.0 ? s.unitLength : std::min({eq.x, eq.y, eq.z});
    Frame fr;
    detail::FrameAccess::setScheme(fr, scheme);
    fr.shear = shearFrameWithOverrides(f, s);
    const double planeStep = planeStepOf(scheme);
    if (planeStep > 0.0) {
        // The central ray crosses planes q_A = n*h every h/(scale_A*|f_A|) world units.
        const double fa = std::abs(f[fr.shear.axis]);
        if (fa < 0.05)
            return fail("the view is (nearly) parallel to the planes of stack axis " +
                        std::string(1, "xyz"[fr.shear.axis]) +
                        ": plane-locked schemes need a view component of at least 0.05 along it");
        fr.stepWorld = planeStep / (vol.lattice.latticeScale()[fr.shear.axis] * fa);
        fr.stepCC = fr.stepWorld / eqMin;
    } else {
        fr.stepCC = s.step;
        fr.stepWorld = s.step * eqMin;
    }
    // A ray through the box must fit the step budget, or it would be cut off silently. The most
    // sample positions a ray can have: free steps, a chord of length l holds floor(l / step) + 1
    // (both ends on positions), l <= the box diagonal; plane-locked, a ray crosses at most the
    // box's extent along the stack axis over the plane step, plus one - whatever its direction,
    // where the central ray's step (stepWorld) undercounts the rays more nearly along the axis.
    const double longest =
        (planeStep > 0.0
             ? (vol.boxMax[fr.shear.axis] - vol.boxMin[fr.shear.axis]) * vol.lattice.latticeScale()[fr.shear.axis] /
                   planeStep
             : glm::length(vol.boxMax - vol.boxMin) / fr.stepWorld) +
        1.0;
    if (longest > double(s.maxSteps))
        return fail("step " + std::to_string(fr.stepCC) + " needs up to " + std::to_string(std::llround(longest)) +
                    " samples along a ray through the box, more than the limit of " + std::to_string(s.maxSteps));
    const bool adaptive = s.adaptiveThreshold > 0.0;
    const int levels = adaptive ? s.adaptiveDepth + 1 : 1;
    for (int level = 0; level < levels; ++level) {
        // mip and iso show one sample's classification: its opacity is the table's own, as for a
        // step of one unit.
        const double stepUnits = s.mode == RenderMode::DVR ? fr.stepCC / double(1 << level) : 1.0;
        TfTable t = tf.tabulate(stepUnits);
        if (level == 0)
            fr.tf = t;
        else
            fr.tf.entries.insert(fr.tf.entries.end(), t.entries.begin(), t.entries.end());
    }
    const int entriesPerLevel = int(fr.tf.entries.size()) / levels;

    sh::RenderParams& P = detail::paramsOf(fr);
    // The ray through pixel point (x, y) has the unnormalised direction d(x, y) = corner + x*dx + y*dy,
    // whose component along f is 1. It starts at eye + d0*d(x, y), on the plane at depth d0 along f:
    // in front of the whole box, so nothing is clipped away, and near it, so positions stay small
    // in float whatever the camera's distance (d0 = 0 when the eye is close or inside).
    const glm::dvec3 corner = f - hw * r + hh * u;
    const glm::dvec3 dx = (2.0 * hw / s.width) * r;
    const glm::dvec3 dy = (-2.0 * hh / s.height) * u;
    const double depth = glm::dot(vol.boxCenter() - cam.eye, f) - 1.01 * vol.boundingRadius();
    const double d0 = depth > 4.0 * vol.boundingRadius() ? depth : 0.0;
    P.eye = v4(cam.eye + d0 * corner);
    P.startDx = v4(d0 * dx);
    P.startDy = v4(d0 * dy);
    P.rayOrigin = v4(corner);
    P.rayDx = v4(dx);
    P.rayDy = v4(dy);
    P.boxMin = v4(vol.boxMin, fr.stepWorld);
    P.boxMax = v4(vol.boxMax, s.ert >= 1.0 ? 2.0 : s.ert);
    P.latticeOrigin = v4(vol.lattice.origin);
    P.latticeScale = v4(vol.lattice.latticeScale());
    P.lattice = glm::ivec4(vol.lattice.dims, vol.lattice.grid == Grid::CC ? BCC_GRID_CC : BCC_GRID_BCC);
    P.storage = glm::ivec4(vol.lattice.dims, 0); // the whole lattice (a block: distributed.cpp)
    P.shear = glm::ivec4(fr.shear.axis, fr.shear.signB, fr.shear.signC, 0);
    P.background = glm::vec4(glm::vec3(s.background), 1.0f);
    P.tfDomain = glm::vec4(fr.tf.start, fr.tf.perUnit, float(entriesPerLevel), 0.0f);
    P.sampling = glm::vec4(float(s.adaptiveThreshold), adaptive ? float(s.adaptiveDepth) : 0.0f,
                           float(planeStep > 0.0 ? planeStep : 1.0), 0.0f);
    P.image = glm::ivec4(s.width, s.height, s.maxSteps, 0);
    P.shading = glm::vec4(float(sh.ambient), float(sh.diffuse), float(sh.specular), float(sh.shininess));
    P.surface = glm::vec4(float(s.isoValue), glm::vec3(s.isoColor));
    // mip shows one value per ray: there is no surface to shade.
    const int shading = !sh.enabled || s.mode == RenderMode::MIP ? BCC_SHADING_NONE
                        : sh.gradients == Gradients::Lattice ? BCC_SHADING_LATTICE
                                                             : BCC_SHADING_RECONSTRUCTION;
    P.features = glm::ivec4(int(s.mode), shading, s.preclassify ? 1 : 0, voxelCode(vol.type()));
    P.jitter = glm::ivec4(s.jitterSeed ? 1 : 0, s.jitterSeed ? int(*s.jitterSeed) : 0, 0, 0);
    P.clipMin = glm::vec4(glm::vec3(P.boxMin), 0.0f);
    P.clipMax = glm::vec4(glm::vec3(P.boxMax), 0.0f);
    // Clipping: the box (the rendered region where there is none) and the planes.
    const bool clipping = s.clipBox.has_value() || !s.clipPlanes.empty();
    P.userClipMin = glm::vec4(glm::vec3(s.clipBox ? s.clipBox->first : vol.boxMin), float(s.clipPlanes.size()));
    P.userClipMax = glm::vec4(glm::vec3(s.clipBox ? s.clipBox->second : vol.boxMax), clipping ? 1.0f : 0.0f);
    glm::vec4* planes[BCC_MAX_CLIP_PLANES] = {&P.clipPlane0, &P.clipPlane1, &P.clipPlane2,
                                              &P.clipPlane3, &P.clipPlane4, &P.clipPlane5};
    for (std::size_t i = 0; i < BCC_MAX_CLIP_PLANES; ++i)
        *planes[i] = i < s.clipPlanes.size() ? glm::vec4(s.clipPlanes[i]) : glm::vec4(0.0f, 0.0f, 0.0f, 1.0f);
    if (s.skipEmpty) {
        MacrocellGrid built;
        if (!cells) {
            built = buildMacrocells(vol, scheme, fr.shear.axis);
            cells = &built;
        }
        const MacrocellMargins need = macrocellMargins(scheme, fr.shear.axis);
        if (cells->cells != macrocellCount(vol.lattice) || cells->cellSize != macrocellSize(vol.lattice.grid) ||
            cells->count() != std::size_t(cells->cells.x) * std::size_t(cells->cells.y) * std::size_t(cells->cells.z))
            return fail("the macrocell grid was built for another volume");
        if (!cells->margins.holds(need))
            return fail("the macrocell grid's margins are narrower than scheme '" + std::string(interpName(scheme)) +
                        "' reads in this view: build it for this scheme and the frame's stack axis, or for the grid");
        std::vector<float> info = macrocellOccupancy(*cells, fr, scheme);
        // mip skips cells below the ray's running maximum: a cell below the largest may be skipped.
        const bool mip = s.mode == RenderMode::MIP;
        const float thr = mip ? *std::max_element(info.begin(), info.end()) : 0.5f;
        // dvr and iso: where fewer than one cell in kMinSkippable can be skipped, the walk costs
        // more than it saves (docs/design.md#empty-space-skipping), and the frame marches every
        // sample.
        const std::size_t skippable = std::size_t(std::count_if(info.begin(), info.end(), [&](float v) { return v < thr; }));
        if (skippable > 0 && (mip || skippable * kMinSkippable >= info.size())) {
            P.macro = glm::ivec4(cells->cells, cells->cellSize);
            if (!mip) {
                // Rays march only through the box of the occupied cells, dilated by a lattice unit
                // so that a sample's rounding cannot put it inside an occupied cell from outside.
                // Nothing occupied: clipMin.w = 1, and no ray marches.
                const MacrocellBounds b = macrocellBounds(info, *cells);
                const glm::dvec3 scale = vol.lattice.latticeScale();
                P.clipMin.w = b.empty ? 1.0f : 0.0f;
                for (int a = 0; a < 3 && !b.empty; ++a) {
                    const double e0 = vol.lattice.origin[a] + (double(b.lo[a]) - 1.0) / scale[a];
                    const double e1 = vol.lattice.origin[a] + (double(b.hi[a]) + 1.0) / scale[a];
                    double lo = std::max(std::min(e0, e1), vol.boxMin[a]);
                    double hi = std::min(std::max(e0, e1), vol.boxMax[a]);
                    if (s.clipBox) { // only what the clip box keeps, dilated by a lattice unit too
                        lo = std::max(lo, s.clipBox->first[a] - 1.0 / scale[a]);
                        hi = std::min(hi, s.clipBox->second[a] + 1.0 / scale[a]);
                    }
                    P.clipMin[a] = float(lo);
                    P.clipMax[a] = float(std::max(lo, hi));
                }
                info = macrocellDistances(info, cells->cells);
                // Short gaps: as many cells in a row as kShortGapSamples samples span, a cell
                // taken at its widest along the lattice's axes (0 at fine steps: every gap leapt).
                double widest = 0.0;
                for (int a = 0; a < 3; ++a)
                    widest = std::max(widest, double(cells->cellSize) / scale[a]);
                P.cellShift.w = float(std::floor(kShortGapSamples * fr.stepWorld / widest));
            }
            fr.cells = std::move(info);
        }
    }
    return fr;
}

} // namespace bccray
