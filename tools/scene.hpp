// scene.hpp - every option of a render, as the command line and scene files (JSON) spell them.
//
// A scene file holds the scene: volume, grid, scheme, camera, transfer function, shading, mode,
// sampling, size and background (not how or where to run: backend, device, output file). Values
// given on the command line override the file's; `render --save-scene` writes the effective
// scene. Unknown keys and values of the wrong type are errors that name the key. Paths in a scene
// file are relative to the file's directory. The format (docs/cli.md#scene-files):
//
//   { "volume": { "file": "ch2.nii.gz" | "synth": "ml", "res": 64,
//                 "raw": { "dims": [x,y,z], "type": "uint8", "endian": "little", "spacing": [1,1,1] },
//                 "filter": "bspline3" },
//     "grid": "bcc", "interp": "sheared",
//     "camera": { "azimuth": 30, "elevation": 35, "distance": 3, "fov": 30 }   (orbit)
//            or { "eye": [x,y,z], "center": [x,y,z], "up": [x,y,z], "fov": 30 },
//     "transfer_function": [[value, r, g, b, a], ...] | "tf.json",
//     "shading": { "model": "phong" | "none", "ambient": .., "diffuse": .., "specular": .., "shininess": 24 },
//     "classification": "post" | "pre", "mode": "dvr" | "mip" | "iso", "iso": 0.5, "iso_color": [r,g,b],
//     "step": 0.5, "size": [512, 512], "background": [r,g,b], "ert": 0.99,
//     "adaptive": 0, "adaptive_depth": 3, "jitter": null | seed, "shear": { "axis": "z", "sign": "++" },
//     "clip": { "box": [x0,y0,z0,x1,y1,z1], "planes": [[a,b,c,d], ...] } }
#pragma once

#include <string>

namespace CLI {
class App; // <CLI/CLI.hpp> only where options are declared: it costs each file that includes it 5-10 s
}
#include <nlohmann/json.hpp>

#include "common_options.hpp"
#include "render_setup.hpp"

namespace bccray::cli {

struct RenderOptions
{
    // The scene.
    VolumeOptions volume;
    std::string size = "512x512";
    double step = 0.5;
    OrbitView orbit;
    std::string eye, center, up; // eye set: a look-at camera instead of the orbit
    std::string tf;               // transfer-function file, or its JSON text (from a scene file)
    double ert = 0.99;
    std::string background = "0,0,0";
    ShearOptions shear;
    double adaptive = 0.0;
    int adaptiveDepth = 3;
    std::string shading = "phong";
    std::string gradients = "reconstruction"; // shading normals: reconstruction or lattice
    Shading light;
    std::string classification = "post";
    std::string mode = "dvr";
    double iso = 0.5;
    std::string isoColor = "0.85,0.82,0.75";
    std::string jitter; // "": off, else the seed
    std::string clipBox;    // "": none, else "x0,y0,z0,x1,y1,z1" (world)
    std::string clipPlanes; // "": none, else "a,b,c,d;..." (a x + b y + c z + d >= 0 kept)

    // How and where to run (not part of a scene).
    BackendOptions backend;
    std::string scene, saveScene;
    std::string output = "bccray.png";
    bool stats = false;
    int repeat = 1;
    bool noSkip = false; // not part of a scene: the image is the same either way
};

// Registers the flags of every option on `cmd`, bound to `o`.
void addRenderFlags(CLI::App& cmd, RenderOptions& o);

// The options in effect: the defaults, then the scene file (cli.scene) if any, then every scene
// flag given on the command line; run options come from `cli`.
Result<RenderOptions> effectiveOptions(const CLI::App& cmd, const RenderOptions& cli);

// A render ready to run: the volume, transfer function, settings and scheme.
struct RenderJob
{
    Volume volume;
    TransferFunction tf;
    RenderSettings settings;
    Scheme scheme = Scheme::CCTrilinear;
    std::string note; // what was done to the volume on loading (resampling), or empty
};

// Applies the scene file `path` whose contents are `text` to `o` (paths relative to its directory).
Result<void> applyScene(const std::string& text, const std::string& path, RenderOptions& o);

// Validates the options and loads what they name.
Result<RenderJob> prepareJob(const RenderOptions& o);

// The transfer function that RenderOptions::tf names: a file, JSON text, or "" (the default preset).
Result<TransferFunction> loadTf(const std::string& tf);

// The settings of `o` for `vol` (already loaded: the viewer changes them without reloading).
Result<RenderSettings> renderSettings(const RenderOptions& o, const Volume& vol);

// The scene as JSON (absolute paths; the transfer function inline).
Result<nlohmann::json> sceneJson(const RenderOptions& o, const TransferFunction& tf);

} // namespace bccray::cli
