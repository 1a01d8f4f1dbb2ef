// raymarch_interface.h - what raymarch.h and classify.h need from the code that includes them,
// declared once (the reconstruction's needs, recon_interface.h, included here, come first). The
// render shader (shaders/raycast.comp) and the CPU reference (engine/cpu_raycaster.cpp) define
// every function below with exactly these types; recon_interface.h says how a missing one fails.
// In a shader the feature queries are constants, so the paths a pipeline does not use compile out;
// on the CPU they read the parameter block.
#ifndef BCCRAY_SHARED_RAYMARCH_INTERFACE_H
#define BCCRAY_SHARED_RAYMARCH_INTERFACE_H

#include "recon_interface.h"

// Transfer-function table entry `entry` (classify.h; RenderParams.tfDomain says how it is laid out).
vec4 fetchTF(int entry);

// What fetchVoxel() returns from now on: the value for c = -1, else channel c (0..2 colour
// weighted by opacity, 3 opacity) of the pre-classified sample at refinement level `level`
// (classify.h: classifiedChannel), or component c - BCC_CHANNEL_GRADIENT of the lattice gradient.
void selectChannel(int c, int level);

// Macrocell `index` of the empty-space skipping table (engine/macrocells.hpp: macrocellOccupancy).
float cellInfo(int index);

// The scheme (BCC_SCHEME_*) of the pipeline or of the CPU render.
int activeScheme();

// Feature queries: adaptive refinement (P.sampling.x > 0), the render mode (BCC_MODE_* =
// P.features.x), shading (P.features.y), pre-classification (P.features.z), jittered ray starts
// (P.jitter.x), empty-space skipping (P.macro.w > 0).
bool adaptiveEnabled();
int renderMode();
bool shadingEnabled();
bool preclassEnabled();
bool jitterEnabled();
bool skippingEnabled();

// Whether shading takes its gradients from the lattice gradients (P.features.y ==
// BCC_SHADING_LATTICE), reconstructed by the scheme, instead of from the reconstruction.
bool latticeGradientsEnabled();

// Whether gradients come from the scheme's own (schemes.h: schemeHasGradient, gradientScheme)
// instead of central differences of reconstructAt().
bool schemeGradientEnabled();

// Whether the central differences come from the scheme's joint form (schemes.h:
// schemeHasDifferences, differencesScheme) instead of six calls of reconstructAt().
bool schemeDifferencesEnabled();

// The reconstruction at lattice coordinates q (schemes.h: reconstructScheme; the CPU's ground
// truth substitutes an analytic function).
float reconstructAt(vec3 q);

// The same at world position p (lattice.h: worldToLattice, then reconstructAt).
float sampleWorld(vec3 p);

#endif
