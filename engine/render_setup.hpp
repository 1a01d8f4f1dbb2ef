// render_setup.hpp - schemes, camera and the parameter block of one render, built once here and
// handed unchanged to either backend (so both see bit-identical inputs).
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "shared/params.h"
#include "transfer_function.hpp"
#include "volume.hpp"

namespace bccray {

enum class Scheme
{
    CCTrilinear = BCC_SCHEME_CC_TRILINEAR,
    BCCSheared = BCC_SCHEME_BCC_SHEARED,
};

inline constexpr int kSchemeCount = BCC_SCHEME_COUNT;

Grid schemeGrid(Scheme s);
std::string_view interpName(Scheme s);
// The scheme named `interp` on `grid`, or why there is none.
Result<Scheme> findScheme(Grid grid, std::string_view interp);
// The default scheme of a grid: trilinear on CC, sheared trilinear on BCC.
Scheme defaultScheme(Grid grid);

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
    double step = 0.5;  // in equivalent CC voxels
    double ert = 0.99;  // early ray termination opacity; >= 1 disables it
    glm::dvec3 background{0.0};
    Camera camera;
    int maxSteps = BCC_MAX_STEPS_DEFAULT;
};

struct Frame
{
    sh::RenderParams params{};
    TfTable tf;
    double stepWorld = 0.0;
    ShearFrame shear;
};

// Validates the settings against the volume and builds the frame for `scheme`.
Result<Frame> prepareFrame(const Volume& vol, const TransferFunction& tf, const RenderSettings& s,
                           Scheme scheme);

} // namespace bccray
