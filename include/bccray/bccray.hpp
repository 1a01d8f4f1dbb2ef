// <bccray/bccray.hpp> - the library an application embeds: the Vulkan renderer (renderer.hpp:
// creation on the application's device, uploads, recorded renders, synchronisation and lifetime
// rules) and the device-independent core it renders from (volumes on the CC and BCC lattices,
// transfer functions, camera and settings, frame preparation, the CPU reference raycaster).
// CMake: find_package(bccray CONFIG REQUIRED) or add_subdirectory(bccray), then
// target_link_libraries(app PRIVATE bccray::bccray). docs/embedding.md has the minimal code.
#pragma once

#include <bccray/cpu_raycaster.hpp>
#include <bccray/gradients.hpp>
#include <bccray/lattice.hpp>
#include <bccray/macrocells.hpp>
#include <bccray/prefilter.hpp>
#include <bccray/render_setup.hpp>
#include <bccray/renderer.hpp>
#include <bccray/error.hpp>
#include <bccray/transfer_function.hpp>
#include <bccray/volume.hpp>
