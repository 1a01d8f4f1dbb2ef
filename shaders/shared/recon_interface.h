// recon_interface.h - what the reconstruction headers (lattice.h, recon_*.h, schemes.h) need from
// the code that includes them, declared once. Both includers define every function below, with
// exactly these types: shaders/probe.comp and shaders/raycast.comp (GLSL: a prototype without a
// body fails the link), and engine/cpu_raycaster.cpp (members of its kernel class, defined after
// it: a missing or mis-typed one fails the build).
//
// Besides these functions, the including side provides the parameter block `P` (RenderParams,
// params.h): a storage-buffer member in a shader, a data member of the CPU kernel.
//
// The function headers of shaders/shared/ (the ones without a namespace: lattice.h, recon_*.h,
// schemes.h, classify.h, composite.h, raymarch.h) include what they need, in any order, once (include guards):
// the CPU includes them inside one class body, so that `P` and these functions are its members.
// prelude.h and params.h are namespace-level C++; a C++ includer includes them (or a header that
// does) before that class, which the check below enforces.
#ifndef BCCRAY_SHARED_RECON_INTERFACE_H
#define BCCRAY_SHARED_RECON_INTERFACE_H

#ifdef __cplusplus
#ifndef BCCRAY_SHARED_PARAMS_H
#error "include shared/params.h at namespace scope before the shared function headers (recon_interface.h)"
#endif
#else
#include "params.h"
#endif

// The stored sample at linear index `index` (lattice.h: fetchCC, fetchBCC clamp the coordinates
// first): the decoded voxel, or under pre-classification the channel selectChannel() chose.
float fetchVoxel(int index);

// The samples at index, index + db, index + dc and index + db + dc, as fetchVoxel returns them: a
// quad of a plane that an interpolation reads at once (CC trilinear: db 0 or 1, dc 0 or the row
// length; BCC sheared and planes: the next points of the same coset along the plane's two axes,
// lattice.h: fetchQuadBCC; a delta is 0 where the border clamps the neighbour onto the sample).
// Four fetchVoxel calls, or one texel of the packed neighbours (shaders/raycast.comp).
vec4 fetchQuad(int index, int db, int dc);

// Whether the stored samples are one block of the lattice (params.h: storage; distributed
// rendering). Where not, they are the whole lattice and the block's indexing folds away (in the
// render shader a specialisation constant; the CPU always takes the general path, which gives the
// same indices for a whole lattice).
bool storedBlock();

// The stack axis 0..2 of the plane-locked and sheared schemes (P.shear.x; in the render shader a
// specialisation constant, so that component indexing by it is static).
int stackAxis();

#endif
