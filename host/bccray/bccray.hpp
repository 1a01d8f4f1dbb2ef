// <bccray/bccray.hpp> - the library an application embeds: the Vulkan renderer (renderer.hpp:
// creation on the application's device, uploads, recorded renders, synchronisation and lifetime
// rules) and the device-independent core it renders from (volumes on the CC and BCC lattices,
// transfer functions, camera and settings, frame preparation, the CPU reference raycaster).
// CMake: find_package(bccray CONFIG REQUIRED) or add_subdirectory(bccray), then
// target_link_libraries(app PRIVATE bccray::bccray). README.md, "Embedding", has the minimal code.
#pragma once

#include "cpu_raycaster.hpp"
#include "image.hpp"
#include "lattice.hpp"
#include "macrocells.hpp"
#include "prefilter.hpp"
#include "render_setup.hpp"
#include "renderer.hpp"
#include "result.hpp"
#include "transfer_function.hpp"
#include "volume.hpp"
