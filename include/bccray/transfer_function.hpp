// transfer_function.hpp - 1D RGBA transfer function, piecewise linear in data units.
//
// File format (JSON): [[value, r, g, b, a], ...] with values non-decreasing, r, g, b, a in [0, 1];
// a is the opacity of a slab one equivalent CC voxel thick. Two points at the same value make a
// step. Outside the first and last value the end colours hold.
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>

#include <bccray/error.hpp>

namespace bccray {

struct TfPoint
{
    double value = 0.0;
    glm::dvec4 rgba{0.0};
};

struct TfTable
{
    float start = 0.0f;    // value at entry 0
    float perUnit = 0.0f;  // entries per data unit
    std::vector<glm::vec4> entries; // rgb and step-corrected opacity
};

struct TransferFunction
{
    std::vector<TfPoint> points;

    // What every use of a function needs, however it was built (fromJson checks it too): at least
    // one point; values finite, within +-1e30 and non-decreasing, spanning either nothing (a
    // step) or at least 1e-20 of their magnitude; colour and opacity finite and in [0, 1].
    // prepareFrame refuses a function that fails it (invalid_argument, the message names the point).
    Result<void> validate() const;

    // Evaluates the piecewise-linear function (uncorrected opacity).
    glm::dvec4 evaluate(double value) const;

    // Samples the function into `entries` equally spaced entries spanning its control points, with
    // opacity corrected for a step of `stepCC` equivalent CC voxels: a' = 1 - (1 - a)^stepCC.
    // The table is what both backends classify with, so the correction's pow() runs once, here.
    TfTable tabulate(double stepCC, int entries = 4096) const;

    static Result<TransferFunction> fromJson(const std::string& text);
    static Result<TransferFunction> load(const std::string& path);
    // The default preset: a bright shell at ML's isovalue 0.5 with its rings, and two faint shells.
    static TransferFunction defaultPreset();
};

} // namespace bccray
